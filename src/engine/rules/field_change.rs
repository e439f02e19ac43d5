//! System events of the field (not in the stream): a change of the field
//! schedule (`[[field.schedule]]`) and, with the scattered threshold, a
//! zero of the field, where every resting grain draws its offset for the
//! half-period that starts.
//!
//! Owns what these instants do to the grains; every grain's (or every
//! resting grain's) next event is then predicted anew by the loop.

use crate::engine::world::{lookahead, World};
use crate::model::scatter::next_zero_of_field;

impl World {
    /// The next change of the field schedule, now: every flier is re-based
    /// on the new field (position and velocity from the old closed form,
    /// the new electric term and phase).
    pub(in crate::engine) fn change_field(&mut self) {
        let change = self.params.schedule.changes[self.change_index];
        self.now = change.start;
        self.lookahead = lookahead(&change.field);
        self.change_index += 1;
        self.next_change = self
            .params
            .schedule
            .changes
            .get(self.change_index)
            .map_or(f64::INFINITY, |c| c.start);
        // Position and velocity at the change from the old closed form...
        for i in 0..self.grains.len() {
            self.reanchor(i);
        }
        // ...then the new field's electric term and phase.
        self.params.field = change.field;
        self.drive = self.params.drive();
        if let Some(scatter) = &mut self.scatter {
            scatter.next_zero = next_zero_of_field(&change.field, self.now);
        }
        let (sin0, cos0) = change.field.sin_cos_at(self.now);
        for i in 0..self.grains.len() {
            if !self.grains[i].is_flying() {
                continue;
            }
            let electric = self.electric_term(i, self.grains[i].charge);
            let g = &mut self.grains[i];
            g.flight.electric = electric;
            g.flight.sin0 = sin0;
            g.flight.cos0 = cos0;
            g.version = g.version.wrapping_add(1);
        }
    }

    /// A zero of the field at `zero` with `screening.threshold_scatter`
    /// on: every resting grain draws its threshold offset for the
    /// half-period that starts.
    pub(in crate::engine) fn field_zero(&mut self, zero: f64) {
        self.now = zero;
        let scatter = self
            .scatter
            .as_mut()
            .expect("a zero event needs the scatter");
        scatter.next_zero = next_zero_of_field(&self.params.field, zero);
        self.draw_threshold_offsets();
    }
}
