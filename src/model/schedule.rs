//! Field schedules: the applied field as a list of segments, each with its
//! own amplitude and frequency (docs/scene.md, "Field schedules").
//!
//! Owns the resolved segments: when each change happens and the field in
//! force after it, with the phase run on continuously through every change
//! ([`Field::continued_at`]). It knows nothing about grains; the engine
//! applies a change as a system event (re-basing every trajectory at the
//! change instant), which is not an event of the stream.

use crate::model::field::Field;

/// One change of the field: from `start` on, `field` is in force.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FieldChange {
    /// The change instant, s (> 0).
    pub start: f64,
    /// The field from `start` until the next change.
    pub field: Field,
}

/// One segment as a scene gives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldSegment {
    /// Start time, s (>= 0, increasing).
    pub start: f64,
    /// Amplitude `E0`, V/m.
    pub amplitude: f64,
    /// Frequency `f`, Hz; `None` keeps the previous segment's.
    pub frequency: Option<f64>,
}

/// The field over a whole run: the field at `t = 0` and the changes after.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FieldSchedule {
    /// The field from `t = 0`.
    pub initial: Field,
    /// The changes, in time order, all at `t > 0`.
    pub changes: Vec<FieldChange>,
}

impl FieldSchedule {
    /// A field that never changes.
    pub fn constant(field: Field) -> Self {
        FieldSchedule {
            initial: field,
            changes: Vec::new(),
        }
    }

    /// The schedule that starts with `base` (the scene's `[field]` keys) and
    /// switches to each of `segments` (validated: starts >= 0, strictly
    /// increasing) at its start. A segment starting at 0 replaces `base`
    /// from the beginning, keeping its phase `phi`.
    pub fn new(base: Field, segments: &[FieldSegment]) -> Self {
        let mut schedule = FieldSchedule::constant(base);
        for s in segments {
            let last = schedule.last();
            let frequency = s.frequency.unwrap_or(last.frequency);
            if s.start == 0.0 {
                schedule.initial = Field {
                    amplitude: s.amplitude,
                    frequency,
                    ..base
                };
            } else {
                schedule.changes.push(FieldChange {
                    start: s.start,
                    field: last.continued_at(s.start, s.amplitude, frequency),
                });
            }
        }
        schedule
    }

    /// The last field of the schedule.
    fn last(&self) -> Field {
        self.changes.last().map_or(self.initial, |c| c.field)
    }

    /// True when the field never changes.
    pub fn is_constant(&self) -> bool {
        self.changes.is_empty()
    }

    /// The field in force at `t` (a change instant belongs to the new
    /// segment).
    pub fn field_at(&self, t: f64) -> Field {
        let after = self.changes.partition_point(|c| c.start <= t);
        match after {
            0 => self.initial,
            k => self.changes[k - 1].field,
        }
    }

    /// `E(t)`, V/m.
    pub fn value(&self, t: f64) -> f64 {
        self.field_at(t).value(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    #[test]
    fn staircase_is_one_sine_with_steps() {
        let base = Field {
            amplitude: 1.0,
            frequency: 50.0,
            phase: 0.2,
        };
        let seg = |start, amplitude| FieldSegment {
            start,
            amplitude,
            frequency: None,
        };
        let s = FieldSchedule::new(base, &[seg(0.0, 2.0), seg(0.1, 3.0), seg(0.25, 4.0)]);
        assert_eq!(s.initial.amplitude, 2.0);
        assert_eq!(s.changes.len(), 2);
        for &(t, e0) in &[(0.05, 2.0), (0.1, 3.0), (0.2, 3.0), (0.3, 4.0)] {
            let want = e0 * (TAU * 50.0 * t + 0.2).sin();
            assert!((s.value(t) - want).abs() < 1e-12, "t = {t}");
        }
    }

    #[test]
    fn frequency_change_keeps_the_phase_angle() {
        let base = Field {
            amplitude: 1.0,
            frequency: 40.0,
            phase: 0.0,
        };
        let s = FieldSchedule::new(
            base,
            &[FieldSegment {
                start: 0.0173,
                amplitude: 1.0,
                frequency: Some(70.0),
            }],
        );
        let tc = 0.0173;
        let theta = TAU * 40.0 * tc;
        // After the change: theta(t) = theta(tc) + 2 pi 70 (t - tc).
        for &t in &[tc, tc + 1e-3, tc + 0.05] {
            let want = (theta + TAU * 70.0 * (t - tc)).sin();
            assert!((s.value(t) - want).abs() < 1e-11, "t = {t}");
        }
    }
}
