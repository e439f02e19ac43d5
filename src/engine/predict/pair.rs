//! Grain-grain contacts: the earliest time `|r_ij(t)| = a_i + a_j` while
//! approaching.
//!
//! The relative motion is linear in `x, y`; in `z` it is linear plus a
//! bounded relative acceleration `de sin(theta) - dg` (`de` the difference
//! of the electric accelerations, `dg` of gravity: a resting grain feels
//! neither). When both vanish the contact time is a root of a quadratic, in
//! closed form. Otherwise the search advances conservatively: with
//! `|r''| <= A`, the gap can close by at most `-u s + A s^2 / 2` in time `s`
//! (`u` the radial speed), so stepping by the root of that bound can never
//! pass a contact, and it converges quadratically onto one.
//!
//! Approaching only: a pair in contact at the start (touching within
//! round-off, or overlapping by no more than its placement allowed) that is
//! not approaching keeps its present distance as its contact distance, so
//! the contact it is in is never found again; in contact, it collides only
//! while approaching, or while pressed together by its relative
//! acceleration with too little separation speed to leave the contact
//! ([`ContactStatus`]). Side by side in the plane and not approaching
//! there, it never collides: its vertical motion only slides it along the
//! contact.

use crate::model::drag::{stretch_and_decay, stretched_time, time_of_stretch};
use crate::model::trajectory::{Drive, VerticalMotion};
use nalgebra::Vector3;

/// The relative motion of grain `j` seen from grain `i`, from now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelativeMotion {
    /// `r_j - r_i` now (periodic image applied), m.
    pub dr: Vector3<f64>,
    /// `v_j - v_i` now, m/s.
    pub dv: Vector3<f64>,
    /// The relative vertical motion from now (its `z0`, `vz0` repeat
    /// `dr.z`, `dv.z`).
    pub vertical: VerticalMotion,
    /// The two grains have just collided with each other: their approach
    /// is resolved, so at the start of the search a radial speed below
    /// zero is round-off of that collision, not an approach.
    pub resolved: bool,
}

impl RelativeMotion {
    /// The motion of `j` relative to `i` from now: separation `dr`, velocity
    /// difference `dv`, and the differences of the electric accelerations
    /// `de = b_j - b_i` and of gravity `dg = g_j - g_i` (a resting grain
    /// feels neither); `phase` is `(sin, cos)` of the field phase now.
    /// Under drag both grains share the drive's drag rate (the scene
    /// refuses species that do not), so the difference of their motions
    /// obeys the same linear law with the differences of the forces.
    #[inline]
    pub fn new(
        dr: Vector3<f64>,
        dv: Vector3<f64>,
        de: f64,
        dg: f64,
        drive: &Drive,
        phase: (f64, f64),
    ) -> Self {
        RelativeMotion {
            dr,
            dv,
            vertical: VerticalMotion {
                z0: dr.z,
                vz0: dv.z,
                gravity: dg,
                electric: de,
                omega: drive.omega,
                sin0: phase.0,
                cos0: phase.1,
                drag: drive.drag,
            },
            resolved: false,
        }
    }

    /// The same motion, of a pair that has just collided with each other
    /// when `resolved`.
    #[inline]
    pub fn resolved(self, resolved: bool) -> Self {
        RelativeMotion { resolved, ..self }
    }

    /// True when the relative motion is a straight line (in time, or
    /// under drag in the stretched time).
    #[inline]
    pub fn is_linear(&self) -> bool {
        self.vertical.electric == 0.0 && self.vertical.gravity == 0.0
    }

    /// Relative position and velocity `s` after now.
    #[inline]
    fn state(&self, s: f64) -> (Vector3<f64>, Vector3<f64>) {
        let (z, vz) = self.vertical.height_velocity(s);
        if self.vertical.drag != 0.0 {
            let gamma = self.vertical.drag;
            let (stretch, decay) = stretch_and_decay(gamma, s);
            return (
                Vector3::new(
                    self.dr.x + self.dv.x * stretch,
                    self.dr.y + self.dv.y * stretch,
                    z,
                ),
                Vector3::new(self.dv.x * decay, self.dv.y * decay, vz),
            );
        }
        (
            Vector3::new(self.dr.x + self.dv.x * s, self.dr.y + self.dv.y * s, z),
            Vector3::new(self.dv.x, self.dv.y, vz),
        )
    }

