//! Output: the event CSV stream, the run statistics and summary, the time
//! series, grain states (CSV, extended XYZ), snapshots, top-view pictures,
//! coarsening plots, the pictures of hysteresis loops and phase diagrams,
//! the speed-against-error plot and the cost-per-event plot of the benches.
//!
//! Stream sinks implement [`crate::events::EventHandler`]; nothing here can
//! change the simulation.

pub mod accuracy_plot;
mod cost_plot;
mod events_csv;
pub mod hysteresis_plot;
pub mod picture;
pub mod plot;
mod series;
mod snapshots;
pub mod state;
mod statistics;
pub mod xyz;

pub use accuracy_plot::{write_accuracy_plot, AccuracyPanel, AccuracyPoint};
pub use cost_plot::{write_cost_plot, CostCurve};
pub use events_csv::EventCsvWriter;
pub use picture::{write_top_view, PictureOptions};
pub use plot::write_coarsening_plot;
pub use series::{sample_times, SeriesWriter, SERIES_HEADER};
pub use snapshots::SnapshotWriter;
pub use state::{read_state_csv, GrainState, State, StateFile};
pub use statistics::{Histogram, RunFacts, Statistics, Summary};
pub use xyz::{append_xyz_frame, XyzWriter};

use std::io::Write;

/// Appends `x` in shortest round-trip form (`0.1`, `1e-7`, `-3.5`).
#[inline]
pub fn write_float(out: &mut Vec<u8>, x: f64) {
    // Rust's Debug for f64 is the shortest representation that reads back
    // to the same number, switching to exponent form for tiny and huge
    // magnitudes.
    let _ = write!(out, "{x:?}");
}
