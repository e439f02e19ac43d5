//! The exit of a flier from its image-force zone (`image_force`): the
//! zone's two faces are the "plates" of the plate-hit search, and an exit
//! through a face that is a plate contact is that plate's hit.
//!
//! Owns this query; the zones themselves (faces, factors, each grain's
//! zone) are `model::image_zones`.

use super::{time_of_impact_grain_plates, PlateHit, PlateStatus};
use crate::model::image_zones::ImageZones;
use crate::model::trajectory::VerticalMotion;
use crate::numerics::roots::RootTolerance;
use crate::numerics::slab_roots::{first_crossing_soon, SoonCrossing};

/// How a flier leaves its zone.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ZoneExitStatus {
    /// It hits a plate (the zone touches it): a plate event.
    Plate(PlateStatus),
    /// It crosses into the zone above.
    Up,
    /// It crosses into the zone below.
    Down,
    /// Neither before the horizon.
    Neither,
}

/// The answer of [`time_of_exit_grain_zone`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZoneExit {
    /// How it leaves.
    pub status: ZoneExitStatus,
    /// Time after the anchor, s (the horizon when `Neither`).
    pub time: f64,
    /// Vertical velocity at the exit, m/s (the plate search's; 0 when
    /// `Neither`).
    pub velocity: f64,
}

/// The first exit of flier `i` (radius `radius`, vertical `motion`)
/// from its zone within `horizon` of its anchor at absolute `t0`. The
/// zone's faces are the two "plates" of the plate-hit search: a plate
/// of contact height `lo` in a gap `lo + hi` has its top contact at
/// `hi`. An exit through a face that is a plate contact is that plate's
/// hit.
#[allow(clippy::too_many_arguments)]
pub fn time_of_exit_grain_zone(
    zones: &ImageZones,
    i: usize,
    motion: &VerticalMotion,
    radius: f64,
    gap: f64,
    horizon: f64,
    t0: f64,
    tol: RootTolerance,
) -> ZoneExit {
    let zone = zones.zone(i);
    let (lo, hi) = zones.faces(i, radius, gap);
    // A grain lifting off from rest in the contact slab starts with
    // zero net force (the factor kF / kq makes the force continuous):
    // `z - a` grows as `jerk T^3 / 6`, and round-off in the zero
    // acceleration could report a return to the plate at `T = 0`, a
    // lift-off / settle loop that never advances. While the jerk is
    // positive the grain rises, so the search starts a little later,
    // where it is clearly above the plate (1e-9 radii up).
    let start = if zone == 0 {
        lifting_start(motion, lo, radius)
    } else {
        0.0
    };
    if start > 0.0 {
        if start >= horizon {
            return ZoneExit {
                status: ZoneExitStatus::Neither,
                time: horizon,
                velocity: 0.0,
            };
        }
        let later = motion.advanced(start);
        let exit = exit_through_faces(
            zones,
            zone,
            &later,
            lo,
            hi,
            horizon - start,
            t0 + start,
            tol,
        );
        return ZoneExit {
            time: exit.time + start,
            ..exit
        };
    }
    exit_through_faces(zones, zone, motion, lo, hi, horizon, t0, tol)
}

/// The first exit of a motion from zone `zone` with faces `lo < hi`.
#[allow(clippy::too_many_arguments)]
fn exit_through_faces(
    zones: &ImageZones,
    zone: usize,
    motion: &VerticalMotion,
    lo: f64,
    hi: f64,
    horizon: f64,
    t0: f64,
    tol: RootTolerance,
) -> ZoneExit {
    let hit = slab_exit_soon(motion, lo, hi, horizon, t0, tol)
        .unwrap_or_else(|| time_of_impact_grain_plates(motion, lo, lo + hi, horizon, t0, tol));
    let status = match hit.status {
        PlateStatus::Bottom if zone == 0 => ZoneExitStatus::Plate(PlateStatus::Bottom),
        PlateStatus::Bottom => ZoneExitStatus::Down,
        PlateStatus::Top if zone == zones.top_zone() => ZoneExitStatus::Plate(PlateStatus::Top),
        PlateStatus::Top => ZoneExitStatus::Up,
        PlateStatus::Neither => ZoneExitStatus::Neither,
    };
    ZoneExit {
        status,
        time: hit.time,
        velocity: hit.velocity,
    }
}

