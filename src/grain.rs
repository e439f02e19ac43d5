//! The state of one grain.
//!
//! Owns what a grain is (size, mass, charge, whether it rests or flies, its
//! trajectory anchor) and nothing about when its events happen.

use crate::trajectory::Flight;

/// Resting on the bottom plate or flying.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Immobile on the bottom plate, waiting for its lift-off instant.
    Resting,
    /// On an analytic trajectory.
    Flying,
}

/// One conducting sphere.
///
/// Aligned to 128 bytes, its size: each record fills one aligned pair of
/// cache lines (which the hardware fetches together) instead of straddling
/// three lines, so a pair test costs one memory access at large `N`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(align(128))]
pub struct Grain {
    /// Radius `a`, m.
    pub radius: f64,
    /// Mass `m`, kg.
    pub mass: f64,
    /// Charge `q`, C.
    pub charge: f64,
    /// Resting or flying.
    pub phase: Phase,
    /// Trajectory anchor (for a resting grain: its position, no motion).
    pub flight: Flight,
    /// Time of its last grain-grain collision (TC model), s.
    pub last_collision: f64,
    /// Bumped whenever the trajectory changes: predictions made against an
    /// older version are stale.
    pub version: u32,
    /// Resting neighbours on the bottom plate (screening).
    pub resting_neighbors: u32,
}

impl Grain {
    /// True when the grain flies.
    #[inline]
    pub fn is_flying(&self) -> bool {
        self.phase == Phase::Flying
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alignment_costs_no_memory() {
        // The alignment only pays, and costs nothing, while the record
        // is exactly one aligned pair of cache lines.
        assert_eq!(std::mem::size_of::<Grain>(), 128);
    }
}
