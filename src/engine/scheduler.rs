//! The scheduler's state (DynamO's scheduler and sorter): the calendar,
//! each grain's pending event, what the last predictions found, the pair
//! being resolved now, and the counters.
//!
//! Owns when things happen and never what they do: no field of a grain is
//! changed here. Predictions are `next_event.rs`.

use super::counters::Counters;
use super::pending::{PairCandidate, Pending, PlateCache, RunnerUp};
use crate::engine::calendar::{event_time, Calendar};
use crate::error::Result;

/// The pending events of a run and the records that spare searches.
pub(super) struct Scheduler {
    pub(super) calendar: Calendar,
    pub(super) pending: Vec<Pending>,
    /// Per grain, the best pair of its last cell scan (with cells only).
    pub(super) pair_best: Vec<PairCandidate>,
    /// Per grain, the runner-up of its last scan (with the lists only;
    /// empty, every stale pop scans again).
    pub(super) runner_up: Vec<RunnerUp>,
    /// Per flier, its last plate search (between plates only).
    pub(super) plate_cache: Vec<PlateCache>,
    /// The pair whose collision is being applied now: its approach is
    /// resolved, so its predictions do not find it again at this instant.
    pub(super) resolved_pair: Option<(usize, usize)>,
    pub(super) counters: Counters,
}

impl Scheduler {
    /// Time of grain `k`'s pending event (infinite when idle): the
    /// calendar's entry, the one copy of it.
    #[inline]
    pub(super) fn pending_time(&self, k: usize) -> f64 {
        self.calendar
            .time_of(k)
            .map_or(f64::INFINITY, |t| t.into_inner())
    }

    #[inline(always)]
    pub(super) fn set_pending(&mut self, i: usize, what: Pending, time: f64) -> Result<()> {
        self.pending[i] = what;
        if what == Pending::Idle {
            self.calendar.cancel(i);
        } else {
            self.counters.calendar_updates += 1;
            self.calendar.schedule(i, event_time(time, i)?);
        }
        Ok(())
    }

    /// The partner grain `i` is colliding with now, if any.
    #[inline]
    pub(super) fn resolved_partner(&self, i: usize) -> Option<usize> {
        match self.resolved_pair {
            Some((a, b)) if a == i => Some(b),
            Some((a, b)) if b == i => Some(a),
            _ => None,
        }
    }
}
