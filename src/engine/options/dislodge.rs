//! Dislodging resting grains by impacts (`contact.dislodge`, with
//! `contact.dislodge_cohesion`; docs/model-extensions.md): whether a
//! resting grain struck by a flier leaves the plate, and how fast.
//!
//! Owns that decision; the collision that applies it is
//! `rules/collision.rs`, the bonds' law `model::cohesion`.

use crate::engine::world::World;
use crate::model::cohesion::Breakaway;
use nalgebra::Vector3;

impl World {
    /// With `contact.dislodge`: the speed at which a resting grain that
    /// took velocity `vt` from a two-body impact leaves the plate, if it
    /// does (docs/model-extensions.md). The impulse on it points into the
    /// plate (the flier is above its centre), and the plate returns the
    /// normal part with restitution `e_w`. Below the settle speed the grain
    /// would settle at once, and below `contact.dislodge_speed` its
    /// contacts hold it (cohesion), so it stays, and the impact is the
    /// fixed-sphere reflection of docs/model.md.
    /// With `contact.dislodge_cohesion` the grain must also pay for its
    /// bonds to its touching resting neighbours, and leaves slower
    /// (docs/model-extensions.md section 6).
    pub(in crate::engine) fn dislodge_speed(&self, target: usize, vt: Vector3<f64>) -> Option<f64> {
        let rebound = self.params.plate_restitution * (-vt.z).max(0.0);
        let least = self.params.settle_speed.max(self.params.dislodge_speed);
        let Some(cohesion) = self.params.cohesion else {
            return (rebound > 0.0 && rebound >= least).then_some(rebound);
        };
        let mut bonds = 0;
        self.for_each_resting_neighbor(target, |_, d2, sigma| {
            bonds += u32::from(cohesion.bonded(d2, sigma))
        });
        match cohesion.breakaway(rebound, least, bonds) {
            Breakaway::Leaves(speed) => Some(speed),
            Breakaway::Held => None,
        }
    }
}
