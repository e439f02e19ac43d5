//! Image-force zones (`image_force`, docs/model-extensions.md): a flier
//! crossing a face between zones flies on with the new zone's force
//! factor.
//!
//! Owns that crossing; the zones' faces, factors and the exit search are
//! `model::image_zones`, the factor's use in a flight's electric term
//! `world.rs`.

use crate::engine::world::World;

impl World {
    /// Flier `i` crosses a face between image-force zones (bookkeeping,
    /// not an event of the stream): re-anchored on the face with its
    /// velocity from the old closed form, it flies on with the new zone's
    /// force factor, and its next event is to be predicted anew.
    pub(in crate::engine) fn cross_zone(&mut self, i: usize, up: bool) {
        self.reanchor(i);
        let (radius, gap) = (self.grains[i].radius, self.params.gap);
        let zones = self
            .image_zones
            .as_mut()
            .expect("zone crossing without zones");
        let face = zones.cross(i, up, radius, gap);
        let electric = self.electric_term(i, self.grains[i].charge);
        let g = &mut self.grains[i];
        g.flight.r0.z = face;
        g.flight.electric = electric;
        g.version = g.version.wrapping_add(1);
    }

    /// The lower face of flier `i`'s image-force zone, as a centre height:
    /// its centre stays above it until its zone exit (a predicted event).
    /// `-inf` without zones or for a resting grain.
    #[inline]
    pub(in crate::engine) fn zone_floor(&self, i: usize) -> f64 {
        match &self.image_zones {
            Some(zones) if self.grains[i].is_flying() => {
                zones.faces(i, self.grains[i].radius, self.params.gap).0
            }
            _ => f64::NEG_INFINITY,
        }
    }
}
