//! Contact charging and lift-off forces (docs/model.md, "Charging at a plate",
//! "Lift-off", "Screening in clusters").
//!
//! Owns the formulas that turn a field, a radius and a screening factor into
//! a charge or a threshold field. It holds no grain state.

use crate::model::constants::{charge_coefficient, contact_force_coefficient};
use crate::scene::{ScreeningConfig, ScreeningKernelKind};

/// The charging law of a run.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ChargingLaw {
    /// `kq`, F/m.
    pub kq: f64,
    /// `kF`, F/m.
    pub kf: f64,
    /// Screening by resting neighbours, if on.
    pub screening: Option<Screening>,
}

/// Screening parameters (docs/model.md, "Screening in clusters").
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Screening {
    /// `chi_min`.
    pub min_factor: f64,
    /// `n_full`.
    pub full_neighbors: u32,
    /// Neighbour reach as a fraction of the contact distance.
    pub reach: f64,
    /// How a neighbour's screening weight depends on its distance.
    pub kernel: ScreeningKernel,
}

/// The screening weight of one resting neighbour as a function of its
/// planar distance `d` from the grain, `sigma = a_i + a_j` its contact
/// distance (docs/model-extensions.md).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum ScreeningKernel {
    /// docs/model.md: weight 1 within `sigma (1 + reach)`, 0 beyond; the
    /// engine keeps the count of such neighbours per resting grain.
    Step,
    /// Weight `(2 a_j / max(d, d_c))^3` for `d < range * sigma`, 0
    /// beyond, `a_j` the neighbour's radius, `sigma = a_i + a_j` and
    /// `d_c = 2 sqrt(a_i a_j)` the planar distance of two touching
    /// spheres resting on the plate. A grain touching the plate in field
    /// `E` carries `q ~ a_j^2 E` and, with its image in the plate, forms
    /// a vertical dipole of moment `~ a_j^3 E`; at lateral distance `d`
    /// that dipole lowers the field on the plate by a fraction falling off
    /// as `(a_j / d)^3`. The weight is normalised to the step kernel's 1
    /// for an equal neighbour at contact (`d = 2 a`), so a full cluster of
    /// equal grains still screens to `chi_min`, and equal radii give
    /// `(sigma / d)^3`; a larger neighbour screens more (at contact
    /// `(a_j / a_i)^(3/2)`: 2.83 for a seed of radius `2a`), a smaller one
    /// less. Grains beyond the first shell screen a little, so a grain at
    /// the edge of a large cluster is more screened than one at the edge
    /// of a small one.
    Dipole {
        /// Cutoff in contact distances (> 1).
        range: f64,
    },
}

impl Screening {
    /// The weight of a resting neighbour of radius `neighbor_radius` at
    /// squared planar distance `d2` from a grain of radius `radius` (0
    /// when it is out of reach).
    pub fn neighbor_weight(&self, d2: f64, radius: f64, neighbor_radius: f64) -> f64 {
        let sigma = radius + neighbor_radius;
        match self.kernel {
            ScreeningKernel::Step => {
                let reach = sigma * (1.0 + self.reach);
                if d2 < reach * reach {
                    1.0
                } else {
                    0.0
                }
            }
            ScreeningKernel::Dipole { range } => {
                let s2 = sigma * sigma;
                if d2 >= range * range * s2 {
                    return 0.0;
                }
                // Touching spheres on the plate lie d_c apart; resting
                // grains are no closer, but round-off may bring d a hair
                // below. For equal radii d_c^2 = 4 a a = sigma^2 exactly.
                let contact2 = 4.0 * radius * neighbor_radius;
                let x = s2 / d2.max(contact2);
                // (2 a_j / d)^3 = (sigma / d)^3 (2 a_j / sigma)^3; for
                // equal radii 2 a_j = a_i + a_j exactly, the size factor
                // is exactly 1 and the weight is the first kernel's to
                // the bit.
                let size = 2.0 * neighbor_radius / sigma;
                x * x.sqrt() * (size * size * size)
            }
        }
    }

    /// The farthest a neighbour that counts can lie, as a fraction of the
    /// contact distance beyond contact (the resting grid's reach).
    pub fn search_reach(&self) -> f64 {
        match self.kernel {
            ScreeningKernel::Step => self.reach,
            ScreeningKernel::Dipole { range } => self.reach.max(range - 1.0),
        }
    }
}

impl ChargingLaw {
    /// The law of docs/model.md with screening as configured.
    pub fn new(screening: &ScreeningConfig) -> Self {
        ChargingLaw {
            kq: charge_coefficient(),
            kf: contact_force_coefficient(),
            screening: screening.enabled.then_some(Screening {
                min_factor: screening.min_factor,
                full_neighbors: screening.full_neighbors,
                reach: screening.reach,
                kernel: match screening.kernel {
                    ScreeningKernelKind::Step => ScreeningKernel::Step,
                    ScreeningKernelKind::Dipole => ScreeningKernel::Dipole {
                        range: screening.kernel_range,
                    },
                },
            }),
        }
    }

    /// `chi(n) = 1 - (1 - chi_min) min(n, n_full) / n_full`; 1 without screening.
    pub fn screening_factor(&self, resting_neighbors: u32) -> f64 {
        self.screening_factor_of_weight(resting_neighbors as f64)
    }

    /// `chi(S) = 1 - (1 - chi_min) min(S, n_full) / n_full` for a summed
    /// neighbour weight `S` (the neighbour count for the step kernel); 1
    /// without screening.
    pub fn screening_factor_of_weight(&self, weight: f64) -> f64 {
        match self.screening {
            None => 1.0,
            Some(s) => {
                let n = weight.min(s.full_neighbors as f64);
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
