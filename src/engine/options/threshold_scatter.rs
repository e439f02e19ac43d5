//! The scattered lift-off threshold (`screening.threshold_scatter`,
//! docs/model-extensions.md): each resting grain's offset, drawn at every
//! zero of the field, and the threshold and contact charge that follow.
//!
//! Owns the draws from the random stream for the offsets; the offsets'
//! table and law are `model::scatter`.

use crate::engine::world::World;
use crate::model::scatter::charge_factor_at_threshold;

impl World {
    /// Draws the threshold offset of every resting grain, in grain order
    /// (reproducible), when the scatter is on.
    pub(in crate::engine) fn draw_threshold_offsets(&mut self) {
        let Some(scatter) = &mut self.scatter else {
            return;
        };
        for (i, g) in self.grains.iter().enumerate() {
            if !g.is_flying() {
                scatter.draw(i, &mut self.rng);
            }
        }
    }

    /// The field at which resting grain `i` with screening factor `chi`
    /// lifts in the current half-period: `E1 / sqrt(chi)`, plus its
    /// offset when the threshold scatters.
    pub(in crate::engine) fn liftoff_threshold(&self, i: usize, chi: f64) -> f64 {
        let mean = self.mean_liftoff_field(i, chi);
        match &self.scatter {
            None => mean,
            Some(scatter) => scatter.threshold(i, mean, self.mean_liftoff_field(i, 1.0)),
        }
    }

    /// The screening factor whose contact charge makes resting grain `i`
    /// lift at its scattered threshold (`chi` itself without scatter).
    pub(in crate::engine) fn liftoff_charge_factor(&self, i: usize, chi: f64) -> f64 {
        if self.scatter.is_none() {
            return chi;
        }
        let threshold = self.liftoff_threshold(i, chi);
        charge_factor_at_threshold(chi, self.mean_liftoff_field(i, chi), threshold)
    }
}
