//! One band window split into pieces on which the height is convex or
//! concave, and each piece into monotone parts.
//!
//! Owns the split at the instants where the acceleration changes sign
//! (short windows from the end values, long ones from the field phase)
//! and the decision on one piece: from the end values alone, or at its
//! one stationary point. Samples through [`Piece`] and brackets through
//! the polish; knows nothing of the band or of parabolic motion.

use super::piece::{Piece, Sample};
use super::polish::{polish_root, Jet, RootEnd, TaylorReach};
use super::Crossing;
use std::f64::consts::{PI, TAU};

/// The earliest crossing inside one band window `[lo, hi]`: split at the
/// instants where the acceleration changes sign, then at stationary points.
#[inline]
pub(super) fn earliest_in_window(piece: &Piece, lo: f64, hi: f64) -> Option<Crossing> {
    let first = piece.sample(lo);
    let last = if hi == lo { first } else { piece.sample(hi) };
    match piece.inflections(&first, &last) {
        Inflections::None => piece.earliest(first, last),
        Inflections::One(t) => {
            let middle = piece.sample(t);
            piece
                .earliest(first, middle)
                .or_else(|| piece.earliest(middle, last))
        }
        Inflections::Unknown => earliest_in_long_window(piece, first, hi),
    }
}

/// How often the acceleration changes sign between two samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Inflections {
    /// Never: the height is convex or concave in between.
    None,
    /// Once, at this time.
    One(f64),
    /// Not decided by the short-window test.
    Unknown,
}

/// The general split of a window that starts at `first` and ends at `hi`:
/// at every instant where the acceleration changes sign, found from the
/// phase of the field.
#[inline]
pub(super) fn earliest_in_long_window(piece: &Piece, first: Sample, hi: f64) -> Option<Crossing> {
    let motion = piece.motion;
    let w = motion.omega;
    let theta0 = motion.sin0.atan2(motion.cos0);
    let ratio = motion.gravity / motion.electric;
    // Phases (mod 2 pi) at which b sin(theta) = g.
    let breaks: Option<[f64; 2]> = if ratio.abs() < 1.0 {
        let alpha = ratio.asin();
        Some([alpha.rem_euclid(TAU), (PI - alpha).rem_euclid(TAU)])
    } else {
        None
    };
    // Phase offsets of the breakpoints measured from the anchor phase.
    let next_break = |after: f64| -> f64 {
        match breaks {
            None => f64::INFINITY,
            Some(phases) => {
                let theta = theta0 + w * after;
                let mut best = f64::INFINITY;
                for p in phases {
                    let mut d = (p - theta).rem_euclid(TAU);
                    // At a breakpoint (to round-off of the phase) the next
                    // one of this family is a period on.
                    if d <= 1e-12 * (1.0 + theta.abs()) || after + d / w <= after {
                        d += TAU;
                    }
                    best = best.min(after + d / w);
                }
                best
            }
        }
    };
    // Adjacent pieces share an end: it is evaluated once.
    let lo = first.t;
    let mut at_start = first;
    while at_start.t < hi {
        let end = next_break(at_start.t).min(hi);
        let at_end = piece.sample(end);
        if let Some(found) = piece.earliest(at_start, at_end) {
            return Some(found);
        }
        if end <= at_start.t {
            break;
        }
        at_start = at_end;
    }
    if lo == hi {
        return piece.earliest(first, first);
    }
    None
}

/// The earliest crossing on a piece where `z` is convex or concave.
///
/// The velocity is monotone on the piece, so `z` has at most one interior
/// extremum. Most pieces are decided from the end values alone; the
/// extremum is located only when the answer depends on it.
pub(super) fn earliest_in_piece(piece: &Piece, start: Sample, end: Sample) -> Option<Crossing> {
    if start.v * end.v >= 0.0 {
        // Monotone: h rises through 0 only if it rises and ends at >= 0.
        let rising = if start.v != 0.0 {
            start.v > 0.0
        } else {
            end.v > 0.0
        };
        if !rising || end.h < 0.0 {
            return None;
        }
        return Some(if start.h >= 0.0 {
            piece.crossing_at(&start)
        } else {
            piece.polish(start.root_end(), end.root_end(), None)
        });
    }
    if start.v > 0.0 {
        // h rises to a maximum, then falls: the crossing is on the rise,
        // and happens iff the maximum reaches 0.
        if start.h >= 0.0 {
            return Some(piece.crossing_at(&start));
        }
        if end.h >= 0.0 {
            // Below at the start, at or above at the end: the only sign change.
            return Some(piece.polish(start.root_end(), end.root_end(), None));
        }
        // The maximum lies under both tangents' intersection.
        if tangent_bound(&start, &end) < 0.0 {
            return None;
        }
        let peak = piece.sample(stationary_point(piece, &start, &end));
        if peak.h < 0.0 {
            return None;
        }
        Some(piece.polish(start.root_end(), peak.root_end(), None))
    } else {
        // h falls to a minimum, then rises: the crossing is on the rise, if
        // it ends at or above 0.
        if end.h < 0.0 {
            return None;
        }
        if start.h < 0.0 {
            return Some(piece.polish(start.root_end(), end.root_end(), None));
        }
        // At or above 0 at both ends: beyond the level already; a minimum
        // that stays >= 0 means it never came back (a crossing now).
        let trough = piece.sample(stationary_point(piece, &start, &end));
        if trough.h >= 0.0 {
            return Some(piece.crossing_at(&start));
        }
        Some(piece.polish(trough.root_end(), end.root_end(), None))
    }
}

