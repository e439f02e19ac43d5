//! The band about the drift: where a root of an AC flight can lie at all.
//!
//! Owns the drift parabola and the height and velocity bands about it
//! ([`Drift`]), the windows of time where the band meets the level, and
//! the common case decided in closed form when the band keeps the height
//! moving towards the level ([`crossing_while_monotone`]). Does not split
//! windows or polish roots itself: it hands those to the piece.

use super::piece::Piece;
use super::polish::RootEnd;
use super::quadratic::{quadratic_near_root, quadratic_nonnegative_set};
use super::Crossing;
use crate::model::trajectory::AcMotion;

/// The drift parabola `D(T) = C(T) - level = d0 + d1 T - g T^2 / 2` of a
/// crossing question, the band half-width `band >= |b| / w^2` about it in
/// which the height lies, and the half-width `velocity_band >= |b| / w`
/// of the velocity about `D'`.
pub(super) struct Drift {
    pub(super) d0: f64,
    pub(super) d1: f64,
    pub(super) g: f64,
    pub(super) band: f64,
    pub(super) velocity_band: f64,
}

impl Drift {
    /// The drift and bands of the AC motion of `piece` about its level,
    /// widened a little so that round-off in the decomposition can never
    /// exclude a true root.
    #[inline]
    pub(super) fn new(piece: &Piece) -> Self {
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
#[inline(always)]
pub(super) fn crossing_while_monotone(
    piece: &Piece,
    drift: &Drift,
    horizon: f64,
) -> Option<Crossing> {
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
#[inline(always)]
pub(super) fn for_each_band_window(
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
