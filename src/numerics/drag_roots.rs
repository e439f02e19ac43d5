//! Certified earliest roots of `z(T) = level` for a flight under drag
//! (`model::drag`): the question of [`super::roots::earliest_crossing`]
//! when the drag rate is not zero.
//!
//! The vacuum search leans on the flight being a parabola plus a sinusoid;
//! under drag it is not, so this one rests on a bound alone. With `h =
//! +-(z - level)` (positive on the near side) and `|h''| <= A` from any
//! instant on ([`crate::model::drag::DragBounds`], which only decays),
//! `h(T + d) >= h + h' d - A d^2 / 2`, so stepping to the root of that
//! parabola can never pass a root, and near a simple root the steps shrink
//! quadratically (conservative advancement). A grain starting on the level
//! and leaving it (a rebound, a lift-off, a zone face just crossed) steps
//! by the Taylor bound of an order that moves it away (`h' > 0`; `h' >= 0`
//! and `h'' > 0`; `h', h'' >= 0` and `h''' > 0`), and every step takes the
//! longest of these safe steps and the one above. The search
//! stops when a step is below round-off of the absolute time: the crossing
//! is then that instant, never late. A search that has not decided after
//! [`MAX_STEPS`] steps (a graze closer than round-off can separate) reports
//! a crossing where it stands: early, never late.
//!
//! This module knows heights and times only.

use super::roots::{Crossing, Direction, RootTolerance};
use crate::model::drag::{DragBounds, DraggedKinematics};
use crate::model::trajectory::VerticalMotion;

/// Steps before a search reports a graze as a crossing.
pub const MAX_STEPS: usize = 100_000;

/// `h`, `h'`, `h''`, `h'''` of a sample, `h = sign (z - level)`.
#[derive(Debug, Clone, Copy)]
struct Jet {
    h: f64,
    h1: f64,
    h2: f64,
    h3: f64,
}

impl Jet {
    #[inline]
    fn of(k: &DraggedKinematics, level: f64, sign: f64) -> Self {
        Jet {
            h: sign * (k.height - level),
            h1: sign * k.velocity,
            h2: sign * k.acceleration,
            h3: sign * k.jerk,
        }
    }

    /// At or past the level and moving on (or pushed on): a crossing now.
    #[inline]
    fn crossing_now(&self) -> bool {
        self.h1 < 0.0 || (self.h1 == 0.0 && self.h2 < 0.0)
    }
}

/// The earliest `T` in `[0, horizon]` at which the dragged `motion`
/// crosses `level` in `direction` (the contract of
/// [`super::roots::earliest_crossing`]; `phase` is not given).
pub fn earliest_crossing_dragged(
    motion: &VerticalMotion,
    level: f64,
    direction: Direction,
    horizon: f64,
    t0: f64,
    tol: RootTolerance,
) -> Option<Crossing> {
    let flight = motion.dragged();
    let sign = match direction {
        Direction::Down => 1.0,
        Direction::Up => -1.0,
    };
    let crossing = |t: f64, k: &DraggedKinematics| Crossing {
        time: t,
        velocity: k.velocity,
        phase: None,
    };
    let mut t = 0.0;
    let mut k = flight.kinematics(0.0);
    let start = Jet::of(&k, level, sign);
    if start.h <= 0.0 && start.crossing_now() {
        return Some(crossing(0.0, &k));
    }
    for _ in 0..MAX_STEPS {
        let jet = Jet::of(&k, level, sign);
        let bounds = flight.bounds(&k);
        let on_level = jet.h <= height_roundoff(level, k.height);
        let step = if on_level {
            if jet.crossing_now() {
                // Within round-off of the height, on the near side: one
                // Newton step puts the time at the root to round-off of
                // the time (its overshoot, `A (h / h')^2 / h'`, is far
                // below it).
                if t > 0.0 && jet.h > 0.0 && jet.h1 < 0.0 {
                    let t = t + jet.h / -jet.h1;
                    return Some(crossing(t, &flight.kinematics(t)));
                }
                return Some(crossing(t, &k));
            }
            let step = escape_step(&jet, &bounds);
            if step == 0.0 {
                // Nothing moves it off the level: it stays (no force) or
                // it turns back at once.
                return if bounds.second == 0.0 {
                    None
                } else {
                    Some(crossing(t, &k))
                };
            }
            step
        } else {
            // The longest of the safe steps: a grain that starts slowly
            // (a lift-off) is told apart from the level by its higher
            // derivatives long before its slope does.
            advance_step(jet.h, jet.h1, bounds.second).max(escape_step(&jet, &bounds))
        };
        let next = t + step;
        if next.is_nan() || next > horizon {
            return None;
        }
        let converged = next - t <= tol.width(t0 + t);
        let before = t;
        t = next;
        k = flight.kinematics(t);
        if converged {
            return Some(crossing(t, &k));
        }
        let h = Jet::of(&k, level, sign).h;
        if h < -height_roundoff(level, k.height) {
            // Past the level by more than round-off (only round-off of
            // the bound can do it): the root is in between.
            return Some(bisect(&flight, level, sign, before, t, t0, tol));
        }
    }
    Some(crossing(t, &k))
}

/// Round-off of `h = +-(height - level)`: a few ulps of the heights it
/// is made of.
#[inline]
fn height_roundoff(level: f64, height: f64) -> f64 {
    16.0 * f64::EPSILON * (level.abs() + height.abs())
}

