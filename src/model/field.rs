//! The applied field `E(t) = E0 sin(2 pi f t + phi)` (docs/model.md, "Field").
//!
//! Owns the field's time dependence and its phase arithmetic. It knows
//! nothing about grains.

use std::f64::consts::TAU;

/// The capacitor field: AC, DC (`frequency = 0`) or off (`amplitude = 0`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Field {
    /// Amplitude `E0`, V/m (may be negative for DC).
    pub amplitude: f64,
    /// Frequency `f`, Hz; 0 means DC.
    pub frequency: f64,
    /// Phase `phi`, rad.
    pub phase: f64,
}

impl Field {
    /// True when there is no field at all.
    pub fn is_off(&self) -> bool {
        self.amplitude == 0.0
    }

    /// True for a constant field.
    pub fn is_dc(&self) -> bool {
        self.frequency == 0.0
    }

    /// Angular frequency `w = 2 pi f`, rad/s.
    pub fn omega(&self) -> f64 {
        TAU * self.frequency
    }

    /// Phase `2 pi f t + phi` reduced to `[0, 2 pi)`. The product `f t` is
    /// reduced to its fraction first so that long runs keep full precision.
    pub fn phase_at(&self, t: f64) -> f64 {
        let cycles = self.frequency * t;
        (TAU * crate::numerics::fastmath::fraction(cycles) + self.phase).rem_euclid(TAU)
    }

    /// `E(t)` in V/m.
    pub fn value(&self, t: f64) -> f64 {
        self.value_at_phase(self.sin_cos_at(t).0)
    }

    /// `E` in V/m at an instant whose phase has sine `sin_phase` (the first
    /// value of [`Field::sin_cos_at`]), for callers that need both.
    #[inline]
    pub fn value_at_phase(&self, sin_phase: f64) -> f64 {
        if self.is_off() {
            0.0
        } else if self.is_dc() {
            self.amplitude
        } else {
            self.amplitude * sin_phase
        }
    }

    /// `sin` and `cos` of the phase at `t` (DC: the field is `E0 * 1`, so
    /// `(1, 0)`).
    #[inline]
    pub fn sin_cos_at(&self, t: f64) -> (f64, f64) {
        if self.is_dc() {
            (1.0, 0.0)
        } else {
            // The fraction of the cycle keeps full precision on long runs;
            // no reduction to [0, 2 pi) is needed for sin and cos.
            let cycles = self.frequency * t;
            crate::numerics::fastmath::sin_cos(
                TAU * crate::numerics::fastmath::fraction(cycles) + self.phase,
            )
        }
    }

    /// The field a function generator gives when, at the instant `t`, its
    /// amplitude is set to `amplitude` and its frequency to `frequency`: the
    /// phase `2 pi f t + phi` runs on continuously through `t`
    /// (docs/scene.md, "Field schedules"). At an unchanged frequency the
    /// phase `phi` is kept exactly, so an amplitude step is the same sine
    /// with a new amplitude.
    pub fn continued_at(&self, t: f64, amplitude: f64, frequency: f64) -> Field {
        let phase = if frequency == self.frequency {
            self.phase
        } else {
            let cycles = frequency * t;
            (self.phase_at(t) - TAU * crate::numerics::fastmath::fraction(cycles)).rem_euclid(TAU)
        };
        Field {
            amplitude,
            frequency,
            phase,
        }
    }

    /// The first instant `t >= now` at which `|E(t)| >= threshold`, or `None`
    /// when the field never gets there. Analytic: `|sin(theta)| >= s` holds on
    /// `theta mod pi` in `[asin s, pi - asin s]`.
    pub fn first_time_at_least(&self, now: f64, threshold: f64) -> Option<f64> {
        let e0 = self.amplitude.abs();
        if threshold <= 0.0 {
            return Some(now);
        }
        if self.is_off() || threshold > e0 {
            return None;
        }
        if self.is_dc() {
            return Some(now);
        }
        if self.value(now).abs() >= threshold {
            return Some(now);
        }
        let s = threshold / e0;
        let rise = s.asin();
        let theta = self.phase_at(now) % std::f64::consts::PI;
        // |sin| < s here, so theta lies below `rise` or above `pi - rise`.
        let target = if theta < rise {
            rise
        } else {
            std::f64::consts::PI + rise
        };
        Some(now + (target - theta) / self.omega())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn threshold_crossing_matches_arcsin() {
        let field = Field {
            amplitude: 3.0,
            frequency: 40.0,
            phase: 0.0,
        };
        let t = field.first_time_at_least(0.0, 2.0).unwrap();
        let expected = (2.0f64 / 3.0).asin() / (TAU * 40.0);
        assert!((t - expected).abs() < 1e-15);
        // In the next half period the negative lobe is reached.
        let t2 = field.first_time_at_least(1.0 / 80.0, 2.0).unwrap();
        assert!((t2 - (1.0 / 80.0 + expected)).abs() < 1e-13);
        assert!(field.first_time_at_least(0.0, 3.5).is_none());
    }

    #[test]
    fn continued_field_keeps_its_phase() {
        let field = Field {
            amplitude: 3.0,
            frequency: 40.0,
            phase: 0.3,
        };
        let t = 0.123_456;
        let next = field.continued_at(t, 5.0, 97.0);
        // The phase angle is continuous at t; the field jumps by the ratio of
        // the amplitudes only.
        let (before, after) = (field.phase_at(t), next.phase_at(t));
        let jump = (after - before).rem_euclid(TAU);
        assert!(jump.min(TAU - jump) < 1e-12, "phase jumps by {jump}");
        assert!((next.value(t) / field.value(t) - 5.0 / 3.0).abs() < 1e-10);
        // Same frequency: the same sine with another amplitude, exactly.
        let step = field.continued_at(t, 4.0, 40.0);
        assert_eq!(step.phase, field.phase);
    }
}
