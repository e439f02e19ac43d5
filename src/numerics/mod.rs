//! Numerics with no physics in them: certified root searches, the fast
//! `sin`/`cos`, two-lane SIMD arithmetic, double-double numbers and evenly
//! spaced grids of decimals.
//!
//! Owns functions of numbers only; nothing here reads a grain, a scene or
//! the engine.

pub mod dd;
pub mod drag_roots;
pub mod fastmath;
pub mod grid;
pub mod lanes;
pub mod roots;
pub mod slab_roots;