/// The step from `h > 0` (slope `h1`) to the root of `h + h1 d - A d^2 / 2`.
#[inline]
fn advance_step(h: f64, h1: f64, a: f64) -> f64 {
    if a == 0.0 {
        return if h1 < 0.0 { -h / h1 } else { f64::INFINITY };
    }
    let disc = (h1 * h1 + 2.0 * a * h).sqrt();
    if h1 < 0.0 {
        2.0 * h / (disc - h1)
    } else {
        (h1 + disc) / a
    }
}

/// The longest step over which a Taylor bound of order 1, 2 or 3 whose
/// lower terms are all `>= 0` (so that they can only help) stays positive:
/// `h' d - A d^2 / 2`, `h'' d^2 / 2 - B3 d^3 / 6`, `h''' d^3 / 6 - B4 d^4 /
/// 24`; 0 when none applies.
#[inline]
fn escape_step(jet: &Jet, bounds: &DragBounds) -> f64 {
    let h = jet.h.max(0.0);
    let mut step: f64 = 0.0;
    if jet.h1 > 0.0 {
        step = step.max(advance_step(h, jet.h1, bounds.second));
    }
    if jet.h1 >= 0.0 && jet.h2 > 0.0 {
        // h2 d^2 / 2 - B3 d^3 / 6 >= 0.
        step = step.max(3.0 * jet.h2 / bounds.third);
    }
    if jet.h1 >= 0.0 && jet.h2 >= 0.0 && jet.h3 > 0.0 {
        // h3 d^3 / 6 - B4 d^4 / 24 >= 0.
        step = step.max(4.0 * jet.h3 / bounds.fourth);
    }
    step
}

/// The root between `lo` (near side) and `hi` (far side), by bisection to
/// the tolerance; the far end.
fn bisect(
    flight: &crate::model::drag::DraggedMotion,
    level: f64,
    sign: f64,
    mut lo: f64,
    mut hi: f64,
    t0: f64,
    tol: RootTolerance,
) -> Crossing {
    while hi - lo > tol.width(t0 + hi) {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if Jet::of(&flight.kinematics(mid), level, sign).h > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Crossing {
        time: hi,
        velocity: flight.kinematics(hi).velocity,
        phase: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numerics::roots::earliest_crossing;
    use rand::{RngExt, SeedableRng};

    fn dragged(z0: f64, vz0: f64, b: f64, w: f64, th0: f64, gamma: f64) -> VerticalMotion {
        VerticalMotion {
            drag: gamma,
            ..crate::numerics::roots::tests::ac(z0, vz0, b, w, th0)
        }
    }

    /// The first sign change on a fine grid, refined by bisection.
    fn brute(m: &VerticalMotion, level: f64, down: bool, horizon: f64, n: usize) -> Option<f64> {
        let h = |t: f64| {
            let z = m.kinematics(t).height - level;
            if down {
                z
            } else {
                -z
            }
        };
        let mut prev = 0.0;
        for i in 1..=n {
            let t = horizon * i as f64 / n as f64;
            if h(t) <= 0.0 {
                let (mut lo, mut hi) = (prev, t);
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    if h(mid) > 0.0 {
                        lo = mid
                    } else {
                        hi = mid
                    }
                }
                return Some(hi);
            }
            prev = t;
        }
        None
    }

    /// Never later than the first sign change on a fine grid, and at it
    /// to round-off when the grid brackets a clean crossing, for random
    /// flights (AC and DC, weak and strong drag) from inside the gap.
    #[test]
    fn never_later_than_brute_force() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        let (lo_level, hi_level) = (17.5e-6, 1.5e-3 - 17.5e-6);
        for case in 0..400 {
            let w = [0.0, 2.0 * std::f64::consts::PI * 40.0, 1500.0][case % 3];
            let gamma = [0.3, 30.0, 3000.0][(case / 3) % 3];
            let z0 = rng.random_range(lo_level..hi_level);
            let m = dragged(
                z0,
                rng.random_range(-0.5..0.5),
                rng.random_range(-200.0..200.0),
                w,
                rng.random_range(0.0..std::f64::consts::TAU),
                gamma,
            );
            let horizon = 0.05;
            for (level, dir, down) in [
                (lo_level, Direction::Down, true),
                (hi_level, Direction::Up, false),
            ] {
                let found =
                    earliest_crossing(&m, level, dir, horizon, 0.0, RootTolerance::default());
                let want = brute(&m, level, down, horizon, 20_000);
                match (found, want) {
                    (Some(c), Some(t)) => {
                        assert!(
                            c.time <= t * (1.0 + 1e-12) + 1e-18,
                            "case {case}: {c:?} after {t}"
                        );
                        // Earlier only at a graze the grid did not resolve.
                        let z = m.kinematics(c.time).height;
                        assert!(
                            (z - level).abs() < 1e-15,
                            "case {case}: {c:?} is off the level by {}",
                            z - level
                        );
                    }
                    (Some(c), None) => {
                        let z = m.kinematics(c.time).height;
                        assert!((z - level).abs() < 1e-15, "case {case}: {c:?} no crossing");
                    }
                    (None, Some(t)) => panic!("case {case}: missed the crossing at {t} ({m:?})"),
                    (None, None) => {}
                }
            }
        }
    }

    /// A grain resting on the bottom level, lifted by a net upward
    /// acceleration, does not "cross" it at once.
    #[test]
    fn a_liftoff_leaves_the_level() {
        let a = 17.5e-6;
        let m = VerticalMotion {
            z0: a,
            vz0: 0.0,
            ..dragged(a, 0.0, 30.0, 251.0, 0.6, 30.0)
        };
        assert!(m.kinematics(0.0).acceleration > 0.0);
        let c = earliest_crossing(&m, a, Direction::Down, 0.05, 0.0, RootTolerance::default());
        assert!(c.is_none_or(|c| c.time > 1e-4), "{c:?}");
    }
}
