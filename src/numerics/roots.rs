//! Certified earliest roots of the vertical motion `z(T) = level`.
//!
//! Owns the one numerical question every plate hit and every vertical cell
//! crossing asks: after the anchor, when does the height first cross a level
//! in a given direction? The answer must never skip a root, whatever the
//! frequency, amplitude or grazing distance (a missed root is a grain through
//! an electrode), so the search is built from exact bounds, not sampling:
//!
//! 1. `z(T) = C(T) - (b / w^2) sin(theta0 + w T)` with `C` a parabola, so a
//!    root can only lie where `|C(T) - level| <= |b| / w^2`: at most two
//!    windows, in closed form. At high frequency they are tiny.
//! 2. Inside a window, the acceleration `b sin(theta) - g` changes sign only
//!    at analytic instants, between which `z` is convex or concave; each such
//!    piece splits at its one stationary point into monotone parts. A window
//!    shorter than the shortest arc of one acceleration sign holds at most
//!    one such instant, decided by the end values and placed from their
//!    phase; longer windows step through the instants by the field phase.
//! 3. On a monotone part a crossing is bracketed by a sign change and polished
//!    to round-off of the absolute time by safeguarded steps to the root of
//!    the cubic Taylor model of each sample (every trajectory sample gives
//!    height and its first three derivatives from one sine-cosine
//!    evaluation); once that root is so close that the model's remainder is
//!    negligible, the model's own values close the bracket.
//!
//! Most flights never need the windows' samples: the velocity lies within
//! `|b| / w` of the drift's slope, so when that band keeps the height moving
//! towards the level until the height band puts it past the level, the
//! crossing is the one sign change in between, decided in closed form. Its
//! first guess comes from a rough sample (cheap sine and cosine, never used
//! to decide a sign), so that one exact sample usually polishes it.
//!
//! A crossing also carries the field phase at its (rounded) absolute time,
//! turned from the last exact sample, so that callers need no fresh sine
//! and cosine of the absolute time.
//!
//! Parabolic motion (DC or no field) is solved in closed form; a flight
//! under drag goes to [`super::drag_roots`]. The first crossing of a thin
//! slab, which the band cannot decide, is asked of
//! [`super::slab_roots`] first; it polishes with the samples and brackets
//! here.
//!
//! This module knows heights and times only; it knows nothing of grains,
//! plates or events.
//!
//! It is one file of about 1 100 lines (its tests in `roots/`), and
//! `polish_root` one function of about 100, on purpose: the search is the
//! hot path of every plate event, and split into a folder of seven files
//! (closed forms, bands, windows, pieces, polishing; every helper
//! `#[inline]` or `#[inline(always)]`, the same arithmetic) the lone grain
//! ran 6% slower (CPU time, seven alternated pairs, `edgran run
//! data/scenes/letter-single-grain.toml --duration 20000`, 2026-12-22)
//! and took 2% more instructions
//! (callgrind, `--duration 200`: 72.1 against 70.8 million), because the
//! compiler no longer inlined across the files as it does within one.

use crate::model::trajectory::{AcMotion, VerticalKinematics, VerticalMotion};
use std::cell::Cell;
use std::f64::consts::{PI, TAU};

/// Which way the height must cross the level.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// From above to at-or-below (a fall onto the bottom plate).
    Down,
    /// From below to at-or-above (a rise onto the top plate).
    Up,
}

/// How precisely roots are polished.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RootTolerance {
    /// Relative tolerance on the absolute event time; 0 means round-off.
    pub relative: f64,
}

impl Default for RootTolerance {
    fn default() -> Self {
        RootTolerance { relative: 0.0 }
    }
}

impl RootTolerance {
    /// Bracket width at which polishing stops, for an event near absolute
    /// time `t` (a few ulps of `t` at round-off).
    #[inline]
    pub(crate) fn width(&self, t: f64) -> f64 {
        let scale = t.abs().max(1e-300);
        (4.0 * f64::EPSILON).max(self.relative) * scale
    }
}

/// A crossing found by [`earliest_crossing`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    /// Time after the anchor, s.
    pub time: f64,
    /// Vertical velocity `z'` at that time, m/s (from the last sample of
    /// the search, so that callers need not evaluate the flight again).
    pub velocity: f64,
    /// `sin` and `cos` of the field phase `theta0 + w T` at the absolute
    /// time `t0 + time` as rounded, when the search sampled the field (AC
    /// flights): the last sample's phase turned by the short remaining
    /// step, so that callers need not take the sine and cosine of the
    /// absolute time again.
    pub phase: Option<(f64, f64)>,
}

