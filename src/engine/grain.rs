//! The state of one grain.
//!
//! Owns what a grain is (size, mass, charge, whether it rests or flies, its
//! trajectory anchor) and nothing about when its events happen.

use crate::model::trajectory::Flight;

/// Resting on the bottom plate or flying.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Phase {
    /// Immobile on the bottom plate, waiting for its lift-off instant.
    Resting,
    /// On an analytic trajectory.
    Flying,
}

/// One conducting sphere.
///
/// Aligned to 128 bytes, its size: each record fills one aligned pair of
/// cache lines instead of straddling three. The fields are laid out in
/// this order (`repr(C)`) so that the first line holds all that a
/// straight-line pair test reads of a neighbour (its radius and its
/// flight's anchor time, position and velocity): a test in a large
/// hard-sphere gas then misses one line, not two. The rest (mass, charge,
/// the flight's field terms, version) is read when a pair is taken or an
/// event is applied.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[repr(C, align(128))]
pub struct Grain {
    /// Radius `a`, m.
    pub radius: f64,
    /// Trajectory anchor (for a resting grain: its position, no motion).
    pub flight: Flight,
    /// Mass `m`, kg.
    pub mass: f64,
    /// Charge `q`, C.
    pub charge: f64,
    /// Time of its last grain-grain collision (TC model), s.
    pub last_collision: f64,
    /// Bumped whenever the trajectory changes: predictions made against an
    /// older version are stale.
    pub version: u32,
    /// Resting neighbours on the bottom plate (screening).
    pub resting_neighbors: u32,
    /// Resting or flying.
    pub phase: Phase,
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

    #[test]
    fn pair_test_fields_share_the_first_cache_line() {
        // What a straight-line pair test reads of a neighbour: radius,
        // anchor time, position, velocity, all within bytes 0..64.
        use std::mem::{offset_of, size_of};
        let flight = offset_of!(Grain, flight);
        assert_eq!(offset_of!(Grain, radius), 0);
        assert_eq!(flight + offset_of!(Flight, t0), 8);
        let v0_end = flight + offset_of!(Flight, v0) + size_of::<nalgebra::Vector3<f64>>();
        assert!(v0_end <= 64, "velocity ends at byte {v0_end}");
    }
}
