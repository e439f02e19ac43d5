//! Integrators the exact engine is checked against, sharing none of its
//! code: the double-double replay of one grain ([`double_double`], the
//! accuracy report's reference) and the fixed-step soft-contact integrator
//! of common DEM codes ([`timestep`], `edgran run --integrator timestep`).
//!
//! Owns only these comparison integrators; it may read a scene and write
//! events in the engine's format, never call into the engine.

pub mod double_double;
pub mod timestep;

pub use double_double::{isolated_liftoff_field_dd, SingleGrainReference};