/// The earliest `T` in `[0, horizon]` at which `z(T)` crosses `level` in
/// `direction`. A grain already on the far side of the level and moving
/// further that way crosses at `T = 0`; one on the level moving away does
/// not. `t0` is the absolute anchor time (it sets the round-off scale).
pub fn earliest_crossing(
    motion: &VerticalMotion,
    level: f64,
    direction: Direction,
    horizon: f64,
    t0: f64,
    tol: RootTolerance,
) -> Option<Crossing> {
    if horizon.is_nan() || horizon < 0.0 {
        return None;
    }
    if motion.drag != 0.0 {
        return super::drag_roots::earliest_crossing_dragged(
            motion, level, direction, horizon, t0, tol,
        );
    }
    if motion.is_parabolic() {
        let acc = motion.constant_acceleration();
        return earliest_crossing_quadratic(
            motion.z0 - level,
            motion.vz0,
            0.5 * acc,
            direction,
            horizon,
        )
        .map(|time| Crossing {
            time,
            velocity: motion.vz0 + acc * time,
            phase: None,
        });
    }
    let piece = Piece::new(motion, level, direction, t0, tol);
    let drift = Drift::new(&piece);
    if let Some(found) = crossing_while_monotone(&piece, &drift, horizon) {
        return Some(found);
    }
    let Drift {
        d0, d1, g, band, ..
    } = drift;
    let mut found = None;
    for_each_band_window(d0, d1, g, band, horizon, |lo, hi| {
        found = earliest_in_window(&piece, lo, hi);
        found.is_some()
    });
    found
}

/// The drift parabola `D(T) = C(T) - level = d0 + d1 T - g T^2 / 2` of a
/// crossing question, the band half-width `band >= |b| / w^2` about it in
/// which the height lies, and the half-width `velocity_band >= |b| / w`
/// of the velocity about `D'`.
struct Drift {
    d0: f64,
    d1: f64,
    g: f64,
    band: f64,
    velocity_band: f64,
}

impl Drift {
    /// The drift and bands of the AC motion of `piece` about its level,
    /// widened a little so that round-off in the decomposition can never
    /// exclude a true root.
    #[inline]
    fn new(piece: &Piece) -> Self {
        let (motion, level) = (piece.motion, piece.level);
        // The drift of z - level: that of h = sign (z - level) turned
        // back (a change of sign is exact), from constants of its own so
        // that it need not wait for the sign's products.
        let drift = AcMotion::about_level(motion, level, 1.0).drift();
        Drift {
            d0: drift.offset,
            d1: drift.slope,
            g: motion.gravity,
            band: drift.height_amplitude * (1.0 + 1e-9) + 1e-15 * (level.abs() + motion.z0.abs()),
            velocity_band: drift.velocity_amplitude * (1.0 + 1e-9) + 1e-15 * motion.vz0.abs(),
        }
    }
}

/// The common case decided in closed form, without sampling the band
/// windows: the anchor is short of the level (`h(0) < 0`), the band puts
/// the height certainly past the level at a time `X` (`h(X) > 0`), and
/// the velocity band `|z' - D'| <= |b| / w` keeps `h` strictly rising on
/// `[0, X]`. Then the one sign change of `h` on `[0, X]` is the earliest
/// crossing, and it is polished from a first guess at the drift's own
/// crossing, refined by one model step on a rough sample ([`Piece::scout`]).
/// `None` when any premise fails (the general search decides).
fn crossing_while_monotone(piece: &Piece, drift: &Drift, horizon: f64) -> Option<Crossing> {
    let Drift {
        d0,
        d1,
        g,
        band,
        velocity_band,
    } = *drift;
    let start = piece.sample_at_anchor();
    let rising = piece.sign > 0.0;
    // The drift heads for the level (else the velocity band below fails
    // too); then every root wanted here is the parabola's near root.
    let towards = if rising { d1 > 0.0 } else { d1 < 0.0 };
    if !(start.h < 0.0 && g > 0.0 && towards) {
        return None;
    }
    // The drift's own crossing, for the first guess, worked out alongside
    // X (it does not wait for it).
    let drift_root = quadratic_near_root(d0, d1, -0.5 * g);
    // Up: the first time D = band; down: the last time D = -band.
    let (x, monotone) = if rising {
        let past = quadratic_near_root(d0 - band, d1, -0.5 * g)?;
        // z' >= D' - |b|/w, and D' falls: its least value on [0, X] is at X.
        (past, d1 - g * past > velocity_band)
    } else {
        let past = quadratic_near_root(d0 + band, d1, -0.5 * g)?;
        // z' <= D' + |b|/w, and D' is largest at T = 0.
        (past, d1 + velocity_band < 0.0)
    };
    if !(monotone && x > 0.0 && x <= horizon) {
        return None;
    }
    // First guess: the drift's own crossing (else a Newton step back from
    // X towards it), refined by one model step on a rough sample there,
    // which usually lands so close that one exact sample closes the bracket.
    let guess = piece.scout(drift_root.unwrap_or_else(|| x - band / (d1 - g * x).abs()));
    let end = RootEnd { t: x, jet: None };
    Some(piece.polish(start.root_end(), end, Some(guess)))
}