    /// The relative acceleration `s` after now, given the relative
    /// velocity `v` then: vertical only in vacuum, and `-gamma v_xy` in
    /// the plane under drag.
    #[inline]
    pub fn acceleration(&self, s: f64, v: Vector3<f64>) -> Vector3<f64> {
        let a_z = self.vertical.acceleration(s);
        let gamma = self.vertical.drag;
        if gamma == 0.0 {
            Vector3::new(0.0, 0.0, a_z)
        } else {
            Vector3::new(-gamma * v.x, -gamma * v.y, a_z)
        }
    }

    /// The largest magnitude of the relative acceleration from now on:
    /// the vertical bound, plus `gamma |dv_xy|` under drag.
    #[inline]
    fn max_acceleration(&self) -> f64 {
        let vertical = self.vertical.max_acceleration();
        if self.vertical.drag == 0.0 {
            return vertical;
        }
        vertical + self.vertical.drag * self.dv.x.hypot(self.dv.y)
    }
}

/// The outcome of a pair search.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PairStatus {
    /// The grains touch, approaching, at `time`.
    Impact,
    /// They do not touch before the horizon.
    Miss,
    /// The search gave up at `time` without deciding (it must be asked again
    /// then); it never skipped a contact before `time`.
    Undecided,
}

/// How a pair in contact moves (see [`contact_status_grain_grain`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactStatus {
    /// The distance shrinks: a collision now.
    Approaching,
    /// Not approaching, but the relative acceleration pushes the grains
    /// into each other and their separation speed cannot carry them out of
    /// the contact (its apex is within round-off): hard spheres would
    /// collide again and again at one instant, a Zeno stall that only a
    /// separation floor (`contact.min_separation_speed`) resolves, as the
    /// settle speed does at a plate.
    Pressed,
    /// The grains leave each other.
    Separating,
}

/// How a pair in contact moves: separation `r` (from `i` to `j`), relative
/// velocity `v`, relative acceleration `accel` now (vertical but for
/// drag), `touch` the gap within which it counts as touching;
/// `resolved` when it has just collided (a radial speed below zero is then
/// round-off). Pressed means that the distance decelerates
/// (`parting_acceleration` below zero) and that `u^2 / (2 |accel_r|)`,
/// how far the pair can get apart at its radial speed `u`, is within
/// `touch`.
#[inline]
pub fn contact_status_grain_grain(
    r: Vector3<f64>,
    v: Vector3<f64>,
    accel: Vector3<f64>,
    touch: f64,
    resolved: bool,
) -> ContactStatus {
    let dist = r.norm();
    let radial = r.dot(&v) / dist;
    if radial < 0.0 && !resolved {
        return ContactStatus::Approaching;
    }
    let radial = radial.max(0.0);
    let apart = parting_acceleration(r, v, dist, radial, accel);
    if apart < 0.0 && radial * radial <= -2.0 * apart * touch {
        ContactStatus::Pressed
    } else {
        ContactStatus::Separating
    }
}

/// The second derivative of the distance `dist = |r|` of a pair with
/// relative velocity `v`, radial speed `radial` and relative acceleration
/// `accel`: `(|v|^2 - radial^2) / dist + r . accel / dist`.
#[inline]
pub fn parting_acceleration(
    r: Vector3<f64>,
    v: Vector3<f64>,
    dist: f64,
    radial: f64,
    accel: Vector3<f64>,
) -> f64 {
    (v.norm_squared() - radial * radial) / dist + r.dot(&accel) / dist
}

/// The gap within which a pair at contact distance `sigma` counts as
/// touching: round-off of its distance.
#[inline]
pub fn touch_gap(sigma: f64) -> f64 {
    8.0 * f64::EPSILON * sigma
}

/// The answer of [`time_of_impact_grain_grain`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairImpact {
    /// What was found.
    pub status: PairStatus,
    /// Time after now, s.
    pub time: f64,
}

