//! Closed-form roots of quadratics: the crossing of parabolic motion (DC
//! or no field) and the edges of the band windows about the drift.
//!
//! Owns the cancellation-free quadratic formula and its uses; knows
//! nothing of the field's sine, samples or polishing.

use super::Direction;

/// The set where `c0 + c1 T + c2 T^2 >= 0`, for `c2 <= 0`: an interval
/// (possibly unbounded), or `None` when empty.
#[inline]
pub(super) fn quadratic_nonnegative_set(c0: f64, c1: f64, c2: f64) -> Option<(f64, f64)> {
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
#[inline]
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
pub(super) fn quadratic_q(c0: f64, c1: f64, c2: f64) -> Option<f64> {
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