/// Calls `visit(lo, hi)` in time order on the parts of `[0, horizon]` where
/// `|d0 + d1 T - g T^2 / 2| <= band`, until `visit` returns true.
fn for_each_band_window(
    d0: f64,
    d1: f64,
    g: f64,
    band: f64,
    horizon: f64,
    mut visit: impl FnMut(f64, f64) -> bool,
) {
    // Where the drift is above -band: D + band >= 0.
    let above_lower = quadratic_nonnegative_set(d0 + band, d1, -0.5 * g);
    // Where the drift is above +band (root impossible there): D - band > 0.
    let above_upper = quadratic_nonnegative_set(d0 - band, d1, -0.5 * g);
    // Window = above_lower minus interior of above_upper, clipped to [0, horizon].
    let (lo, hi) = match above_lower {
        Some(iv) => iv,
        None => return,
    };
    let lo = lo.max(0.0);
    let hi = hi.min(horizon);
    if lo > hi {
        return;
    }
    match above_upper {
        Some((ulo, uhi)) if ulo < uhi => {
            // Two candidate parts: [lo, ulo] and [uhi, hi].
            if ulo >= lo && visit(lo, ulo.min(hi)) {
                return;
            }
            if uhi <= hi {
                visit(uhi.max(lo), hi);
            }
        }
        _ => {
            visit(lo, hi);
        }
    }
}

/// The set where `c0 + c1 T + c2 T^2 >= 0`, for `c2 <= 0`: an interval
/// (possibly unbounded), or `None` when empty.
fn quadratic_nonnegative_set(c0: f64, c1: f64, c2: f64) -> Option<(f64, f64)> {
    if c2 == 0.0 {
        if c1 == 0.0 {
            return if c0 >= 0.0 {
                Some((f64::NEG_INFINITY, f64::INFINITY))
            } else {
                None
            };
        }
        let r = -c0 / c1;
        return if c1 > 0.0 {
            Some((r, f64::INFINITY))
        } else {
            Some((f64::NEG_INFINITY, r))
        };
    }
    let (r1, r2) = quadratic_roots(c0, c1, c2)?;
    Some((r1, r2))
}

/// Real roots `r1 <= r2` of `c0 + c1 T + c2 T^2` (`c2 != 0`), computed
/// without cancellation.
pub(super) fn quadratic_roots(c0: f64, c1: f64, c2: f64) -> Option<(f64, f64)> {
    let q = quadratic_q(c0, c1, c2)?;
    let (a, b) = if q == 0.0 {
        (0.0, 0.0)
    } else {
        (q / c2, c0 / q)
    };
    Some(if a <= b { (a, b) } else { (b, a) })
}

/// The root of `c0 + c1 T + c2 T^2` (`c1 != 0`) that a small curvature
/// moves least, `c0 / q` of [`quadratic_roots`]: for `c2 < 0` the smaller
/// root when `c1 > 0` and the larger when `c1 < 0`, the one a drift
/// heading for the level meets. One quotient instead of two and no
/// ordering.
#[inline]
pub(super) fn quadratic_near_root(c0: f64, c1: f64, c2: f64) -> Option<f64> {
    Some(c0 / quadratic_q(c0, c1, c2)?)
}