/// The exit through either face when short-time bounds decide it
/// ([`first_crossing_soon`]): the common crossing of a thin slab, and the
/// hop that turns inside it, without the general two-plate search. `None`
/// when they do not decide.
fn slab_exit_soon(
    motion: &VerticalMotion,
    lo: f64,
    hi: f64,
    horizon: f64,
    t0: f64,
    tol: RootTolerance,
) -> Option<PlateHit> {
    let rising = motion.vz0 > 0.0;
    let (crossing, up) = match first_crossing_soon(motion, lo, hi, horizon, t0, tol)? {
        SoonCrossing::Ahead(c) => (c, rising),
        SoonCrossing::Behind(c) => (c, !rising),
        SoonCrossing::Neither => return Some(PlateHit::neither(horizon)),
    };
    Some(PlateHit {
        status: if up {
            PlateStatus::Top
        } else {
            PlateStatus::Bottom
        },
        time: crossing.time,
        velocity: crossing.velocity,
        phase: crossing.phase,
    })
}

/// For a grain at rest on the bottom contact `contact` whose net
/// acceleration is zero to round-off and whose jerk is positive (a lift-off
/// with a continuous force): the time after which its height is at least
/// `1e-9` radii above the contact and it is rising; 0 otherwise. Before it
/// the acceleration `jerk T` (plus terms of order `w^2 T^2`, negligible at
/// `w T < 1e-2`) is positive, so it cannot return to the plate.
fn lifting_start(motion: &VerticalMotion, contact: f64, radius: f64) -> f64 {
    if motion.z0 != contact || motion.vz0 != 0.0 {
        return 0.0;
    }
    let k = motion.kinematics(0.0);
    let scale = motion.max_acceleration();
    if !(k.jerk > 0.0 && k.acceleration.abs() <= 1e-9 * scale) {
        return 0.0;
    }
    let start = (6e-9 * radius / k.jerk).cbrt();
    let (z, v) = motion.height_velocity(start);
    let small = motion.omega * start < 1e-2;
    if small && z > contact && v > 0.0 {
        start
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::image_zones::ImageForceConfig;
    use std::f64::consts::PI;

    /// A lift-off with zero net force (to round-off, here slightly
    /// negative) and a rising field leaves the contact slab upwards, at a
    /// positive time, instead of "landing" at T = 0.
    #[test]
    fn a_liftoff_with_zero_net_force_rises() {
        let law = ImageForceConfig {
            enabled: true,
            ..Default::default()
        }
        .law()
        .unwrap();
        let (a, h, g, w) = (17.5e-6, 1.5e-3, 9.81, 2.0 * PI * 40.0);
        let zones = ImageZones::new(law, [(a, a)].into_iter(), h);
        let theta: f64 = (1.0f64 / 1.1).asin();
        let motion = VerticalMotion {
            drag: 0.0,
            z0: a,
            vz0: 0.0,
            gravity: g,
            electric: g / theta.sin() * (1.0 - 1e-15),
            omega: w,
            sin0: theta.sin(),
            cos0: theta.cos(),
        };
        assert!(motion.kinematics(0.0).acceleration < 0.0);
        assert!(lifting_start(&motion, a, a) > 0.0);
        let exit = time_of_exit_grain_zone(
            &zones,
            0,
            &motion,
            a,
            h,
            0.05,
            0.0,
            RootTolerance::default(),
        );
        assert_eq!(exit.status, ZoneExitStatus::Up);
        assert!((motion.height(exit.time) - 1.1 * a).abs() < 1e-12 * a);
        // A clear upward acceleration needs no guard.
        let pushed = VerticalMotion {
            electric: 1.2 * motion.electric,
            ..motion
        };
        assert_eq!(lifting_start(&pushed, a, a), 0.0);
    }
}
