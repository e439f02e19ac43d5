//! Plate hits (docs/model.md, "Plate hits"): a flier touching the bottom
//! plate takes its contact charge and rebounds with the plate restitution,
//! or settles when it is too slow to rebound and the field cannot lift it;
//! one touching the top plate takes the top plate's charge and rebounds.
//!
//! Owns what a plate contact does to the grain. The tangential part of a
//! rebound is `options/plate_rebound.rs`, screening
//! `options/screening.rs`, the scattered threshold
//! `options/threshold_scatter.rs`.

use crate::engine::grain::Phase;
use crate::engine::pending::PlateCache;
use crate::engine::predict::PlateStatus;
use crate::engine::world::World;
use crate::model::events::EventKind;
use crate::model::trajectory::Flight;
use nalgebra::Vector3;

/// What a plate contact did, for the event stream.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(in crate::engine) struct PlateContact {
    /// `Bottom`, `Settle` or `Top`.
    pub(in crate::engine) kind: EventKind,
    /// Normal approach speed just before, m/s.
    pub(in crate::engine) normal_speed: f64,
    /// Normal momentum received, N s.
    pub(in crate::engine) impulse: f64,
    /// Charge delivered to the plate, C.
    pub(in crate::engine) charge_delivered: f64,
}

impl World {
    /// Position (at height `level`), velocity and field phase `(sin, cos)`
    /// of flier `i` at its plate hit now. The vertical velocity and the
    /// phase are the plate search's (`hit`, the grain's cache entry), when
    /// the search was for this flight and this instant.
    #[inline(always)]
    pub(in crate::engine) fn plate_hit_state(
        &self,
        i: usize,
        level: f64,
        hit: &PlateCache,
    ) -> (Vector3<f64>, Vector3<f64>, (f64, f64)) {
        let g = &self.grains[i];
        let ((mut r, v), phase) = if hit.version == g.version
            && hit.t0 == g.flight.t0
            && hit.status != PlateStatus::Neither
            && hit.time == self.now
        {
            let [x, y, vx, vy] = g.flight.planar_state_at(&self.drive, self.now);
            (
                (
                    Vector3::new(x, y, level),
                    Vector3::new(vx, vy, hit.velocity),
                ),
                hit.phase,
            )
        } else {
            (
                self.raw_state(i, self.now),
                self.params.field.sin_cos_at(self.now),
            )
        };
        r.z = level;
        (r, v, phase)
    }

    /// Flier `i` touches the bottom plate now in the state `(r, v, phase)`
    /// of [`World::plate_hit_state`]: it takes the contact charge,
    /// then settles or rebounds (docs/model.md, "Plate hits").
    #[inline(always)]
    pub(in crate::engine) fn bottom_contact(
        &mut self,
        i: usize,
        (r, mut v, phase): (Vector3<f64>, Vector3<f64>, (f64, f64)),
    ) -> PlateContact {
        let t = self.now;
        let g = &self.grains[i];
        let (radius, mass, charge_before) = (g.radius, g.mass, g.charge);
        let vn = v.z.abs();
        let chi = self.screening_factor(i);
        let charging = self.params.charging;
        let e = self.params.field.value_at_phase(phase.0);
        let q = charging.bottom_charge(radius, e, chi);
        let rebound = self.params.plate_restitution * vn;
        let mut lifts = charging.lifts(radius, mass, self.params.gravity, chi, e);
        // With a scattered threshold, a grain slow enough to settle draws
        // its offset and stays unless the field already exceeds it.
        if rebound < self.params.settle_speed {
            if let Some(scatter) = &mut self.scatter {
                scatter.draw(i, &mut self.rng);
                lifts = e.abs() >= self.liftoff_threshold(i, chi);
            }
        }
        // At its lift-off instant the condition holds exactly; round-off
        // of E(t) must not settle the grain for it to lift again at this
        // same instant, for ever (a grain knocked back onto the plate as
        // it lifts off).
        let settles = rebound < self.params.settle_speed
            && !lifts
            && self
                .params
                .field
                .first_time_at_least(t, self.liftoff_threshold(i, chi))
                != Some(t);
        let (kind, kept) = if settles {
            let gr = &mut self.grains[i];
            gr.charge = q;
            gr.phase = Phase::Resting;
            gr.flight = Flight::at_rest(t, r);
            gr.version = gr.version.wrapping_add(1);
            (EventKind::Settle, 0.0)
        } else {
            (v.x, v.y) = self.rebound_tangential(v.x, v.y, rebound);
            v.z = rebound;
            let electric =
                self.electric_term_at_phase(i, |e| charging.bottom_charge(radius, e, chi), phase.0);
            self.relaunch_at_phase(i, r, v, q, electric, phase);
            (EventKind::Bottom, rebound)
        };
        PlateContact {
            kind,
            normal_speed: vn,
            impulse: mass * (vn + kept),
            charge_delivered: charge_before - q,
        }
    }

    /// Flier `i` touches the top plate now in the state `(r, v, phase)` of
    /// [`World::plate_hit_state`]: it takes the contact charge and
    /// rebounds (docs/model.md, "Plate hits").
    #[inline(always)]
    pub(in crate::engine) fn top_contact(
        &mut self,
        i: usize,
        (r, mut v, phase): (Vector3<f64>, Vector3<f64>, (f64, f64)),
    ) -> PlateContact {
        let g = &self.grains[i];
        let (radius, mass, charge_before) = (g.radius, g.mass, g.charge);
        let vn = v.z.abs();
        let charging = self.params.charging;
        let e = self.params.field.value_at_phase(phase.0);
        let q = charging.top_charge(radius, e);
        let rebound = self.params.plate_restitution * vn;
        (v.x, v.y) = self.rebound_tangential(v.x, v.y, rebound);
        v.z = -rebound;
        let electric = self.electric_term_at_phase(i, |e| charging.top_charge(radius, e), phase.0);
        self.relaunch_at_phase(i, r, v, q, electric, phase);
        PlateContact {
            kind: EventKind::Top,
            normal_speed: vn,
            impulse: mass * (vn + rebound),
            charge_delivered: charge_before - q,
        }
    }
}