/// `q = -(c1 + sign(c1) sqrt(c1^2 - 4 c2 c0)) / 2`, whose quotients `q /
/// c2` and `c0 / q` are the roots of `c0 + c1 T + c2 T^2` without
/// cancellation; `None` when the roots are not real.
#[inline]
fn quadratic_q(c0: f64, c1: f64, c2: f64) -> Option<f64> {
    let disc = c1 * c1 - 4.0 * c2 * c0;
    if disc < 0.0 {
        return None;
    }
    // (`copysign`, not a product with `signum`: the same value, without
    // a multiplication on the way to the root.)
    Some(-0.5 * (c1 + disc.sqrt().copysign(c1)))
}

/// Earliest crossing of `f(T) = f0 + f1 T + f2 T^2` through zero in
/// `direction`, in `[0, horizon]`.
pub fn earliest_crossing_quadratic(
    f0: f64,
    f1: f64,
    f2: f64,
    direction: Direction,
    horizon: f64,
) -> Option<f64> {
    // Reduce Up to Down by reflecting the height.
    let (f0, f1, f2) = match direction {
        Direction::Down => (f0, f1, f2),
        Direction::Up => (-f0, -f1, -f2),
    };
    // Already at or past the level and moving on: now.
    if f0 <= 0.0 && (f1 < 0.0 || (f1 == 0.0 && f2 < 0.0)) {
        return Some(0.0);
    }
    let root = if f2 == 0.0 {
        if f1 < 0.0 {
            Some(-f0 / f1)
        } else {
            None
        }
    } else {
        // A downward crossing is a root where the slope f1 + 2 f2 T < 0.
        quadratic_roots(f0, f1, f2).and_then(|(r1, r2)| {
            let slope = |r: f64| f1 + 2.0 * f2 * r;
            [r1, r2]
                .into_iter()
                .find(|&r| r >= 0.0 && (slope(r) < 0.0 || (slope(r) == 0.0 && f2 < 0.0)))
        })
    };
    root.filter(|&r| r <= horizon).map(|r| r.max(0.0))
}

