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
//! Parabolic motion (DC or no field) is solved in closed form.
//!
//! This module knows heights and times only; it knows nothing of grains,
//! plates or events.
//!
//! The files, one step each: `quadratic` (closed forms), `band` (where a
//! root can lie, and the closed-form monotone case), `window` (the split
//! into convex, concave and monotone pieces), `piece` (sampling `h` and
//! the phase), `polish` (the bracketed iteration). The search is on the
//! engine's hot path: the steps called once per search are marked
//! `#[inline]` or `#[inline(always)]`, so that the compiler inlines them
//! across the files as within one; callgrind counts 0.3% more
//! instructions per event than for the same code in one file (the letter's
//! audit scene, 0.05 s), the size of the changes of code layout alone.

mod band;
mod piece;
mod polish;
mod quadratic;
#[cfg(test)]
mod random_tests;
#[cfg(test)]
pub(crate) mod tests;
mod window;

pub use quadratic::earliest_crossing_quadratic;

use crate::model::trajectory::VerticalMotion;
use band::{crossing_while_monotone, for_each_band_window, Drift};
use piece::Piece;
use window::earliest_in_window;

/// Which way the height must cross the level.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// From above to at-or-below (a fall onto the bottom plate).
    Down,
    /// From below to at-or-above (a rise onto the top plate).
    Up,
}

/// How precisely roots are polished.
#[derive(Debug, Clone, Copy, PartialEq)]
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
    fn width(&self, t: f64) -> f64 {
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
