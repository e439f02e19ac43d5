//! The tangential part of a plate rebound: the tangential restitution
//! `contact.plate_tangential_restitution` and the rough plate's random
//! kick `contact.plate_roughness` (docs/model-extensions.md).
//!
//! Owns the kicks' draws from the random stream; the normal rebound is
//! `rules/plate_contact.rs`.

use crate::engine::world::World;
use rand_distr::{Distribution, StandardNormal};

impl World {
    /// Tangential kick of a rough plate for a rebound at speed `rebound`.
    #[inline]
    pub(in crate::engine) fn roughness_kick(&mut self, rebound: f64) -> (f64, f64) {
        let r = self.params.plate_roughness;
        if r == 0.0 {
            return (0.0, 0.0);
        }
        self.random_kick(r * rebound)
    }

    /// Two independent normal kicks of standard deviation `scale`.
    #[cold]
    pub(in crate::engine) fn random_kick(&mut self, scale: f64) -> (f64, f64) {
        let xi_x: f64 = StandardNormal.sample(&mut self.rng);
        let xi_y: f64 = StandardNormal.sample(&mut self.rng);
        (scale * xi_x, scale * xi_y)
    }

    /// Tangential velocity after a plate rebound at speed `rebound`: the
    /// incoming one times the tangential restitution `e_t`, plus the
    /// roughness kick.
    #[inline(always)]
    pub(in crate::engine) fn rebound_tangential(
        &mut self,
        vx: f64,
        vy: f64,
        rebound: f64,
    ) -> (f64, f64) {
        let et = self.params.plate_tangential_restitution;
        let (vx, vy) = if et == 1.0 {
            (vx, vy)
        } else {
            (et * vx, et * vy)
        };
        let (kx, ky) = self.roughness_kick(rebound);
        (vx + kx, vy + ky)
    }
}