const MISS: PairImpact = PairImpact {
    status: PairStatus::Miss,
    time: f64::INFINITY,
};

/// Steps of conservative advancement before a search gives up for now.
const MAX_STEPS: usize = 200;

/// The first approaching contact at distance `sigma` within `horizon` of now.
#[inline]
pub fn time_of_impact_grain_grain(rel: &RelativeMotion, sigma: f64, horizon: f64) -> PairImpact {
    if rel.is_linear() {
        time_of_impact_grain_grain_drifting(rel.dr, rel.dv, sigma, horizon, rel.vertical.drag)
    } else {
        curved_impact(rel, sigma, horizon)
    }
}

/// Conservative advancement for curved relative motion.
#[inline(never)]
fn curved_impact(rel: &RelativeMotion, sigma: f64, horizon: f64) -> PairImpact {
    let accel = rel.max_acceleration();
    // Contact within this distance of sigma counts as touching.
    let touch = touch_gap(sigma);
    let sigma = contact_distance_at_start(rel, sigma, accel, touch);
    let mut s = 0.0;
    for _ in 0..MAX_STEPS {
        if s > horizon {
            return MISS;
        }
        let (r, v) = rel.state(s);
        let dist = r.norm();
        let gap = dist - sigma;
        let radial = r.dot(&v) / dist;
        let resolved = rel.resolved && s == 0.0;
        if gap <= touch && radial < 0.0 && !resolved {
            return PairImpact {
                status: PairStatus::Impact,
                time: s,
            };
        }
        // Whole remaining interval excluded?
        if cannot_touch_before(r, v, horizon - s, sigma, touch, accel) {
            return MISS;
        }
        // gap(s + h) >= gap + radial h - accel h^2 / 2: step to its root.
        let g = gap.max(0.0);
        let disc = (radial * radial + 2.0 * accel * g).sqrt();
        let mut step = if radial < 0.0 {
            2.0 * g / (disc - radial)
        } else {
            (radial + disc) / accel
        };
        if gap <= touch && leaves_only_by_curvature(radial, accel, touch) {
            // In contact, not approaching: pressed together it collides
            // now; separating, it leaves the contact (gap 2 touch) by the
            // time its distance's acceleration `apart` carries it out
            // (the bound above cannot, at a vanishing radial speed).
            let a = rel.acceleration(s, v);
            match contact_status_grain_grain(r, v, a, touch, resolved) {
                ContactStatus::Separating => {
                    let apart = parting_acceleration(r, v, dist, radial.max(0.0), a);
                    if apart > 0.0 {
                        step = step.max(2.0 * (touch / apart).sqrt());
                    }
                }
                _ => {
                    return PairImpact {
                        status: PairStatus::Impact,
                        time: s,
                    }
                }
            }
        }
        // A step below round-off of s cannot make progress.
        if step.is_nan() || step <= f64::EPSILON * s.abs() {
            if gap <= touch && radial >= 0.0 && step == 0.0 {
                // Touching with no relative motion: nothing to find now.
                return PairImpact {
                    status: PairStatus::Undecided,
                    time: s.max(f64::EPSILON * sigma),
                };
            }
            return PairImpact {
                status: PairStatus::Impact,
                time: s,
            };
        }
        s += step;
    }
    PairImpact {
        status: PairStatus::Undecided,
        time: s.min(horizon),
    }
}

/// The contact distance of a curved search: `sigma`, or the present
/// distance when below it for a pair in contact and not approaching at the
/// start (just collided, or one grain has just lifted off or been knocked
/// off beside the other), so that the contact the pair is in is not found
/// again. (Only when its radial speed could not carry it out of the
/// contact under the largest acceleration `accel`: otherwise the
/// advancement steps out of it anyway.)
#[inline(always)]
fn contact_distance_at_start(rel: &RelativeMotion, sigma: f64, accel: f64, touch: f64) -> f64 {
    let dist0 = rel.dr.norm();
    let radial0 = rel.dr.dot(&rel.dv) / dist0;
    if dist0 <= sigma + touch
        && (rel.resolved || radial0 >= 0.0)
        && leaves_only_by_curvature(radial0, accel, touch)
    {
        sigma.min(dist0)
    } else {
        sigma
    }
}