/// The earliest crossing inside one band window `[lo, hi]`: split at the
/// instants where the acceleration changes sign, then at stationary points.
fn earliest_in_window(piece: &Piece, lo: f64, hi: f64) -> Option<Crossing> {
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
enum Inflections {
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
fn earliest_in_long_window(piece: &Piece, first: Sample, hi: f64) -> Option<Crossing> {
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

/// `h = sign (z - level)` and its first four derivatives at time `t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Sample {
    t: f64,
    pub(super) h: f64,
    pub(super) v: f64,
    pub(super) a: f64,
    jerk: f64,
    /// `h'''' = -w^2 (h'' + sign g)`.
    snap: f64,
}

impl Sample {
    /// `h` and its derivatives.
    #[inline]
    fn jet(&self) -> Jet {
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
    motion: &'a VerticalMotion,
    /// The motion of `h = sign (z - level)` itself, ready to sample: the
    /// sign and the level folded into its constants (exact but for the
    /// rounding of `z0 - level`), so that no sample waits for them.
    h_motion: AcMotion,
    level: f64,
    /// +1 for an upward crossing, -1 for a downward one: the crossing is
    /// always `h = sign (z - level)` rising through 0.
    sign: f64,
    t0: f64,
    tol: RootTolerance,
    /// How far the cubic Taylor model of `h` may stand in for a sample.
    taylor: TaylorReach,
    /// The time of the last sample and `sin` and `cos` of the field phase
    /// there, from which the phase at the crossing follows.
    last_phase: Cell<(f64, f64, f64)>,
}

impl<'a> Piece<'a> {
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
    fn sample(&self, t: f64) -> Sample {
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
    fn phase_at(&self, t: f64) -> (f64, f64) {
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
    fn scout(&self, t: f64) -> f64 {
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
    fn sample_of(&self, t: f64, k: VerticalKinematics) -> Sample {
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
    fn sample_of_h(&self, t: f64, k: VerticalKinematics) -> Sample {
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
    fn crossing_at(&self, s: &Sample) -> Crossing {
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

    /// See [`earliest_in_piece`].
    #[inline]
    fn earliest(&self, start: Sample, end: Sample) -> Option<Crossing> {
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
    fn inflections(&self, first: &Sample, last: &Sample) -> Inflections {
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

/// The earliest crossing on a piece where `z` is convex or concave.
///
/// The velocity is monotone on the piece, so `z` has at most one interior
/// extremum. Most pieces are decided from the end values alone; the
/// extremum is located only when the answer depends on it.
fn earliest_in_piece(piece: &Piece, start: Sample, end: Sample) -> Option<Crossing> {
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
fn tangent_bound(start: &Sample, end: &Sample) -> f64 {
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
fn stationary_point(piece: &Piece, start: &Sample, end: &Sample) -> f64 {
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

/// A function `g` and its first four derivatives at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Jet {
    g: f64,
    dg: f64,
    ddg: f64,
    dddg: f64,
    ddddg: f64,
}

impl Jet {
    /// `g` and `g'` `d` later from their cubic Taylor models about this
    /// instant (errors of fourth order in `d`).
    #[inline]
    fn model(&self, d: f64) -> (f64, f64) {
        let sixth = 1.0 / 6.0;
        let g = self.g + d * (self.dg + d * (0.5 * self.ddg + d * (self.dddg * sixth)));
        let dg = self.dg + d * (self.ddg + d * (0.5 * self.dddg + d * (self.ddddg * sixth)));
        (g, dg)
    }

    /// The step to the root of the cubic Taylor model nearest this instant
    /// by its series in Newton's step `n = -g / g'`:
    /// `n - c2 n^2 + (2 c2^2 - c3) n^3` with `c2 = g'' / 2g'` and
    /// `c3 = g''' / 6g'` (an error of fourth order in `n`), from one
    /// quotient: for the last steps of a polish, where `n` is tiny.
    #[inline]
    fn series_step(&self) -> f64 {
        let inverse = 1.0 / self.dg;
        let n = -self.g * inverse;
        let c2 = 0.5 * self.ddg * inverse;
        let c3 = (self.dddg * (1.0 / 6.0)) * inverse;
        n + (n * n) * (n * (2.0 * c2 * c2 - c3) - c2)
    }

    /// The step to the root of the cubic Taylor model nearest this instant:
    /// Halley's step on `g`, refined by one Newton step on the model (an
    /// error of fourth order in the distance to the root).
    #[inline]
    fn model_step(&self) -> f64 {
        let d = -halley_step(self.g, self.dg, self.ddg);
        let (g, dg) = self.model(d);
        let refined = d - g / dg;
        // A refinement is a small correction, or the model is not to be trusted.
        if (refined - d).abs() <= 0.5 * d.abs() {
            refined
        } else {
            d
        }
    }
}

/// One end of a root bracket: its time and, when it was sampled, `g` and
/// its derivatives there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct RootEnd {
    t: f64,
    jet: Option<Jet>,
}

impl RootEnd {
    /// An end at `t` known to be on its side of the root by a bound, not
    /// by a sample.
    #[inline]
    pub(super) fn unsampled(t: f64) -> Self {
        RootEnd { t, jet: None }
    }
}

/// How far from a sample the cubic Taylor model of `g` is as good as a
/// sample: while its remainder `|g''''| d^4 / 24` is negligible (that of
/// `g'` is smaller by the factor `w d`, for the motions here).
#[derive(Debug, Clone, Copy, PartialEq)]
struct TaylorReach {
    /// A bound on `|g''''|`.
    fourth: f64,
    /// A negligible error in `g`.
    negligible: f64,
}

impl TaylorReach {
    /// The model never stands in for a sample.
    const NEVER: TaylorReach = TaylorReach {
        fourth: f64::INFINITY,
        negligible: 0.0,
    };

    /// True when the model's remainder `d` away is negligible.
    #[inline]
    fn reaches(&self, d: f64) -> bool {
        let d2 = d * d;
        self.fourth * (d2 * d2) <= 24.0 * self.negligible
    }
}

/// The root found by [`polish_root`]: its time and `g'` there.
#[derive(Debug, Clone, Copy, PartialEq)]
struct RootPoint {
    t: f64,
    dg: f64,
}

/// Halley's correction `x - x_next` at a point with `g`, `g'`, `g''`:
/// cubically convergent; Newton's where Halley's denominator is not safely
/// positive.
#[inline]
fn halley_step(g: f64, dg: f64, ddg: f64) -> f64 {
    let denominator = 2.0 * dg * dg - g * ddg;
    if denominator > dg * dg {
        2.0 * g * dg / denominator
    } else {
        g / dg
    }
}

/// Safeguarded iteration on `g` with `g(low) < 0 <= g(high)` and a single
/// sign change between; `eval` gives `g` and its first four derivatives.
/// Each step goes to the root of the cubic Taylor model about the last
/// sample (fourth-order convergence); once that root is so close that the
/// model's remainder is negligible (`taylor`), the model's values on
/// either side of it close the bracket without further samples. Returns a
/// point where `g >= 0` within the tolerance of the crossing (the first
/// representable instant at or past it), and `g'` there. `guess` is the
/// first point to sample, if it lies inside the bracket. (About 100
/// lines: kept whole with the module, see the module documentation.)
#[inline(always)]
fn polish_root(
    eval: impl Fn(f64) -> Jet,
    low: RootEnd,
    high: RootEnd,
    guess: Option<f64>,
    taylor: TaylorReach,
    t0: f64,
    tol: RootTolerance,
) -> RootPoint {
    let mut b = Bracket {
        lo: low.t,
        hi: high.t,
        hi_dg: high.jet.map(|j| j.dg),
    };
    // Start from the guess, else from a model step off the end nearer the
    // root (by Newton's distance), else from the false-position point.
    let off = |end: &RootEnd| {
        end.jet
            .map(|j| (end.t + j.model_step(), (j.g / j.dg).abs()))
    };
    let mut x = match guess {
        Some(x) if b.inside(x) => x,
        _ => match (off(&low), off(&high)) {
            (Some(l), Some(h)) => {
                if l.1 <= h.1 {
                    l.0
                } else {
                    h.0
                }
            }
            (Some(l), None) => l.0,
            (None, Some(h)) => h.0,
            (None, None) => f64::NAN,
        },
    };
    if !b.inside(x) {
        x = match (low.jet, high.jet) {
            (Some(l), Some(h)) if h.g > l.g => b.lo + (b.hi - b.lo) * (-l.g / (h.g - l.g)),
            _ => b.middle(),
        };
    }
    if !b.inside(x) {
        x = b.middle();
    }
    for _ in 0..200 {
        let width = tol.width(t0 + b.hi);
        if b.hi - b.lo <= width {
            break;
        }
        let s = eval(x);
        b.narrow(x, s.g, s.dg);
        if b.hi - b.lo <= width {
            break;
        }
        // The model's root by its series about Newton's step (one quotient,
        // no branch; the bracket is closed by the checks below, however good
        // the step).
        let d = s.series_step();
        let next = x + d;
        // (A step that lands on an end, d = 0 included, has converged: it
        // goes to the probes, not to bisection.)
        x = if !next.is_finite() {
            b.middle()
        } else if taylor.reaches(d.abs() + width) {
            // The model is as good as a sample this close: its values a
            // quarter of the tolerance either side of its root close the
            // bracket.
            for p in [next - 0.25 * width, next + 0.25 * width] {
                if b.inside(p) {
                    let (gp, dgp) = s.model(p - x);
                    b.narrow(p, gp, dgp);
                }
            }
            if b.inside(next) {
                next
            } else {
                b.middle()
            }
        } else if d.abs() <= width {
            // Converged from one side: one probe on the other side of the
            // root estimate, as close as still closes the bracket.
            let probe = if s.g >= 0.0 {
                (next - 0.5 * width).max(b.hi - width)
            } else {
                (next + 0.5 * width).min(b.lo + width)
            };
            let probe = probe.clamp(b.lo, b.hi);
            let p = eval(probe);
            b.narrow(probe, p.g, p.dg);
            b.middle()
        } else if b.inside(next) {
            next
        } else {
            b.middle()
        };
    }
    let dg = b.hi_dg.unwrap_or_else(|| eval(b.hi).dg);
    RootPoint { t: b.hi, dg }
}

/// The bracket of [`polish_root`]: `g < 0` at `lo`, `g >= 0` at `hi`, and
/// `g'` at `hi` once it has been sampled there.
struct Bracket {
    lo: f64,
    hi: f64,
    hi_dg: Option<f64>,
}

impl Bracket {
    /// True strictly inside.
    #[inline]
    fn inside(&self, x: f64) -> bool {
        x > self.lo && x < self.hi
    }

    #[inline]
    fn middle(&self) -> f64 {
        0.5 * (self.lo + self.hi)
    }

    /// The bracket after learning `g` and `g'` at `x` inside it.
    #[inline]
    fn narrow(&mut self, x: f64, g: f64, dg: f64) {
        // Selects, not a branch: which side a probe lands on is a coin toss
        // the branch predictor loses.
        let above = g >= 0.0;
        self.hi = if above { x } else { self.hi };
        self.lo = if above { self.lo } else { x };
        self.hi_dg = if above { Some(dg) } else { self.hi_dg };
    }
}

#[cfg(test)]
pub(crate) mod tests;

#[cfg(test)]
mod random_tests;
