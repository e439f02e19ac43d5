//! The event loop of a lone grain between the plates (one grain, so
//! nothing to meet): its plate contacts run back to back, the next one
//! kept at hand instead of in the calendar.
//!
//! Owns no state of its own: it is [`Simulation::step`] for a flier whose
//! every event is a plate contact, and it applies each contact and
//! predicts the next with the same functions as `step` (the same
//! operations, so the same events, records and counters). It may not
//! change what an event does: anything but a rebound (a settle, a
//! lift-off, a recheck, a field change, the end of the run, the audit) is
//! left to `step`, with the calendar as `step` would have left it.

use super::pending::Pending;
use super::Simulation;
use crate::engine::calendar::event_time;
use crate::engine::predict::PlateStatus;
use crate::error::Result;
use crate::model::events::{EventHandler, EventKind};

/// The lone grain.
const I: usize = 0;

impl Simulation {
    /// Whether the run may take the lone grain's loop: one grain between
    /// plates, without image-force zones (whose crossings are events of
    /// their own) and without a scattered lift-off threshold (whose zeros
    /// of the field are system events that `step` must see in order).
    pub(super) fn is_lone_flier_run(&self) -> bool {
        let world = &self.world;
        world.grains.len() == 1
            && world.params.has_plates()
            && world.image_zones.is_none()
            && world.params.threshold_scatter == 0.0
    }

    /// Processes at most `budget` plate contacts of the lone grain back to
    /// back, from the calendar's entry on, and returns how many: 0 when
    /// that entry is anything but a plate contact the loop can take (then
    /// [`Simulation::step`] takes it). The contact after the last one
    /// processed goes back into the calendar.
    pub(super) fn lone_plate_contacts(
        &mut self,
        handler: &mut dyn EventHandler,
        budget: u32,
    ) -> Result<u32> {
        if !self.lone || self.audit {
            return Ok(0);
        }
        let (Pending::Plate(mut plate), Some(time)) =
            (self.sched.pending[I], self.sched.calendar.time_of(I))
        else {
            return Ok(0);
        };
        let mut time = time.into_inner();
        // (Asked once: a handler's answer does not change during a run.)
        let wants_records = handler.wants_records();
        let mut done = 0;
        while done < budget {
            // What `step` checks first: a field change comes before the
            // contact, nothing happens after the end, and an entry in the
            // past is an error it reports. (A NaN time is not within the
            // run: the calendar refuses it below.)
            let next_change = self.world.next_change;
            let change_first = next_change <= self.end && time >= next_change;
            let within_run = time <= self.end;
            if plate == PlateStatus::Neither || change_first || !within_run || time < self.world.now
            {
                break;
            }
            self.watchdog.entry(I, time)?;
            self.world.now = time;
            self.sched.counters.calendar_pops += 1;
            done += 1;
            let contact = if plate == PlateStatus::Bottom {
                let radius = self.world.grains[I].radius;
                let state = self
                    .world
                    .plate_hit_state(I, radius, &self.sched.plate_cache[I]);
                self.world.bottom_contact(I, state)
            } else {
                let level = self.world.params.gap - self.world.grains[I].radius;
                let state = self
                    .world
                    .plate_hit_state(I, level, &self.sched.plate_cache[I]);
                self.world.top_contact(I, state)
            };
            self.report_contact(I, &contact, handler, wants_records)?;
            if contact.kind == EventKind::Settle {
                // Resting now: `step`'s way on (it replaces the entry).
                self.after_bottom_contact(I, true)?;
                return Ok(done);
            }
            // `predict` for a lone flier: its own next event, scheduled.
            self.sched.counters.predictions += 1;
            match self.sched.next_own_event(&self.world, I) {
                (Pending::Plate(next), t) => {
                    self.sched.counters.calendar_updates += 1;
                    (plate, time) = (next, t);
                }
                (what, t) => {
                    self.sched.set_pending(I, what, t)?;
                    return Ok(done);
                }
            }
        }
        self.sched.pending[I] = Pending::Plate(plate);
        self.sched.calendar.schedule(I, event_time(time, I)?);
        Ok(done)
    }
}
