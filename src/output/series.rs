//! The time series (`--series`): one CSV row every `run.sample_interval`.
//!
//! Owns the per-interval sums over the event stream (charge delivered to the
//! top plate, collisions) and the row format. The state columns (resting,
//! flying, clusters, kinetic energy) are read from the simulation at each
//! sample time.

use super::write_float;
use crate::analysis::{state_clusters, summarize};
use crate::engine::Simulation;
use crate::error::{Error, Result};
use crate::model::events::{EventHandler, EventKind, EventRecord};
use crate::output::State;
use std::io::Write;

/// The header of the time series.
pub const SERIES_HEADER: &str = "t,field,resting,flying,clusters,mean_radius,largest,charge_to_top,current,flier_kinetic_energy,collisions";

/// The sample instants of a run of `duration`: `k interval` for
/// `k = 0, 1, ...` up to the duration (a last instant within round-off of
/// the duration is the duration itself).
pub fn sample_times(duration: f64, interval: f64) -> Vec<f64> {
    let n = (duration / interval * (1.0 + 1e-12)).floor() as u64;
    (0..=n)
        .map(|k| (k as f64 * interval).min(duration))
        .collect()
}

/// Writes the time series; as an [`EventHandler`] it sums what happens
/// between rows.
pub struct SeriesWriter<W: Write> {
    out: W,
    row: Vec<u8>,
    reach: f64,
    min_cluster: usize,
    last_time: f64,
    charge_to_top: f64,
    collisions: u64,
}

/// What a time series has summed since its last row: what a checkpoint
/// keeps of it, so that a resumed run writes the rows the uninterrupted
/// run would have written.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SeriesCarry {
    /// Time of the last row, s.
    pub last_time: f64,
    /// Charge delivered to the top plate since, C.
    pub charge_to_top: f64,
    /// Collisions since.
    pub collisions: u64,
}

impl<W: Write> SeriesWriter<W> {
    /// A writer that continues a series whose header and first rows are
    /// already in `out`, with the sums `carry` since its last row.
    pub fn continuing(out: W, reach: f64, min_cluster: usize, carry: SeriesCarry) -> Self {
        SeriesWriter {
            out,
            row: Vec::with_capacity(256),
            reach,
            min_cluster,
            last_time: carry.last_time,
            charge_to_top: carry.charge_to_top,
            collisions: carry.collisions,
        }
    }

    /// The sums since the last row.
    pub fn carry(&self) -> SeriesCarry {
        SeriesCarry {
            last_time: self.last_time,
            charge_to_top: self.charge_to_top,
            collisions: self.collisions,
        }
    }

    /// The writer the rows go to.
    pub fn get_ref(&self) -> &W {
        &self.out
    }

    /// Flushes everything written so far (the header before a first row).
    pub fn flush(&mut self) -> Result<()> {
        self.out.flush().map_err(|e| Error::Output(e.to_string()))
    }

    /// Writes the header. `reach` and `min_cluster` define the clusters
    /// counted (docs/model.md, "Clusters").
    pub fn new(mut out: W, reach: f64, min_cluster: usize) -> Result<Self> {
        writeln!(out, "{SERIES_HEADER}").map_err(|e| Error::Output(e.to_string()))?;
        Ok(SeriesWriter {
            out,
            row: Vec::with_capacity(256),
            reach,
            min_cluster,
            last_time: 0.0,
            charge_to_top: 0.0,
            collisions: 0,
        })
    }

    /// Writes the row of the simulation's current time and starts a new
    /// interval.
    pub fn sample(&mut self, sim: &Simulation) -> Result<()> {
        let state = State::from_simulation(sim);
        let summary = summarize(&state_clusters(&state, self.reach), self.min_cluster);
        let t = state.time;
        let resting = state.resting_count();
        let flying = state.grains.len() - resting;
        let flier_energy: f64 = sim
            .grains()
            .iter()
            .zip(&state.grains)
            .filter(|(_, s)| !s.resting)
            .map(|(g, s)| 0.5 * g.mass * s.velocity.norm_squared())
            .sum();
        let mean_energy = if flying > 0 {
            flier_energy / flying as f64
        } else {
            0.0
        };
        let interval = t - self.last_time;
        let current = if interval > 0.0 {
            self.charge_to_top / interval
        } else {
            0.0
        };
        let r = &mut self.row;
        r.clear();
        write_float(r, t);
        r.push(b',');
        write_float(r, state.field);
        let _ = write!(r, ",{resting},{flying},{},", summary.clusters);
        write_float(r, summary.mean_radius);
        let _ = write!(r, ",{},", summary.largest);
        write_float(r, self.charge_to_top);
        r.push(b',');
        write_float(r, current);
        r.push(b',');
        write_float(r, mean_energy);
        let _ = writeln!(r, ",{}", self.collisions);
        self.out
            .write_all(r)
            .and_then(|_| self.out.flush())
            .map_err(|e| Error::Output(e.to_string()))?;
        self.last_time = t;
        self.charge_to_top = 0.0;
        self.collisions = 0;
        Ok(())
    }
}

impl<W: Write> EventHandler for SeriesWriter<W> {
    fn on_event(&mut self, e: &EventRecord) -> Result<()> {
        match e.kind {
            EventKind::Top => self.charge_to_top += e.charge_delivered,
            EventKind::Collision if e.partner.is_some_and(|j| e.grain < j) => self.collisions += 1,
            _ => {}
        }
        Ok(())
    }
}
