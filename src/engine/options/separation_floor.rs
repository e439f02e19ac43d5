//! Grains pressed together after a collision: the separation floor
//! `contact.min_separation_speed`, and without it the check that stops a
//! run that would stall (a Zeno sequence of collisions at one instant).
//!
//! Owns that floor and that check; the collision is
//! `rules/collision.rs`.

use crate::engine::grain::{Grain, Phase};
use crate::engine::predict::{contact_status_grain_grain, touch_gap, ContactStatus};
use crate::engine::world::World;
use crate::error::{Error, Result};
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
        match (gi.phase, gj.phase) {
            (Phase::Flying, Phase::Flying) => {
                let total = gi.mass + gj.mass;
                (
                    vi + n * (deficit * gj.mass / total),
                    vj - n * (deficit * gi.mass / total),
                )
            }
            (Phase::Flying, Phase::Resting) => (vi + n * deficit, vj),
            (Phase::Resting, Phase::Flying) => (vi, vj - n * deficit),
            (Phase::Resting, Phase::Resting) => (vi, vj),
        }
    }

    /// After the collision of `i` and `j` (`j` shifted by `shift`): an
    /// error if they are still pressed together (see
    /// [`ContactStatus::Pressed`]). Without a separation floor the next
    /// collision would come at this same instant, and the next, for ever.
    pub(in crate::engine) fn check_not_pressed(
        &self,
        i: usize,
        j: usize,
        shift: Vector3<f64>,
    ) -> Result<()> {
        let phase = self.params.field.sin_cos_at(self.now);
        let rel = self.relative_motion(i, j, shift, phase);
        let sigma = self.grains[i].radius + self.grains[j].radius;
        let status = contact_status_grain_grain(
            rel.dr,
            rel.dv,
            rel.vertical.acceleration(0.0),
            touch_gap(sigma),
            true,
        );
        if status != ContactStatus::Pressed {
            return Ok(());
        }
        Err(Error::Simulation {
            time: self.now,
            message: format!(
                "grains {i} and {j} are pressed together by the field or gravity with no speed to \
                 separate: hard spheres would collide again and again at this instant (a Zeno \
                 stall); set contact.min_separation_speed > 0"
            ),
        })
    }
}
