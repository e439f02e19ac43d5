//! The event calendar: which grain has the earliest pending event.
//!
//! Owns only the ordering of grains by the time of their next event (the
//! sorter, in DynamO's terms). What the events are, and whether they are still
//! valid, is the engine's business. Each grain has at most one entry; ties
//! are broken by the smaller grain index, so every implementation pops the
//! same sequence.

mod indexed_heap;
mod reference;

pub use indexed_heap::IndexedHeap;
pub use reference::ReferenceCalendar;

use crate::error::{Error, Result};
use ordered_float::NotNan;

/// An event time that is a number (never NaN).
pub type EventTime = NotNan<f64>;

/// Turns a time into an [`EventTime`], or an error naming the grain.
pub fn event_time(t: f64, grain: usize) -> Result<EventTime> {
    NotNan::new(t).map_err(|_| Error::Simulation {
        time: f64::NAN,
        message: format!("grain {grain}: predicted event time is NaN"),
    })
}

/// The interface every calendar implements.
pub trait EventCalendar {
    /// A calendar for grains `0..n`, all without an entry.
    fn with_grains(n: usize) -> Self
    where
        Self: Sized;
    /// Sets (or replaces) the entry of `grain`.
    fn schedule(&mut self, grain: usize, time: EventTime);
    /// Removes the entry of `grain`, if any.
    fn cancel(&mut self, grain: usize);
    /// The earliest entry `(grain, time)` without removing it.
    fn peek(&self) -> Option<(usize, EventTime)>;
    /// The time of the entry of `grain`, if it has one.
    fn time_of(&self, grain: usize) -> Option<EventTime>;
}

/// Which calendar a run uses (`numerics.calendar`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CalendarKind {
    /// The indexed binary heap (default).
    #[default]
    Heap,
    /// The `priority-queue` crate, kept as the reference.
    Reference,
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn drain<C: EventCalendar>(ops: &[(usize, f64)], n: usize) -> Vec<(usize, f64)> {
        let mut cal = C::with_grains(n);
        let mut out = Vec::new();
        for (k, &(g, t)) in ops.iter().enumerate() {
            if k % 7 == 3 {
                cal.cancel(g);
            } else {
                cal.schedule(g, NotNan::new(t).unwrap());
            }
            if k % 5 == 4 {
                if let Some((g, t)) = cal.peek() {
                    out.push((g, t.into_inner()));
                    cal.cancel(g);
                }
            }
        }
        while let Some((g, t)) = cal.peek() {
            out.push((g, t.into_inner()));
            cal.cancel(g);
        }
        out
    }

    #[test]
    fn heap_and_reference_pop_the_same_sequence() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        let n = 50;
        // Coarse times produce many ties.
        let ops: Vec<(usize, f64)> = (0..5000)
            .map(|_| (rng.random_range(0..n), rng.random_range(0..20) as f64))
            .collect();
        assert_eq!(
            drain::<IndexedHeap>(&ops, n),
            drain::<ReferenceCalendar>(&ops, n)
        );
    }
}
