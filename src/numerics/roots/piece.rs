//! The crossing question about one level, ready to sample: the height
//! `h = sign (z - level)` and its derivatives at any time, and the field
//! phase carried to the crossing.
//!
//! Owns [`Piece`] (the motion of `h`, the tolerance, how far the Taylor
//! model reaches, the last sampled phase) and [`Sample`]. The decisions
//! on a piece live in `window`, the polish in `polish`.

use super::polish::{polish_root, Jet, RootEnd, TaylorReach};
use super::{Crossing, Direction, RootTolerance};
use crate::model::trajectory::{AcMotion, VerticalKinematics, VerticalMotion};
use std::cell::Cell;

/// `h = sign (z - level)` and its first four derivatives at time `t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Sample {
    pub(super) t: f64,
    pub(super) h: f64,
    pub(super) v: f64,
    pub(super) a: f64,
    pub(super) jerk: f64,
    /// `h'''' = -w^2 (h'' + sign g)`.
    pub(super) snap: f64,
}

impl Sample {
    /// `h` and its derivatives.
    #[inline]
    pub(super) fn jet(&self) -> Jet {
        Jet {
            g: self.h,
            dg: self.v,
            ddg: self.a,
            dddg: self.jerk,
            ddddg: self.snap,
        }
    }

    /// This sample as a bracket end for the crossing `h = 0`.
    #[inline]
    pub(super) fn root_end(&self) -> RootEnd {
        RootEnd {
            t: self.t,
            jet: Some(self.jet()),
        }
    }
}

/// The crossing question on one window, for its convex or concave pieces.
pub(super) struct Piece<'a> {
    pub(super) motion: &'a VerticalMotion,
    /// The motion of `h = sign (z - level)` itself, ready to sample: the
    /// sign and the level folded into its constants (exact but for the
    /// rounding of `z0 - level`), so that no sample waits for them.
    h_motion: AcMotion,
    pub(super) level: f64,
    /// +1 for an upward crossing, -1 for a downward one: the crossing is
    /// always `h = sign (z - level)` rising through 0.
    pub(super) sign: f64,
    pub(super) t0: f64,
    pub(super) tol: RootTolerance,
    /// How far the cubic Taylor model of `h` may stand in for a sample.
    pub(super) taylor: TaylorReach,
    /// The time of the last sample and `sin` and `cos` of the field phase
    /// there, from which the phase at the crossing follows.
    last_phase: Cell<(f64, f64, f64)>,
}

impl<'a> Piece<'a> {
    #[inline]
    pub(super) fn new(
        motion: &'a VerticalMotion,
        level: f64,
        direction: Direction,
        t0: f64,
        tol: RootTolerance,
    ) -> Self {
        let w = motion.omega;
        let sign = match direction {
            Direction::Up => 1.0,
            Direction::Down => -1.0,
        };
        Piece {
            motion,
            h_motion: AcMotion::about_level(motion, level, sign),
            level,
            sign,
            t0,
            tol,
            // The fourth derivative of h is b w^2 sin(theta) at most; a
            // thousandth of the round-off of a height is negligible.
            taylor: TaylorReach {
                fourth: motion.electric.abs() * (w * w),
                negligible: 1e-3 * f64::EPSILON * (level.abs() + motion.z0.abs()),
            },
            last_phase: Cell::new((0.0, motion.sin0, motion.cos0)),
        }
    }

    /// `h` and its derivatives at `t`.
    #[inline]
    pub(super) fn sample(&self, t: f64) -> Sample {
        let (k, (sin_turn, cos_turn)) = self.h_motion.kinematics_and_turn(t);
        // The phase itself, turned here rather than at the crossing, where
        // it would lengthen the chain the next flight waits for.
        let (sin0, cos0) = (self.motion.sin0, self.motion.cos0);
        self.last_phase.set((
            t,
            sin0 * cos_turn + cos0 * sin_turn,
            cos0 * cos_turn - sin0 * sin_turn,
        ));
        self.sample_of_h(t, k)
    }