/// True when a pair at `r`, `v` relative to each other cannot touch
/// within `rest`: in the plane the motion is exactly linear, so a planar
/// closest approach at `sigma` or beyond rules out contact whatever `z`
/// does (at `sigma` exactly, `z` can only slide the pair along the
/// contact); otherwise the straight-line bound less the largest
/// acceleration's `accel rest^2 / 2`.
#[inline(always)]
fn cannot_touch_before(
    r: Vector3<f64>,
    v: Vector3<f64>,
    rest: f64,
    sigma: f64,
    touch: f64,
    accel: f64,
) -> bool {
    let planar = |w: Vector3<f64>| Vector3::new(w.x, w.y, 0.0);
    line_distance_min(planar(r), planar(v), rest) >= sigma - touch
        || line_distance_min(r, v, rest) - 0.5 * accel * rest * rest > sigma + touch
}

/// True when a pair in contact, parting at radial speed `radial`, could be
/// held within the contact (gap `touch`) by the relative acceleration
/// `accel`: only the curvature of its motion can then part it.
#[inline]
fn leaves_only_by_curvature(radial: f64, accel: f64, touch: f64) -> bool {
    radial * radial <= 2.0 * accel * touch
}

/// The smallest `|r + v t|` over `t` in `[0, h]`.
#[inline]
fn line_distance_min(r: Vector3<f64>, v: Vector3<f64>, h: f64) -> f64 {
    let vv = v.norm_squared();
    let t = if vv > 0.0 {
        (-r.dot(&v) / vv).clamp(0.0, h)
    } else {
        0.0
    };
    (r + v * t).norm()
}

/// Relative motion with no relative force (separation `dr`, velocity
/// difference `dv`) under the drag rate `drag`: a straight line in the
/// stretched time `s = (1 - e^{-drag T}) / drag`, so the straight-line
/// root in `s`, within the stretched horizon, mapped back to time (in
/// vacuum, [`time_of_impact_grain_grain_linear`] itself).
#[inline(always)]
pub fn time_of_impact_grain_grain_drifting(
    dr: Vector3<f64>,
    dv: Vector3<f64>,
    sigma: f64,
    horizon: f64,
    drag: f64,
) -> PairImpact {
    if drag == 0.0 {
        return time_of_impact_grain_grain_linear(dr, dv, sigma, horizon);
    }
    let hit = time_of_impact_grain_grain_linear(dr, dv, sigma, stretched_time(drag, horizon));
    match hit.status {
        PairStatus::Impact => PairImpact {
            status: PairStatus::Impact,
            time: time_of_stretch(drag, hit.time).min(horizon),
        },
        _ => hit,
    }
}

