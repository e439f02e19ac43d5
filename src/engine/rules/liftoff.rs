//! Lift-off (docs/model.md, "Lift-off"): a resting grain leaves the
//! bottom plate when the field's pull on its contact charge beats gravity
//! (with screening, at `E1 / sqrt(chi)`; with the scattered threshold, at
//! its drawn offset).
//!
//! Owns the lift-off threshold and what a lift-off does: the grain takes
//! the contact charge of the instant and flies from rest.

use crate::engine::world::World;
use crate::model::events::{EventKind, EventRecord};
use nalgebra::Vector3;

/// What a lift-off did.
pub(in crate::engine) struct LiftOff {
    /// Its record for the stream.
    pub(in crate::engine) record: EventRecord,
    /// The resting neighbours that lost a neighbour (their lift-off
    /// instants change).
    pub(in crate::engine) around: Vec<usize>,
}

impl World {
    /// The field `E1 / sqrt(chi)` at which resting grain `i` with
    /// screening factor `chi` lifts without scatter.
    pub(in crate::engine) fn mean_liftoff_field(&self, i: usize, chi: f64) -> f64 {
        let g = &self.grains[i];
        self.params
            .charging
            .liftoff_field(g.radius, g.mass, self.params.gravity, chi)
    }

    /// Resting grain `i` lifts off now: it leaves the resting grid and
    /// flies from rest at the plate with the contact charge of this
    /// instant (screened, and at its scattered threshold when that is on).
    pub(in crate::engine) fn lift_off(&mut self, i: usize) -> LiftOff {
        let t = self.now;
        let chi = self.screening_factor(i);
        let chi = self.liftoff_charge_factor(i, chi);
        let g = self.grains[i];
        let e = self.params.field.value(t);
        let q = self.params.charging.bottom_charge(g.radius, e, chi);
        let mut r = g.flight.r0;
        r.z = g.radius;
        let around = self.update_resting_neighbors(i, false);
        self.relaunch(i, r, Vector3::zeros(), q);
        let mut record = self.record(i, EventKind::Liftoff, None, 0.0, 0.0);
        record.charge_delivered = g.charge - q;
        LiftOff { record, around }
    }
}
