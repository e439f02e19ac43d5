//! The watchdog of the event loop: a run whose simulated time stops
//! advancing beyond round-off while events go on (a Zeno sequence the
//! model does not cut off, events closer than the resolution of `f64`
//! times) stops with an error naming the grain and the instant, instead
//! of hanging.
//!
//! Owns the count of calendar entries at one instant; it reads the time
//! and grain of each entry and changes nothing else.

use crate::error::{Error, Result};

/// Calendar entries allowed at one instant, besides [`PER_GRAIN`] per
/// grain: every grain may lift at one instant (a DC field switched on),
/// each with its neighbours' predictions, so the bound grows with the
/// grain count.
const ENTRIES_AT_ONE_INSTANT: u64 = 1 << 20;

/// Further calendar entries allowed at one instant per grain.
const PER_GRAIN: u64 = 256;

/// Times within this many units of round-off of the watched instant count
/// as that instant.
const ROUND_OFF_ULPS: f64 = 64.0;

/// Counts the calendar entries processed since simulated time last
/// advanced beyond round-off.
#[derive(Debug, Clone, Copy)]
pub(super) struct Watchdog {
    /// Times up to this one are the watched instant.
    until: f64,
    /// Entries at the watched instant so far.
    entries: u64,
    /// Entries allowed at one instant.
    limit: u64,
}

impl Watchdog {
    /// The watchdog of a run of `grains` grains.
    pub(super) fn new(grains: usize) -> Self {
        Watchdog {
            until: f64::NEG_INFINITY,
            entries: 0,
            limit: ENTRIES_AT_ONE_INSTANT + PER_GRAIN * grains as u64,
        }
    }

    /// Grain `i`'s calendar entry at `t` is processed: an error when too
    /// many came at one instant.
    #[inline(always)]
    pub(super) fn entry(&mut self, i: usize, t: f64) -> Result<()> {
        if t > self.until {
            self.until = t + ROUND_OFF_ULPS * f64::EPSILON * t.abs();
            self.entries = 0;
            return Ok(());
        }
        self.entries += 1;
        if self.entries < self.limit {
            return Ok(());
        }
        Err(stalled(i, t, self.entries))
    }
}

/// The error of a run stuck at one instant.
#[cold]
#[inline(never)]
fn stalled(i: usize, t: f64, entries: u64) -> Error {
    Error::Simulation {
        time: t,
        message: format!(
            "{entries} events without simulated time advancing beyond round-off (the last of \
             grain {i}): events closer than the resolution of the clock at t = {t:?} s; look at \
             field.frequency, cell.gap against the grain diameter, contact.* (restitutions \
             below 1 without settle_speed or min_separation_speed)"
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_entries_at_one_instant_and_resets_when_time_advances() {
        let mut w = Watchdog::new(0);
        let limit = ENTRIES_AT_ONE_INSTANT;
        let t = 1.0;
        for _ in 0..limit {
            w.entry(3, t).unwrap();
        }
        // Still the same instant, to round-off: the limit is reached.
        let err = w.entry(3, t + f64::EPSILON).unwrap_err().to_string();
        assert!(
            err.contains("grain 3") && err.contains("field.frequency"),
            "{err}"
        );
        // Time moving on resets the count.
        let mut w = Watchdog::new(0);
        for k in 0..2 * limit {
            w.entry(0, t + k as f64 * 1e-9).unwrap();
        }
    }
}