/// The value where the tangents at both ends of a piece meet: an upper
/// bound of a concave function between them.
#[inline]
pub(super) fn tangent_bound(start: &Sample, end: &Sample) -> f64 {
    let dv = start.v - end.v;
    if dv.is_nan() || dv <= 0.0 {
        return f64::INFINITY;
    }
    let t = ((end.h - end.v * end.t) - (start.h - start.v * start.t)) / dv;
    let t = t.clamp(start.t, end.t);
    start.h + start.v * (t - start.t)
}

/// The zero of the velocity on a piece where it is monotone and its end
/// values (of `h = sign (z - level)`) have opposite signs.
pub(super) fn stationary_point(piece: &Piece, start: &Sample, end: &Sample) -> f64 {
    let flip = if start.v < 0.0 { 1.0 } else { -1.0 };
    let w = piece.motion.omega;
    // The velocity's jet: h' to h'''' and h''''' = -w^2 h'''.
    let velocity = |s: &Sample| Jet {
        g: flip * s.v,
        dg: flip * s.a,
        ddg: flip * s.jerk,
        dddg: flip * s.snap,
        ddddg: -(w * w) * (flip * s.jerk),
    };
    let end_of = |s: &Sample| RootEnd {
        t: s.t,
        jet: Some(velocity(s)),
    };
    polish_root(
        |t| velocity(&piece.sample(t)),
        end_of(start),
        end_of(end),
        None,
        TaylorReach::NEVER,
        piece.t0,
        piece.tol,
    )
    .t
}

/// The decisions on a window and its pieces, asked of the piece.
impl Piece<'_> {
    /// See [`earliest_in_piece`].
    #[inline]
    pub(super) fn earliest(&self, start: Sample, end: Sample) -> Option<Crossing> {
        earliest_in_piece(self, start, end)
    }

    /// The sign changes of the acceleration between `first` and `last`,
    /// when a short window decides them. The acceleration
    /// `b sin(theta) - g` keeps one sign on arcs of phase at least
    /// `2 acos|g / b|` long, so a shorter window holds at most one sign
    /// change, and one exactly when the end values differ in sign. In
    /// terms of the window's phase span `du < pi`:
    /// `du < 2 acos r  <=>  cos du > 2 r^2 - 1`.
    #[inline]
    pub(super) fn inflections(&self, first: &Sample, last: &Sample) -> Inflections {
        let motion = self.motion;
        let (b, g, w) = (motion.electric, motion.gravity, motion.omega);
        let ratio = g / b;
        if ratio.is_nan() || ratio.abs() >= 1.0 {
            // |b| <= g: the acceleration never changes sign.
            return Inflections::None;
        }
        // The phase at each end from its acceleration b sin(theta) - g and
        // jerk b w cos(theta) (to round-off, far inside the margins below).
        let phase = |s: &Sample| ((self.sign * s.a + g) / b, self.sign * s.jerk / (b * w));
        let (sin_first, cos_first) = phase(first);
        let (sin_last, cos_last) = phase(last);
        let cos_du = cos_last * cos_first + sin_last * sin_first;
        let short = w * (last.t - first.t) < 3.0 && cos_du > 2.0 * ratio * ratio - 1.0 + 1e-9;
        // End values this far from 0 have a certain sign.
        let margin = 1e-9 * motion.max_acceleration();
        let (a_first, a_last) = (self.sign * first.a, self.sign * last.a);
        if !short || a_first.abs() <= margin || a_last.abs() <= margin {
            return Inflections::Unknown;
        }
        if (a_first > 0.0) == (a_last > 0.0) {
            return Inflections::None;
        }
        // The one sign change: where sin(theta) = g / b with the
        // acceleration b w cos(theta) turning the way it goes. The phase
        // step d from the first sample follows from the rotation between
        // the two phase vectors.
        let turning_up = a_last > 0.0;
        let cos_break =
            (1.0 - ratio * ratio).sqrt() * if turning_up == (b > 0.0) { 1.0 } else { -1.0 };
        let sin_d = ratio * cos_first - cos_break * sin_first;
        let cos_d = cos_break * cos_first + ratio * sin_first;
        let d = sin_d.atan2(cos_d).max(0.0);
        Inflections::One((first.t + d / w).clamp(first.t, last.t))
    }
}