    /// `sin` and `cos` of the field phase at `t`, or rather at the absolute
    /// time `t0 + t` as rounded (the event time callers report): the last
    /// sample's phase turned by the step from that sample (a short one, by
    /// a short series, after a polish).
    #[inline]
    pub(super) fn phase_at(&self, t: f64) -> (f64, f64) {
        let t = (self.t0 + t) - self.t0;
        let (t_last, sin_last, cos_last) = self.last_phase.get();
        let step = self.motion.omega * (t - t_last);
        let (sin_step, cos_step) = if step.abs() <= 1e-4 {
            // After a polish (steps of a few 1e-5 rad): truncation below
            // 1e-22 in sin and 5e-18 in cos (a twentieth of an ulp of a
            // cosine near 1), two dependent operations fewer than below.
            let s2 = step * step;
            (step - (step * (1.0 / 6.0)) * s2, 1.0 - 0.5 * s2)
        } else if step.abs() <= 1e-3 {
            // Truncation below 1e-21 of the terms kept.
            let s2 = step * step;
            (
                step - step * s2 * (1.0 / 6.0 - s2 * (1.0 / 120.0)),
                1.0 - s2 * (0.5 - s2 * (1.0 / 24.0)),
            )
        } else {
            crate::numerics::fastmath::sin_cos(step)
        };
        (
            sin_last * cos_step + cos_last * sin_step,
            cos_last * cos_step - sin_last * sin_step,
        )
    }

    /// A better guess at the crossing than `t`: one model step from a rough
    /// sample at `t` ([`AcMotion::rough_kinematics`]). Only ever a guess:
    /// the polish checks it against exact samples.
    #[inline]
    pub(super) fn scout(&self, t: f64) -> f64 {
        let next = t + self
            .sample_of_h(t, self.h_motion.rough_kinematics(t))
            .jet()
            .series_step();
        if next.is_finite() {
            next
        } else {
            t
        }
    }

    /// `h` and its derivatives at the anchor (no sine or cosine to take).
    #[inline]
    pub(super) fn sample_at_anchor(&self) -> Sample {
        self.sample_of(0.0, self.motion.kinematics(0.0))
    }

    /// `h` and its derivatives from the kinematics `k` at `t`.
    #[inline]
    pub(super) fn sample_of(&self, t: f64, k: VerticalKinematics) -> Sample {
        let w = self.motion.omega;
        Sample {
            t,
            h: self.sign * (k.height - self.level),
            v: self.sign * k.velocity,
            a: self.sign * k.acceleration,
            jerk: self.sign * k.jerk,
            snap: -(w * w) * (self.sign * (k.acceleration + self.motion.gravity)),
        }
    }

    /// `h` and its derivatives from the kinematics `k` of `h` itself
    /// ([`Piece::h_motion`]) at `t`.
    #[inline]
    pub(super) fn sample_of_h(&self, t: f64, k: VerticalKinematics) -> Sample {
        let w = self.motion.omega;
        Sample {
            t,
            h: k.height,
            v: k.velocity,
            a: k.acceleration,
            jerk: k.jerk,
            snap: -(w * w) * (k.acceleration + self.sign * self.motion.gravity),
        }
    }

    /// A crossing at the time of `s`, which is already past the level.
    #[inline]
    pub(super) fn crossing_at(&self, s: &Sample) -> Crossing {
        Crossing {
            time: s.t,
            velocity: self.sign * s.v,
            phase: Some(self.phase_at(s.t)),
        }
    }

    /// The crossing bracketed by `low` (`h < 0`) and `high` (`h >= 0`),
    /// `h` monotone in between, polished to the tolerance.
    #[inline]
    pub(super) fn polish(&self, low: RootEnd, high: RootEnd, guess: Option<f64>) -> Crossing {
        let root = polish_root(
            |t| self.sample(t).jet(),
            low,
            high,
            guess,
            self.taylor,
            self.t0,
            self.tol,
        );
        Crossing {
            time: root.t,
            velocity: self.sign * root.dg,
            phase: Some(self.phase_at(root.t)),
        }
    }
}
