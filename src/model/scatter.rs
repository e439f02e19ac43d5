//! A lift-off threshold that scatters from one half-period of the field to
//! the next (`screening.threshold_scatter`, docs/model-extensions.md
//! section 7).
//!
//! Owns the logistic law of the scatter, each resting grain's offset for
//! the current half-period and the instant of the next zero of the field,
//! at which every offset is drawn anew. It reads no grain state and
//! schedules nothing: the engine draws the offsets (from its own seeded
//! generator, in grain order) and predicts the lift-offs.
//!
//! Physics: at each reversal of the field a resting grain's charge must
//! flow again through its point contact with the plate, and conduction
//! through the oxide-covered contacts of a metal powder is erratic (the
//! coherer or Branly effect), so the charge it reaches, hence its lift
//! force, differs from one half-period to the next. The lift-off threshold
//! of that half-period is `E_th = E1 / sqrt(chi(S)) + s xi`, `xi` logistic.

use crate::model::field::Field;
use rand::RngExt;

/// Threshold scatter of the resting grains, when on.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ThresholdScatter {
    /// `s / E1`: the width of the scatter in units of each grain's own
    /// isolated threshold `E1`.
    pub scale: f64,
    /// Per grain, the logistic variate `xi` of its current half-period
    /// (meaningful while the grain rests).
    offsets: Vec<f64>,
    /// The next zero of the field, s (infinite for DC or no field).
    pub next_zero: f64,
}

/// The least threshold, as a fraction of the mean, that a draw can give:
/// a guard against thresholds at or below zero (a draw below it has
/// probability under `exp(-0.5 / scale)`, below `1e-21` for `scale <=
/// 0.01`).
const LEAST_THRESHOLD_FRACTION: f64 = 0.5;

/// `P(xi < x) = 1 / (1 + exp(-x))`, the standard logistic distribution.
pub fn logistic_cdf(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

/// The logistic variate of a uniform `u` in `(0, 1)`: the inverse of
/// [`logistic_cdf`], `ln(u / (1 - u))`.
pub fn logistic_quantile(u: f64) -> f64 {
    (u / (1.0 - u)).ln()
}

/// The first zero of `field` strictly after `t` (infinite when the field
/// never reverses). Zeros are counted from the phase, `2 f t + phi / pi =
/// k`, so no round-off accumulates over a long run.
pub fn next_zero_of_field(field: &Field, t: f64) -> f64 {
    if field.is_off() || field.is_dc() {
        return f64::INFINITY;
    }
    let offset = field.phase / std::f64::consts::TAU;
    let zero = |k: f64| (0.5 * k - offset) / field.frequency;
    let k = (2.0 * (field.frequency * t + offset)).floor() + 1.0;
    let tk = zero(k);
    if tk > t {
        tk
    } else {
        zero(k + 1.0)
    }
}

impl ThresholdScatter {
    /// Scatter of width `scale E1` for `n` grains, in the field `field` at
    /// `t = 0`; every offset is zero until drawn.
    pub fn new(scale: f64, n: usize, field: &Field) -> Self {
        ThresholdScatter {
            scale,
            offsets: vec![0.0; n],
            next_zero: next_zero_of_field(field, 0.0),
        }
    }

    /// Draws grain `i`'s offset for the current half-period.
    pub fn draw(&mut self, i: usize, rng: &mut impl RngExt) {
        // `random::<f64>()` lies in [0, 1); 0 would give -inf.
        let u: f64 = rng.random();
        self.offsets[i] = logistic_quantile(u.max(f64::MIN_POSITIVE));
    }

    /// Grain `i`'s lift-off threshold in this half-period, V/m: its mean
    /// threshold `mean = E1 / sqrt(chi(S))` plus `scale e1 xi` (`e1` its
    /// isolated threshold), no lower than half the mean.
    pub fn threshold(&self, i: usize, mean: f64, e1: f64) -> f64 {
        (mean + self.scale * e1 * self.offsets[i]).max(LEAST_THRESHOLD_FRACTION * mean)
    }

    /// Grain `i`'s offset `xi` in this half-period.
    pub fn offset(&self, i: usize) -> f64 {
        self.offsets[i]
    }
}

/// The screening factor that a grain of mean factor `chi` and mean
/// threshold `mean` must have had to lift at `threshold`: the contact
/// force `chi kF a^2 E^2` balances gravity at `E = threshold`, so
/// `chi_eff = chi (mean / threshold)^2`. The grain's flight charge is
/// `chi_eff kq a^2 E`, which keeps the force continuous at lift-off.
/// Without gravity both thresholds are zero (a grain lifts in any field)
/// and the factor is `chi`.
pub fn charge_factor_at_threshold(chi: f64, mean: f64, threshold: f64) -> f64 {
    if mean == threshold {
        return chi;
    }
    let r = mean / threshold;
    chi * r * r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_gravity_the_charge_factor_is_the_screening_factor() {
        // Zero gravity: E1 = 0, so mean and scattered thresholds are 0
        // (0 / 0 before); a threshold equal to the mean changes nothing.
        assert_eq!(charge_factor_at_threshold(0.7, 0.0, 0.0), 0.7);
        assert_eq!(charge_factor_at_threshold(0.7, 2.0, 2.0), 0.7);
        assert_eq!(charge_factor_at_threshold(0.5, 1.0, 2.0), 0.125);
    }

    #[test]
    fn logistic_quantile_inverts_the_cdf() {
        for &u in &[1e-6, 0.1, 0.5, 0.9, 1.0 - 1e-6] {
            let x = logistic_quantile(u);
            assert!((logistic_cdf(x) - u).abs() < 1e-12, "u = {u}");
        }
        assert_eq!(logistic_quantile(0.5), 0.0);
    }

    #[test]
    fn zeros_of_the_field_are_half_periods_apart() {
        let field = Field {
            amplitude: 1.0,
            frequency: 40.0,
            phase: 0.3,
        };
        let t1 = next_zero_of_field(&field, 0.0);
        assert!(field.value(t1).abs() < 1e-12);
        assert!((t1 - (std::f64::consts::PI - 0.3) / field.omega()).abs() < 1e-15);
        let t2 = next_zero_of_field(&field, t1);
        assert!((t2 - t1 - 1.0 / 80.0).abs() < 1e-14);
        // From a zero, the next one, not the same one.
        let far = next_zero_of_field(&field, 1000.0 * 1.0 / 80.0 + t1);
        assert!((far - (1001.0 / 80.0 + t1)).abs() < 1e-9);
    }
}
