//! Grains pressed together after a collision: the separation floor
//! `contact.min_separation_speed`, and without it the hop that parts a
//! pair that would otherwise stall the run (a Zeno sequence of
//! collisions at one instant).
//!
//! Owns that floor and that hop; the collision is `rules/collision.rs`.

use crate::engine::grain::{Grain, Phase};
use crate::engine::predict::{
    contact_status_grain_grain, parting_acceleration, touch_gap, ContactStatus,
};
use crate::engine::world::World;
use nalgebra::Vector3;

impl World {
    /// With `contact.min_separation_speed = s > 0`: after a collision the
    /// grains separate along `n` at least at `s`, the extra impulse shared
    /// so that momentum is kept (all of it to a flier against a resting
    /// grain). Two grains pressed together by the field (a grain perched on
    /// one that lifts off from the plate) otherwise collide again and again
    /// at vanishing speeds: a Zeno stall of the event loop. The settle
    /// speed plays the same part at the plate.
    pub(in crate::engine) fn floor_separation(
        &self,
        gi: &Grain,
        gj: &Grain,
        vi: Vector3<f64>,
        vj: Vector3<f64>,
        n: Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let floor = self.params.min_separation_speed;
        if floor == 0.0 {
            return (vi, vj);
        }
        let deficit = floor - (vi - vj).dot(&n);
        if deficit <= 0.0 {
            return (vi, vj);
        }
        separate_along(gi, gj, vi, vj, n, deficit).unwrap_or((vi, vj))
    }

    /// After the collision of `i` and `j` (`j` shifted by `shift`): if
    /// they are still pressed together (see [`ContactStatus::Pressed`]),
    /// the next collision would come at this same instant, and the next,
    /// for ever (a Zeno stall). Then the pair hops apart along the line of
    /// centres at the speed that carries it, against the acceleration `A`
    /// pressing it together, to the height of a surface asperity, `h =`
    /// [`HOP_HEIGHT`] times the mean radius: `s = sqrt(2 A h)`, the extra
    /// impulse shared so that momentum is kept (all of it to a flier
    /// against a resting grain). Returns whether it hopped.
    pub(in crate::engine) fn part_if_pressed(
        &mut self,
        i: usize,
        j: usize,
        shift: Vector3<f64>,
    ) -> bool {
        let phase = self.params.field.sin_cos_at(self.now);
        let rel = self.relative_motion(i, j, shift, phase);
        let sigma = self.grains[i].radius + self.grains[j].radius;
        let accel = rel.acceleration(0.0, rel.dv);
        let status = contact_status_grain_grain(rel.dr, rel.dv, accel, touch_gap(sigma), true);
        if status != ContactStatus::Pressed {
            return false;
        }
        // The distance's second derivative (negative: pressed), at the
        // radial speed the pair has now (none to speak of).
        let dist = rel.dr.norm();
        let radial = (rel.dr.dot(&rel.dv) / dist).max(0.0);
        let parting = parting_acceleration(rel.dr, rel.dv, dist, radial, accel);
        let hop = (2.0 * (-parting).max(0.0) * HOP_HEIGHT * 0.5 * sigma).sqrt();
        let n = -rel.dr / dist;
        let (gi, gj) = (self.grains[i], self.grains[j]);
        let (ri, vi) = self.raw_state(i, self.now);
        let (rj, vj) = self.raw_state(j, self.now);
        let deficit = hop - radial;
        let Some((vi, vj)) = separate_along(&gi, &gj, vi, vj, n, deficit) else {
            return false;
        };
        for (k, r, v, g) in [(i, ri, vi, gi), (j, rj, vj, gj)] {
            if g.is_flying() {
                self.relaunch(k, r, v, g.charge);
            }
        }
        true
    }
}

/// The velocities of `i` and `j` after the impulse that adds `deficit` to
/// their separation speed along `n` (from `j` to `i`): shared so that
/// momentum is kept between two fliers, all of it to a flier against a
/// resting grain. `None` when both rest (nothing can move).
fn separate_along(
    gi: &Grain,
    gj: &Grain,
    vi: Vector3<f64>,
    vj: Vector3<f64>,
    n: Vector3<f64>,
    deficit: f64,
) -> Option<(Vector3<f64>, Vector3<f64>)> {
    match (gi.phase, gj.phase) {
        (Phase::Flying, Phase::Flying) => {
            let total = gi.mass + gj.mass;
            Some((
                vi + n * (deficit * gj.mass / total),
                vj - n * (deficit * gi.mass / total),
            ))
        }
        (Phase::Flying, Phase::Resting) => Some((vi + n * deficit, vj)),
        (Phase::Resting, Phase::Flying) => Some((vi, vj - n * deficit)),
        (Phase::Resting, Phase::Resting) => None,
    }
}

/// The height, in mean radii, to which a pair pressed together hops apart
/// (see [`World::part_if_pressed`]): the scale of the asperities of real
/// grains, a hundredth of their size.
pub(in crate::engine) const HOP_HEIGHT: f64 = 0.01;
