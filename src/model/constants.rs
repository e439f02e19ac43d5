//! Physical constants of the model (docs/model.md, "Constants").
//!
//! Owns the numbers every other module takes its physics from; it computes
//! nothing that depends on a scene.

use std::f64::consts::PI;

/// Vacuum permittivity `eps0`, F/m.
pub const EPS0: f64 = 8.854_187_812_8e-12;

/// Apery's constant `zeta(3)`.
pub const ZETA3: f64 = 1.202_056_903_159_594_2;

/// Standard gravity, m/s^2: the default of `physics.gravity`.
pub const STANDARD_GRAVITY: f64 = 9.81;

/// Charge coefficient `kq = (2 pi^3 / 3) eps0`, F/m: an isolated conducting
/// sphere of radius `a` touching an electrode in field `E` carries `kq a^2 E`.
pub fn charge_coefficient() -> f64 {
    2.0 * PI.powi(3) / 3.0 * EPS0
}

/// Contact-force coefficient `kF = 4 pi eps0 (zeta3 + 1/6)`, F/m: the force on
/// that sphere while it touches is `kF a^2 E^2`.
pub fn contact_force_coefficient() -> f64 {
    4.0 * PI * EPS0 * (ZETA3 + 1.0 / 6.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coefficients_match_model_table() {
        assert!((charge_coefficient() / 1.83022e-10 - 1.0).abs() < 1e-5);
        assert!((contact_force_coefficient() / 1.52291e-10 - 1.0).abs() < 1e-5);
    }
}