/// Straight-line relative motion (separation `dr`, velocity difference
/// `dv`): the smaller root of `|dr + dv t|^2 = sigma^2` within `horizon`,
/// approaching only. Receding pairs (`dr . dv >= 0`, about half of all)
/// are rejected before anything else is computed.
#[inline]
pub fn time_of_impact_grain_grain_linear(
    dr: Vector3<f64>,
    dv: Vector3<f64>,
    sigma: f64,
    horizon: f64,
) -> PairImpact {
    let b = dr.dot(&dv);
    if b >= 0.0 {
        return MISS;
    }
    let vv = dv.norm_squared();
    let c = dr.norm_squared() - sigma * sigma;
    if c <= 0.0 {
        // Touching or overlapping by round-off and approaching: now.
        return PairImpact {
            status: PairStatus::Impact,
            time: 0.0,
        };
    }
    let disc = b * b - vv * c;
    if disc < 0.0 {
        return MISS;
    }
    let t = c / (-b + disc.sqrt());
    if t <= horizon {
        PairImpact {
            status: PairStatus::Impact,
            time: t,
        }
    } else {
        MISS
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vertical(z0: f64, vz0: f64, g: f64) -> VerticalMotion {
        VerticalMotion {
            drag: 0.0,
            z0,
            vz0,
            gravity: g,
            electric: 0.0,
            omega: 0.0,
            sin0: 1.0,
            cos0: 0.0,
        }
    }

    #[test]
    fn head_on_linear() {
        let rel = RelativeMotion {
            dr: Vector3::new(1.0, 0.0, 0.0),
            dv: Vector3::new(-2.0, 0.0, 0.0),
            vertical: vertical(0.0, 0.0, 0.0),
            resolved: false,
        };
        let hit = time_of_impact_grain_grain(&rel, 0.5, 10.0);
        assert_eq!(hit.status, PairStatus::Impact);
        assert!((hit.time - 0.25).abs() < 1e-15);
    }

    #[test]
    fn falling_onto_resting_grain_matches_free_fall() {
        // j rests 1 mm below i's centre line; i falls from rest: the relative
        // position of j seen from i rises with g t^2 / 2 (gravity acts on i only,
        // so on dr = r_j - r_i the relative gravity is -g... i.e. dz'' = +g).
        let sigma = 35e-6;
        let h = 1e-3;
        let rel = RelativeMotion {
            dr: Vector3::new(0.0, 0.0, -h),
            dv: Vector3::zeros(),
            vertical: vertical(-h, 0.0, -9.81),
            resolved: false,
        };
        let hit = time_of_impact_grain_grain(&rel, sigma, 1.0);
        assert_eq!(hit.status, PairStatus::Impact);
        let want = (2.0 * (h - sigma) / 9.81).sqrt();
        assert!(
            (hit.time - want).abs() < 1e-12 * want,
            "{} vs {}",
            hit.time,
            want
        );
    }
    /// Under drag the search is never later than the first approaching
    /// contact of a fine scan of the relative trajectory (its own closed
    /// form: stretched straight lines in the plane, the dragged height),
    /// and lands on it, for pairs with and without a relative force.
    #[test]
    fn dragged_pairs_match_a_fine_scan() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(17);
        let sigma = 35e-6;
        let (mut hits, mut straight) = (0, 0);
        for case in 0..400 {
            let gamma = [30.0, 300.0][case % 2];
            let forced = case % 3 != 0;
            let drive = Drive {
                gravity: 9.81,
                omega: 2.0 * std::f64::consts::PI * 40.0,
                drag: gamma,
            };
            let phase = rng.random_range(0.0..std::f64::consts::TAU);
            let dir = Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            )
            .normalize();
            let dr = dir * rng.random_range(1.05..4.0) * sigma;
            let dv = -dir * rng.random_range(0.0..0.2)
                + Vector3::new(
                    rng.random_range(-0.05..0.05),
                    rng.random_range(-0.05..0.05),
                    rng.random_range(-0.05..0.05),
                );
            let (de, dg) = if forced {
                (rng.random_range(-60.0..60.0), [0.0, 9.81, -9.81][case % 3])
            } else {
                (0.0, 0.0)
            };
            let rel = RelativeMotion::new(dr, dv, de, dg, &drive, (phase.sin(), phase.cos()));
            straight += rel.is_linear() as usize;
            let horizon = 2e-3;
            let hit = time_of_impact_grain_grain(&rel, sigma, horizon);
            // The first scan point inside the contact while approaching.
            let n = 40_000;
            let want = (0..=n).map(|k| horizon * k as f64 / n as f64).find(|&t| {
                let (r, v) = rel.state(t);
                r.norm() <= sigma && r.dot(&v) < 0.0
            });
            match (hit.status, want) {
                (PairStatus::Impact, Some(t)) => {
                    hits += 1;
                    assert!(hit.time <= t + 1e-15, "case {case}: {hit:?} after {t}");
                    assert!(
                        hit.time >= t - 1.001 * horizon / n as f64,
                        "case {case}: {hit:?} before {t}"
                    );
                }
                (PairStatus::Impact, None) => {
                    let (r, _) = rel.state(hit.time);
                    assert!(
                        (r.norm() - sigma).abs() < 1e-12 * sigma,
                        "case {case}: {hit:?} no contact"
                    );
                }
                (status, Some(t)) => panic!("case {case}: {status:?}, contact at {t}"),
                _ => {}
            }
        }
        assert!(
            hits > 50 && straight > 50,
            "{hits} hits, {straight} straight"
        );
    }
}
