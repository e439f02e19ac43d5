//! Plate hits of a flier: the earliest root of `z = a` (falling) or
//! `z = H - a` (rising).

use crate::model::trajectory::VerticalMotion;
use crate::numerics::roots::{earliest_crossing, Direction, RootTolerance};

/// Which plate a flier meets first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum PlateStatus {
    /// It lands on the bottom plate.
    Bottom,
    /// It reaches the top plate.
    Top,
    /// It meets neither before the horizon.
    Neither,
}

/// The answer of [`time_of_impact_grain_plates`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlateHit {
    /// Which plate.
    pub status: PlateStatus,
    /// Time after the anchor, s (the horizon when `Neither`).
    pub time: f64,
    /// Vertical velocity at the hit, m/s (from the search's last sample; 0
    /// when `Neither`).
    pub velocity: f64,
    /// `sin` and `cos` of the field phase at the hit, when the search
    /// sampled the field there (see [`crate::numerics::roots::Crossing::phase`]).
    pub phase: Option<(f64, f64)>,
}

impl PlateHit {
    /// No plate hit before `horizon` (after the anchor, s).
    #[inline]
    pub fn neither(horizon: f64) -> Self {
        PlateHit {
            status: PlateStatus::Neither,
            time: horizon,
            velocity: 0.0,
            phase: None,
        }
    }
}

/// False when a flier at `distance >= 0` from a plate level, moving away
/// from it at `speed >= 0`, cannot be back on it by `horizon`: its distance
/// is at least `distance + speed T - A T^2 / 2` with `A` the largest
/// acceleration, and that parabola is still positive a little after the
/// horizon (against round-off: a relative 1e-9 in time is far more than
/// the rounding of its terms near the root). True when the premises fail,
/// so that the plate is searched. (No square root or quotient: the value of
/// the bound, not its root.)
#[inline]
fn may_return_by(motion: &VerticalMotion, distance: f64, speed: f64, horizon: f64) -> bool {
    let a = motion.max_acceleration();
    if !(distance >= 0.0 && speed >= 0.0 && a > 0.0) {
        return true;
    }
    let t = horizon * (1.0 + 1e-9);
    let bound = distance + t * (speed - 0.5 * a * t);
    // (A NaN bound searches too.)
    bound.is_nan() || bound <= 0.0
}

/// The first plate contact of a grain of radius `radius` in a gap `gap`
/// moving with `motion`, within `horizon` of its anchor at absolute `t0`.
#[inline(always)]
pub fn time_of_impact_grain_plates(
    motion: &VerticalMotion,
    radius: f64,
    gap: f64,
    horizon: f64,
    t0: f64,
    tol: RootTolerance,
) -> PlateHit {
    let (bottom_level, top_level) = (radius, gap - radius);
    // The plate ahead first, then the one behind up to the first hit ahead;
    // the one behind is skipped when it cannot be reached that soon.
    let (top, bottom) = if motion.vz0 < 0.0 {
        let bottom = earliest_crossing(motion, bottom_level, Direction::Down, horizon, t0, tol);
        let top_horizon = bottom.map_or(horizon, |c| c.time);
        let top = may_return_by(motion, top_level - motion.z0, -motion.vz0, top_horizon)
            .then(|| earliest_crossing(motion, top_level, Direction::Up, top_horizon, t0, tol))
            .flatten();
        (top, bottom)
    } else {
        // The top first also at rest: its band window is usually empty.
        let top = earliest_crossing(motion, top_level, Direction::Up, horizon, t0, tol);
        let bottom_horizon = top.map_or(horizon, |c| c.time);
        let bottom = may_return_by(motion, motion.z0 - bottom_level, motion.vz0, bottom_horizon)
            .then(|| {
                earliest_crossing(
                    motion,
                    bottom_level,
                    Direction::Down,
                    bottom_horizon,
                    t0,
                    tol,
                )
            })
            .flatten();
        (top, bottom)
    };
    match (bottom, top) {
        (_, Some(t)) if bottom.is_none_or(|b| t.time < b.time) => PlateHit {
            status: PlateStatus::Top,
            time: t.time,
            velocity: t.velocity,
            phase: t.phase,
        },
        (Some(b), _) => PlateHit {
            status: PlateStatus::Bottom,
            time: b.time,
            velocity: b.velocity,
            phase: b.phase,
        },
        _ => PlateHit::neither(horizon),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numerics::roots::tests::{brute, random_motion};
    use rand::{RngExt, SeedableRng};

    /// Whichever plate is ahead, and whether or not the one behind is
    /// skipped by the return bound, the first contact is the first of the
    /// brute-force crossings of either plate.
    #[test]
    fn first_plate_contact_matches_brute_force() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(21);
        let (a, h) = (17.5e-6, 1.5e-3);
        for case in 0..300 {
            let f = [40.0, 10.0, 250.0][case % 3];
            // Launches from either plate and from inside the gap.
            let z0 = match case % 3 {
                0 => a,
                1 => h - a,
                _ => rng.random_range(a..h - a),
            };
            let m = random_motion(&mut rng, z0, 1.0, 100.0, f);
            let horizon = 0.05;
            let n = 100_000;
            let hit = time_of_impact_grain_plates(&m, a, h, horizon, 0.0, RootTolerance::default());
            let bottom = brute(&m, a, Direction::Down, horizon, n);
            let top = brute(&m, h - a, Direction::Up, horizon, n);
            let step = horizon / n as f64;
            let want = match (bottom, top) {
                (Some(b), Some(t)) if t < b => Some((PlateStatus::Top, t)),
                (Some(b), _) => Some((PlateStatus::Bottom, b)),
                (None, Some(t)) => Some((PlateStatus::Top, t)),
                (None, None) => None,
            };
            match want {
                Some((status, t)) => {
                    // A grain on a plate moving away from it leaves at once.
                    let on_plate = hit.time < step;
                    assert!(
                        hit.status == status || on_plate,
                        "case {case}: {:?} at {}, brute force {status:?} at {t} ({m:?})",
                        hit.status,
                        hit.time
                    );
                    assert!(hit.time <= t + 1e-15, "case {case}: {hit:?} after {t}");
                    assert!(
                        hit.time >= t - 1.001 * step || on_plate,
                        "case {case}: {hit:?}"
                    );
                }
                None => {
                    if hit.status != PlateStatus::Neither {
                        let z = m.height(hit.time);
                        assert!(
                            (z - a).abs() < 1e-9 || (z - (h - a)).abs() < 1e-9,
                            "case {case}: {hit:?} is no contact"
                        );
                    }
                }
            }
        }
    }
}
