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
    // The top first: its band window is usually empty, and when it is hit,
    // the bottom search stops there.
    let top = earliest_crossing(motion, gap - radius, Direction::Up, horizon, t0, tol);
    let bottom_horizon = top.unwrap_or(horizon);
    let bottom = earliest_crossing(motion, radius, Direction::Down, bottom_horizon, t0, tol);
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
