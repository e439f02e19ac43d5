//! The event records of a step: lift-offs, plate impacts and settling
//! from the plate contacts, collisions from the new grain contacts, in
//! the order the module docs of [`crate::reference::timestep`] give.
//!
//! Owns the records and the event counters; changes a grain's resting
//! flag, touch and undelivered charge, never its motion.

use super::body::{Plate, PlateTouch};
use super::{TimeStepper, BOUND_CONTACT_DURATIONS, KNOCK_FACTOR};
use crate::error::Result;
use crate::model::events::{EventHandler, EventKind, EventRecord};

impl TimeStepper {
    fn record(
        &self,
        k: usize,
        t: f64,
        kind: EventKind,
        partner: Option<usize>,
        normal_speed: f64,
        impulse: f64,
    ) -> EventRecord {
        let b = &self.bodies[k];
        EventRecord {
            time: t,
            kind,
            grain: k,
            partner,
            position: b.r,
            velocity: b.v,
            charge: b.charge,
            normal_speed,
            impulse,
            charge_delivered: 0.0,
            mass: b.mass,
            contact_distance: 0.0,
        }
    }

    /// The lift-off record of grain `k` if it rests, is off the bottom
    /// plate, and either the field lifts it or it was knocked off.
    pub(super) fn check_liftoff(&mut self, k: usize, t: f64) -> Option<EventRecord> {
        let b = &self.bodies[k];
        let on_bottom = self.touch_now[k] != u32::MAX
            && self.plates_now[self.touch_now[k] as usize].plate == Plate::Bottom;
        if !b.resting || on_bottom {
            return None;
        }
        let lifts = self
            .charging
            .lifts(b.radius, b.mass, self.params.gravity, 1.0, self.field_now);
        let knocked = b.v.norm() > KNOCK_FACTOR * self.params.settle_speed;
        let off_top = self.touch_now[k] != u32::MAX;
        if !(lifts || knocked || off_top) {
            return None;
        }
        let mut rec = self.record(k, t, EventKind::Liftoff, None, 0.0, 0.0);
        let b = &mut self.bodies[k];
        b.resting = false;
        rec.charge_delivered = std::mem::take(&mut b.undelivered[0]);
        self.counters.events[EventKind::Liftoff.index()] += 1;
        Some(rec)
    }

    /// Plate and collision records of the step just taken, in grain order
    /// (a grain's lift-off before its plate record), then collisions by
    /// pair.
    pub(super) fn emit(&mut self, t: f64, handler: &mut dyn EventHandler) -> Result<()> {
        let e_w = self.params.plate_restitution;
        let settle_speed = self.params.settle_speed;
        let bound_after = BOUND_CONTACT_DURATIONS * self.contact_duration() - 0.5 * self.dt;
        for k in 0..self.bodies.len() {
            if let Some(rec) = self.check_liftoff(k, t) {
                handler.on_event(&rec)?;
            }
            if let Some(rec) = self.plate_record(k, t, e_w, settle_speed, bound_after) {
                self.counters.events[rec.kind.index()] += 1;
                handler.on_event(&rec)?;
            }
        }
        self.collision_records(t, handler)
    }

    /// Grain `k`'s plate contact carried to this step, and its record if
    /// any: an impact at the onset of a contact (`bottom`, `top`, or
    /// `settle` when the rebound with restitution `e_w` would be slower than
    /// `settle_speed` and the field does not lift it), or `settle` when a
    /// flier has been bound to the bottom plate for `bound_after`. A contact
    /// going on, or a resting grain landing from a hop, keeps the charge it
    /// exchanges for its next record.
    fn plate_record(
        &mut self,
        k: usize,
        t: f64,
        e_w: f64,
        settle_speed: f64,
        bound_after: f64,
    ) -> Option<EventRecord> {
        let idx = self.touch_now[k];
        let prev = self.bodies[k].touch;
        let Some(pc) = (idx != u32::MAX).then(|| self.plates_now[idx as usize]) else {
            self.bodies[k].touch = None;
            return None;
        };
        let delta = self.q_old[k] - self.bodies[k].charge;
        let plate = pc.plate;
        let continuing = prev.filter(|p| p.plate == plate);
        let mut touch = PlateTouch {
            plate,
            since: continuing.map_or(t, |p| p.since),
            overlap: pc.overlap,
            force: pc.force,
            rebound: continuing.is_some_and(|p| p.rebound),
        };
        let b = self.bodies[k];
        let mut out = None;
        if continuing.is_some() || (plate == Plate::Bottom && b.resting) {
            // A contact going on, or a resting grain landing from a hop:
            // no record; the charge it exchanges waits for the next one.
            self.bodies[k].undelivered[plate.index()] += delta;
            if plate == Plate::Bottom && !b.resting && t - touch.since >= bound_after {
                // Bound to the plate without having bounced off.
                touch.rebound = false;
                self.bodies[k].resting = true;
                let mut rec = self.record(k, t, EventKind::Settle, None, 0.0, 0.0);
                rec.charge_delivered = std::mem::take(&mut self.bodies[k].undelivered[0]);
                out = Some(rec);
            }
        } else {
            let vn = -plate.sign() * self.v_half[k].z;
            let lifts =
                self.charging
                    .lifts(b.radius, b.mass, self.params.gravity, 1.0, self.field_now);
            let settles = plate == Plate::Bottom && e_w * vn < settle_speed && !lifts;
            let (kind, impulse) = match plate {
                Plate::Bottom if settles => (EventKind::Settle, b.mass * vn),
                Plate::Bottom => (EventKind::Bottom, b.mass * (1.0 + e_w) * vn),
                Plate::Top => (EventKind::Top, b.mass * (1.0 + e_w) * vn),
            };
            if settles {
                self.bodies[k].resting = true;
            }
            touch.rebound = !settles;
            let mut rec = self.record(k, t, kind, None, vn, impulse);
            rec.charge_delivered =
                delta + std::mem::take(&mut self.bodies[k].undelivered[plate.index()]);
            out = Some(rec);
        }
        self.bodies[k].touch = Some(touch);
        out
    }

    /// The collision records of the contacts that began at this step, two
    /// per pair (one for each grain) in pair order.
    fn collision_records(&mut self, t: f64, handler: &mut dyn EventHandler) -> Result<()> {
        for c in 0..self.pairs.len() {
            let p = self.pairs[c];
            if !p.new {
                continue;
            }
            let (i, j) = (p.i as usize, p.j as usize);
            let vn = -(self.v_half[i] - self.v_half[j]).dot(&p.n);
            let impulse = p.reduced_mass * (1.0 + p.law.restitution) * vn;
            self.bodies[i].last_collision = t;
            self.bodies[j].last_collision = t;
            self.counters.events[EventKind::Collision.index()] += 1;
            for (k, partner) in [(i, j), (j, i)] {
                let mut rec = self.record(k, t, EventKind::Collision, Some(partner), vn, impulse);
                rec.contact_distance = p.sigma;
                handler.on_event(&rec)?;
            }
        }
        Ok(())
    }
}
