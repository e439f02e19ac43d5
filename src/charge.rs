//! Contact charging and lift-off forces (MODEL.md, "Charging at a plate",
//! "Lift-off", "Screening in clusters").
//!
//! Owns the formulas that turn a field, a radius and a screening factor into
//! a charge or a threshold field. It holds no grain state.

use crate::constants::{charge_coefficient, contact_force_coefficient};
use crate::scene::ScreeningConfig;

/// The charging law of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChargingLaw {
    /// `kq`, F/m.
    pub kq: f64,
    /// `kF`, F/m.
    pub kf: f64,
    /// Screening by resting neighbours, if on.
    pub screening: Option<Screening>,
}

/// Screening parameters (MODEL.md, "Screening in clusters").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Screening {
    /// `chi_min`.
    pub min_factor: f64,
    /// `n_full`.
    pub full_neighbors: u32,
    /// Neighbour reach as a fraction of the contact distance.
    pub reach: f64,
}

impl ChargingLaw {
    /// The law of MODEL.md with screening as configured.
    pub fn new(screening: &ScreeningConfig) -> Self {
        ChargingLaw {
            kq: charge_coefficient(),
            kf: contact_force_coefficient(),
            screening: screening.enabled.then_some(Screening {
                min_factor: screening.min_factor,
                full_neighbors: screening.full_neighbors,
                reach: screening.reach,
            }),
        }
    }

    /// `chi(n) = 1 - (1 - chi_min) min(n, n_full) / n_full`; 1 without screening.
    pub fn screening_factor(&self, resting_neighbors: u32) -> f64 {
        match self.screening {
            None => 1.0,
            Some(s) => {
                let n = resting_neighbors.min(s.full_neighbors) as f64;
                1.0 - (1.0 - s.min_factor) * n / s.full_neighbors as f64
            }
        }
    }

    /// Charge taken up at the bottom plate: `+chi kq a^2 E`.
    pub fn bottom_charge(&self, radius: f64, field: f64, chi: f64) -> f64 {
        chi * self.kq * radius * radius * field
    }

    /// Charge taken up at the top plate: `-kq a^2 E`.
    pub fn top_charge(&self, radius: f64, field: f64) -> f64 {
        -self.kq * radius * radius * field
    }

    /// The field magnitude at which a resting grain lifts:
    /// `chi kF a^2 E^2 = m g`, so `E_th = sqrt(m g / (chi kF a^2))`.
    pub fn liftoff_field(&self, radius: f64, mass: f64, gravity: f64, chi: f64) -> f64 {
        (mass * gravity / (chi * self.kf * radius * radius)).sqrt()
    }

    /// True when the contact force beats gravity at field `e`.
    pub fn lifts(&self, radius: f64, mass: f64, gravity: f64, chi: f64, e: f64) -> bool {
        chi * self.kf * radius * radius * e * e >= mass * gravity
    }
}
