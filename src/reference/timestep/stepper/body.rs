//! The state the stepper keeps per grain and per contact: a grain's
//! body, its touch of a plate carried from step to step, and the plate
//! and grain contacts of the current step.
//!
//! Owns these records only; how they are filled lives in `forces`,
//! `pairs`, `corrections` and `events`.

use crate::reference::timestep::contact::ContactLaw;
use nalgebra::Vector3;

/// Which plate a contact is with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Plate {
    Bottom,
    Top,
}

impl Plate {
    /// `+1` for the bottom plate (its contact pushes up), `-1` for the top.
    pub(super) fn sign(self) -> f64 {
        match self {
            Plate::Bottom => 1.0,
            Plate::Top => -1.0,
        }
    }
    pub(super) fn index(self) -> usize {
        match self {
            Plate::Bottom => 0,
            Plate::Top => 1,
        }
    }
}

/// A grain's contact with a plate, as of the last step.
#[derive(Debug, Clone, Copy)]
pub(super) struct PlateTouch {
    pub(super) plate: Plate,
    /// Onset time, s.
    pub(super) since: f64,
    /// Overlap, m.
    pub(super) overlap: f64,
    /// Repulsive normal force, N.
    pub(super) force: f64,
    /// The onset was a `bottom` or `top` record: the exit is a rebound
    /// (rough plates kick it).
    pub(super) rebound: bool,
}

/// One grain.
#[derive(Debug, Clone, Copy)]
pub(super) struct Body {
    pub(super) r: Vector3<f64>,
    pub(super) v: Vector3<f64>,
    /// Acceleration at the current step (the next half kick).
    pub(super) a: Vector3<f64>,
    pub(super) radius: f64,
    pub(super) mass: f64,
    pub(super) charge: f64,
    pub(super) resting: bool,
    pub(super) touch: Option<PlateTouch>,
    pub(super) last_collision: f64,
    /// Charge given to the [bottom, top] plate since the grain's last record
    /// there, C (the contact charge follows `E(t)` during a contact).
    pub(super) undelivered: [f64; 2],
}

/// A plate contact at the current step.
#[derive(Debug, Clone, Copy)]
pub(super) struct PlateNow {
    pub(super) grain: u32,
    pub(super) plate: Plate,
    pub(super) overlap: f64,
    pub(super) spring: f64,
    /// Dashpot impulse over half a step, N s.
    pub(super) lambda: f64,
    pub(super) force: f64,
}

/// A grain-grain contact at the current step.
#[derive(Debug, Clone, Copy)]
pub(super) struct Pair {
    pub(super) i: u32,
    pub(super) j: u32,
    /// Unit vector from `j` to `i` (minimum image).
    pub(super) n: Vector3<f64>,
    pub(super) overlap: f64,
    pub(super) sigma: f64,
    pub(super) reduced_mass: f64,
    pub(super) law: ContactLaw,
    pub(super) spring: f64,
    pub(super) lambda: f64,
    pub(super) force: f64,
    /// Began at this step.
    pub(super) new: bool,
}
