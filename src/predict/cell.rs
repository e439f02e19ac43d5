//! Cell exits: when a grain leaves the box of its cell (bookkeeping).

use crate::roots::{earliest_crossing, Direction, RootTolerance};
use crate::trajectory::{Drive, Flight};
use nalgebra::Vector3;

/// The answer of [`time_of_exit_grain_cell`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellExit {
    /// Absolute time of the exit, s (infinite when it never leaves).
    pub time: f64,
    /// Axis crossed (0, 1, 2).
    pub axis: usize,
    /// +1 through the upper face, -1 through the lower one.
    pub step: i32,
}

/// The first exit of a flier from the cell box `[lo, hi)` after `now`,
/// before `horizon` (absolute). Faces flagged in `closed` (the plates) are
/// never crossed and are skipped. `x, y` move linearly; `z` uses the
/// certified root finder, so the exit is never late.
#[allow(clippy::too_many_arguments)]
pub fn time_of_exit_grain_cell(
    flight: &Flight,
    drive: &Drive,
    now: f64,
    lo: Vector3<f64>,
    hi: Vector3<f64>,
    closed_z: [bool; 2],
    horizon: f64,
    tol: RootTolerance,
) -> CellExit {
    let (r, v) = flight.state_at(drive, now);
    let mut best = CellExit {
        time: f64::INFINITY,
        axis: 0,
        step: 0,
    };
    for axis in 0..2 {
        let (t, step) = if v[axis] > 0.0 {
            ((hi[axis] - r[axis]) / v[axis], 1)
        } else if v[axis] < 0.0 {
            ((lo[axis] - r[axis]) / v[axis], -1)
        } else {
            continue;
        };
        let t = now + t.max(0.0);
        if t < best.time {
            best = CellExit {
                time: t,
                axis,
                step,
            };
        }
    }
    let limit = best.time.min(horizon);
    if limit <= now {
        return best;
    }
    let motion = flight.vertical(drive);
    let dt_now = now - flight.t0;
    let span = limit - flight.t0;
    let rebased = motion.advanced(dt_now);
    for (level, dir, closed, step) in [
        (hi.z, Direction::Up, closed_z[1], 1),
        (lo.z, Direction::Down, closed_z[0], -1),
    ] {
        if closed {
            continue;
        }
        if let Some(c) = earliest_crossing(&rebased, level, dir, span - dt_now, now, tol) {
            let t = now + c.time;
            if t < best.time {
                best = CellExit {
                    time: t,
                    axis: 2,
                    step,
                };
            }
        }
    }
    best
}
