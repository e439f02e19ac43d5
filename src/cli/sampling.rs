//! Runs of the event engine that stop at sample and snapshot times.

use crate::engine::{RunEnd, RunMonitor, Simulation};
use crate::error::Result;
use crate::model::events::EventHandler;
use crate::output::{sample_times, SeriesWriter, SnapshotWriter};
use std::io::Write;

/// One instant at which the run pauses.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Stop {
    time: f64,
    sample: bool,
    snapshot: bool,
}

/// The pauses of a run of `duration`: series rows every `interval` from 0
/// (when a series is written) and the snapshot times, in time order.
fn stops(duration: f64, interval: Option<f64>, snapshots: &[f64]) -> Vec<Stop> {
    let mut out: Vec<Stop> = Vec::new();
    if let Some(dt) = interval {
        out.extend(sample_times(duration, dt).into_iter().map(|time| Stop {
            time,
            sample: true,
            snapshot: false,
        }));
    }
    for &t in snapshots.iter().filter(|&&t| t <= duration) {
        match out.iter_mut().find(|s| s.time == t) {
            Some(s) => s.snapshot = true,
            None => out.push(Stop {
                time: t,
                sample: false,
                snapshot: true,
            }),
        }
    }
    out.sort_by(|a, b| a.time.total_cmp(&b.time));
    out
}

/// Runs `sim` to `duration`, writing a series row every `interval` and a
/// snapshot at each of `snapshots`. Pausing does not change the events:
/// predictions do not depend on where a run stops.
#[allow(clippy::too_many_arguments)]
pub fn run_with_samples<W: Write>(
    sim: &mut Simulation,
    duration: f64,
    interval: Option<f64>,
    snapshots: &[f64],
    series: Option<&mut SeriesWriter<W>>,
    snapshot_writer: Option<&SnapshotWriter>,
    handler: &mut dyn EventHandler,
    monitor: &mut dyn RunMonitor,
) -> Result<RunEnd> {
    let mut done_until = f64::NEG_INFINITY;
    run_samples_after(
        sim,
        duration,
        interval,
        snapshots,
        series,
        snapshot_writer,
        handler,
        monitor,
        &mut done_until,
    )
}

/// [`run_with_samples`] for the pauses after `done_until` only, which it
/// moves to each pause once its row and snapshot are written: an
/// interrupted run called again (or resumed from a checkpoint) with the
/// same `done_until` goes on where it stopped.
#[allow(clippy::too_many_arguments)]
pub fn run_samples_after<W: Write>(
    sim: &mut Simulation,
    duration: f64,
    interval: Option<f64>,
    snapshots: &[f64],
    mut series: Option<&mut SeriesWriter<W>>,
    snapshot_writer: Option<&SnapshotWriter>,
    handler: &mut dyn EventHandler,
    monitor: &mut dyn RunMonitor,
    done_until: &mut f64,
) -> Result<RunEnd> {
    // A pause within round-off of the last one written is that one (the
    // last sample of a shorter run is its duration, `sample_times`).
    let after = match *done_until {
        t if t.is_finite() => t + 1e-12 * t.abs(),
        t => t,
    };
    let pauses = stops(duration, interval, snapshots);
    for stop in pauses.into_iter().filter(|s| s.time > after) {
        sim.set_end(stop.time);
        let end = match series.as_deref_mut() {
            Some(s) => {
                let mut both = (&mut *handler, &mut *s);
                sim.run(&mut both, monitor)?
            }
            None => sim.run(handler, monitor)?,
        };
        if end == RunEnd::Interrupted {
            return Ok(end);
        }
        if stop.sample {
            if let Some(s) = series.as_deref_mut() {
                s.sample(sim)?;
            }
        }
        if stop.snapshot {
            if let Some(w) = snapshot_writer {
                w.write(sim)?;
            }
        }
        *done_until = stop.time;
    }
    sim.set_end(duration);
    match series {
        Some(s) => {
            let mut both = (handler, s);
            sim.run(&mut both, monitor)
        }
        None => sim.run(handler, monitor),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stops_merge_samples_and_snapshots() {
        let s = stops(1.0, Some(0.25), &[0.5, 0.6, 2.0]);
        let times: Vec<f64> = s.iter().map(|s| s.time).collect();
        assert_eq!(times, vec![0.0, 0.25, 0.5, 0.6, 0.75, 1.0]);
        assert!(s[2].sample && s[2].snapshot);
        assert!(!s[3].sample && s[3].snapshot);
    }
}
