//! Output sinks: the event CSV stream and the run statistics.
//!
//! Each sink implements [`crate::events::EventHandler`]; none of them can
//! change the simulation.

mod events_csv;
mod statistics;

pub use events_csv::EventCsvWriter;
pub use statistics::{Histogram, RunFacts, Statistics, Summary};

use std::io::Write;

/// Appends `x` in shortest round-trip form (`0.1`, `1e-7`, `-3.5`).
#[inline]
pub fn write_float(out: &mut Vec<u8>, x: f64) {
    // Rust's Debug for f64 is the shortest representation that reads back
    // to the same number, switching to exponent form for tiny and huge
    // magnitudes.
    let _ = write!(out, "{x:?}");
}
