//! Experiments built on many runs: parameter sweeps and their shards
//! ([`sweep`]), hysteresis loops and the phase diagram ([`hysteresis`]),
//! and the benchmark systems with their per-event cost report ([`perf`]).
//!
//! Owns the plans and measurements of these experiments; it drives the
//! engine only through its public interface (`Simulation`, its monitor and
//! counters) and changes scenes only through the scene's override path.

pub mod hysteresis;
pub mod perf;
pub mod sweep;
