//! Numerics with no physics in them: certified root searches, the fast
//! `sin`/`cos`, two-lane SIMD arithmetic and double-double numbers.
//!
//! Owns functions of numbers only; nothing here reads a grain, a scene or
//! the engine.

pub mod dd;
pub mod fastmath;
pub mod lanes;
pub mod roots;
