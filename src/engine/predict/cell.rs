//! Cell exits: when a grain leaves the box of its cell (bookkeeping).

use crate::model::trajectory::{Drive, Flight};
use crate::numerics::roots::{earliest_crossing, Direction, RootTolerance};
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
/// before `horizon` (absolute); `(r, v)` is its state at `now`
/// ([`Flight::state_at`], which the caller has at hand). Faces flagged in
/// `closed` (the plates) are never crossed and are skipped. `x, y` move
/// linearly (under drag, in the stretched time); `z` uses the certified
/// root finder, so the exit is never late.
#[allow(clippy::too_many_arguments)]
pub fn time_of_exit_grain_cell(
    flight: &Flight,
    drive: &Drive,
    now: f64,
    (r, v): (Vector3<f64>, Vector3<f64>),
    lo: Vector3<f64>,
    hi: Vector3<f64>,
    closed_z: [bool; 2],
    horizon: f64,
    tol: RootTolerance,
) -> CellExit {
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
        // Under drag the distance is covered in the stretched time.
        let t = now + drive.unstretched(t.max(0.0));
        if t < best.time {
            best = CellExit {
                time: t,
                axis,
                step,
            };
        }
    }
    let limit = best.time.min(horizon);
    // (Between the plates of a one-cell-high grid no z face is open.)
    if limit <= now || closed_z == [true, true] {
        return best;
    }
    let motion = flight.vertical(drive);
    let dt_now = now - flight.t0;
    let span = limit - flight.t0;
    // With |z''| <= A the height moves by at most (|z'| + A s / 2) s in
    // time s: a face farther than that before `limit` cannot be crossed,
    // and needs no search (the margins cover the round-off of `r.z`).
    let s = limit - now;
    let reach = (v.z.abs() + 0.5 * motion.max_acceleration() * s) * s * (1.0 + 1e-9);
    // (Rebased on `now` only when a face needs its search.)
    let mut rebased = None;
    for (level, dir, closed, step) in [
        (hi.z, Direction::Up, closed_z[1], 1),
        (lo.z, Direction::Down, closed_z[0], -1),
    ] {
        let distance = match dir {
            Direction::Up => level - r.z,
            Direction::Down => r.z - level,
        };
        if closed || distance > reach + 1e-12 * (level.abs() + r.z.abs()) {
            continue;
        }
        let rebased = rebased.get_or_insert_with(|| motion.advanced(dt_now));
        if let Some(c) = earliest_crossing(rebased, level, dir, span - dt_now, now, tol) {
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

/// The earliest time after `now` (absolute, before `horizon`; infinite
/// when none) at which a flier may be `reach` away from `centre`: its
/// skin sphere, for the neighbour lists (bookkeeping). A straight flight
/// (no vertical force) leaves at the root of `|d + v s| = reach`; a curved
/// one is bounded by `|d| + |v| s + A s^2 / 2 = reach` (`A` its largest
/// acceleration), which can be early, never late.
pub fn time_of_exit_grain_sphere(
    flight: &Flight,
    drive: &Drive,
    now: f64,
    centre: Vector3<f64>,
    reach: f64,
    horizon: f64,
) -> f64 {
    let accel = flight.max_acceleration(drive);
    if accel == 0.0 {
        return time_of_exit_grain_sphere_straight(flight, now, centre, reach, horizon);
    }
    let (r, v) = flight.state_at(drive, now);
    let room = reach - (r - centre).norm();
    let s = if room <= 0.0 {
        0.0
    } else {
        let speed = v.norm();
        2.0 * room / (speed + (speed * speed + 2.0 * accel * room).sqrt())
    };
    exit_before(now + s, horizon)
}

/// [`time_of_exit_grain_sphere`] for a flight with no vertical force (no
/// gravity, no electric term: a hard-sphere gas): the root of
/// `|d + v s| = reach`, from the same numbers.
#[inline]
pub fn time_of_exit_grain_sphere_straight(
    flight: &Flight,
    now: f64,
    centre: Vector3<f64>,
    reach: f64,
    horizon: f64,
) -> f64 {
    let (r, v) = flight.straight_state_at(now);
    let d = r - centre;
    let vv = v.norm_squared();
    let c = d.norm_squared() - reach * reach;
    let s = if c >= 0.0 {
        0.0
    } else if vv == 0.0 {
        f64::INFINITY
    } else {
        // The larger root of vv s^2 + 2 b s + c (c < 0), without
        // cancellation.
        let b = d.dot(&v);
        let q = (b * b - vv * c).sqrt();
        if b <= 0.0 {
            (q - b) / vv
        } else {
            -c / (b + q)
        }
    };
    exit_before(now + s, horizon)
}

/// An exit at `t`, or infinity when it is not before `horizon`.
#[inline(always)]
fn exit_before(t: f64, horizon: f64) -> f64 {
    if t < horizon {
        t
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn drive(gravity: f64) -> Drive {
        Drive {
            gravity,
            drag: 0.0,
            omega: 0.0,
        }
    }

    #[test]
    fn straight_flight_leaves_its_sphere_at_the_root() {
        // From 0.3 off centre along x at 2 m/s along x: |0.3 + 2 s| = 1 at
        // s = 0.35.
        let centre = Vector3::new(1.0, 2.0, 3.0);
        let mut flight = Flight::at_rest(0.0, centre + Vector3::new(0.3, 0.0, 0.0));
        flight.v0 = Vector3::new(2.0, 0.0, 0.0);
        let t = time_of_exit_grain_sphere(&flight, &drive(0.0), 0.0, centre, 1.0, 10.0);
        assert!((t - 0.35).abs() < 1e-15, "{t}");
        // Moving back through the centre: |0.3 - 2 s| = 1 at s = 0.65.
        flight.v0 = -flight.v0;
        let t = time_of_exit_grain_sphere(&flight, &drive(0.0), 0.0, centre, 1.0, 10.0);
        assert!((t - 0.65).abs() < 1e-15, "{t}");
        // Past the horizon: never.
        let t = time_of_exit_grain_sphere(&flight, &drive(0.0), 0.0, centre, 1.0, 0.5);
        assert_eq!(t, f64::INFINITY);
    }

    #[test]
    fn falling_grain_is_told_to_rebuild_before_it_leaves() {
        // Dropped from rest at the centre under g: it is reach away at
        // sqrt(2 reach / g); the bound |v| s + g s^2 / 2 gives exactly that
        // from rest, and earlier once it moves.
        let g = 9.81;
        let centre = Vector3::new(0.0, 0.0, 1.0);
        let flight = Flight::at_rest(0.0, centre);
        let reach = 1e-3;
        let t = time_of_exit_grain_sphere(&flight, &drive(g), 0.0, centre, reach, 10.0);
        let exact = (2.0 * reach / g).sqrt();
        assert!((t - exact).abs() < 1e-12 * exact, "{t} vs {exact}");
        let (r, _) = flight.state_at(&drive(g), 0.5 * exact);
        let later = time_of_exit_grain_sphere(&flight, &drive(g), 0.5 * exact, centre, reach, 10.0);
        assert!(later <= exact * (1.0 + 1e-12), "{later} vs {exact}");
        assert!((r - centre).norm() < reach);
    }
}
