//! Plate hits of a flier: the earliest root of `z = a` (falling) or
//! `z = H - a` (rising).

use crate::roots::{earliest_crossing, Direction, RootTolerance};
use crate::trajectory::VerticalMotion;

/// Which plate a flier meets first.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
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
}

/// A time before which a flier at `distance >= 0` from a plate level, moving
/// away from it at `speed >= 0`, cannot be back on it: its distance is at
/// least `distance + speed T - A T^2 / 2` with `A` the largest acceleration,
/// positive before the root of that parabola (taken a little early against
/// round-off). 0 when the premises fail, so that the plate is searched.
fn earliest_return(motion: &VerticalMotion, distance: f64, speed: f64) -> f64 {
    let a = motion.max_acceleration();
    if !(distance >= 0.0 && speed >= 0.0 && a > 0.0) {
        return 0.0;
    }
    let root = (speed + (speed * speed + 2.0 * a * distance).sqrt()) / a;
    root * (1.0 - 1e-9)
}

/// The first plate contact of a grain of radius `radius` in a gap `gap`
/// moving with `motion`, within `horizon` of its anchor at absolute `t0`.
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
        let top_horizon = bottom.unwrap_or(horizon);
        let top = (top_horizon >= earliest_return(motion, top_level - motion.z0, -motion.vz0))
            .then(|| earliest_crossing(motion, top_level, Direction::Up, top_horizon, t0, tol))
            .flatten();
        (top, bottom)
    } else {
        // The top first also at rest: its band window is usually empty.
        let top = earliest_crossing(motion, top_level, Direction::Up, horizon, t0, tol);
        let bottom_horizon = top.unwrap_or(horizon);
        let bottom = (bottom_horizon
            >= earliest_return(motion, motion.z0 - bottom_level, motion.vz0))
        .then(|| earliest_crossing(motion, bottom_level, Direction::Down, bottom_horizon, t0, tol))
        .flatten();
        (top, bottom)
    };
    match (bottom, top) {
        (_, Some(t)) if bottom.is_none_or(|b| t < b) => PlateHit {
            status: PlateStatus::Top,
            time: t,
        },
        (Some(b), _) => PlateHit {
            status: PlateStatus::Bottom,
            time: b,
        },
        _ => PlateHit {
            status: PlateStatus::Neither,
            time: horizon,
        },
    }
}
