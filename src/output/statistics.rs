//! Run statistics: event counts, impact speeds, plate pressures, current,
//! the collision virial, and the summary that reports them.

use crate::engine::Counters;
use crate::error::{Error, Result};
use crate::model::events::{EventHandler, EventKind, EventRecord};
use crate::scene::Scene;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// A histogram of speeds on logarithmic bins.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct Histogram {
    /// Bin edges, m/s (`counts[k]` counts speeds in `[edges[k], edges[k+1])`).
    pub edges: Vec<f64>,
    /// Counts per bin (speeds below the first edge go in the first bin,
    /// above the last in the last).
    pub counts: Vec<u64>,
}

impl Histogram {
    /// Eight bins a decade from 1e-6 to 1e2 m/s.
    pub fn speeds() -> Self {
        let edges: Vec<f64> = (0..=64)
            .map(|k| 10f64.powf(-6.0 + k as f64 / 8.0))
            .collect();
        Histogram {
            counts: vec![0; edges.len() - 1],
            edges,
        }
    }

    /// Adds one value.
    pub fn add(&mut self, v: f64) {
        let k = ((v.log10() + 6.0) * 8.0).floor();
        let k = if k.is_nan() { 0.0 } else { k };
        let k = (k.max(0.0) as usize).min(self.counts.len() - 1);
        self.counts[k] += 1;
    }
}

/// Running sums over the event stream.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct Statistics {
    counts: [u64; 5],
    grain_speed_sum: f64,
    grain_impacts: u64,
    plate_speed_sum: f64,
    plate_impacts: u64,
    grain_speeds: Histogram,
    plate_speeds: Histogram,
    bottom_momentum: f64,
    top_momentum: f64,
    charge_to_top: f64,
    virial: f64,
}

impl Default for Statistics {
    fn default() -> Self {
        Statistics {
            counts: [0; 5],
            grain_speed_sum: 0.0,
            grain_impacts: 0,
            plate_speed_sum: 0.0,
            plate_impacts: 0,
            grain_speeds: Histogram::speeds(),
            plate_speeds: Histogram::speeds(),
            bottom_momentum: 0.0,
            top_momentum: 0.0,
            charge_to_top: 0.0,
            virial: 0.0,
        }
    }
}

impl EventHandler for Statistics {
    fn on_event(&mut self, e: &EventRecord) -> Result<()> {
        self.counts[e.kind.index()] += 1;
        match e.kind {
            EventKind::Collision => {
                // Two records per collision: count the pair once.
                if e.partner.is_some_and(|j| e.grain < j) {
                    self.grain_speed_sum += e.normal_speed;
                    self.grain_impacts += 1;
                    self.grain_speeds.add(e.normal_speed);
                    self.virial += e.contact_distance * e.impulse;
                }
            }
            EventKind::Bottom | EventKind::Settle => {
                self.plate_speed_sum += e.normal_speed;
                self.plate_impacts += 1;
                self.plate_speeds.add(e.normal_speed);
                self.bottom_momentum += e.impulse;
            }
            EventKind::Top => {
                self.plate_speed_sum += e.normal_speed;
                self.plate_impacts += 1;
                self.plate_speeds.add(e.normal_speed);
                self.top_momentum += e.impulse;
                self.charge_to_top += e.charge_delivered;
            }
            EventKind::Liftoff => {}
        }
        Ok(())
    }
}

/// What a finished (or interrupted) run reports.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Summary {
    /// Number of grains.
    pub grains: usize,
    /// Simulated time, s.
    pub simulated_time: f64,
    /// Wall-clock time, s.
    pub wall_time: f64,
    /// True when the run was stopped before its end.
    pub interrupted: bool,
    /// Event-stream rows by kind: one row per grain and event, so a
    /// collision is two `collision` rows (see `collisions` for the pairs).
    pub events: BTreeMap<String, u64>,
    /// Grain-grain collisions, each pair collision counted once (half the
    /// `collision` rows).
    pub collisions: u64,
    /// Physical events (collisions counted once per pair).
    pub physical_events: u64,
    /// Physical events per wall-clock second.
    pub events_per_second: f64,
    /// Resting grains knocked loose by impacts (`contact.dislodge`; each is
    /// also a `collision` row, never a `liftoff`).
    pub dislodged: u64,
    /// Pairs pressed together after a collision that hopped apart instead
    /// of stalling the run (docs/model.md, "Grain-grain collisions").
    pub pressed_hops: u64,
    /// Grain-grain collisions per grain per simulated second.
    pub collisions_per_grain_per_second: f64,
    /// Mean normal approach speed of grain-grain collisions, m/s.
    pub mean_grain_impact_speed: f64,
    /// Mean normal impact speed at the plates, m/s.
    pub mean_plate_impact_speed: f64,
    /// Momentum delivered to the bottom plate per unit time and area, Pa.
    pub bottom_pressure: f64,
    /// Momentum delivered to the top plate per unit time and area, Pa.
    pub top_pressure: f64,
    /// Charge delivered to the top plate, C.
    pub charge_to_top: f64,
    /// Mean current into the top plate, A.
    pub mean_current: f64,
    /// Compressibility factor `P V / (N k T)` from the collision virial
    /// (periodic boxes only).
    pub compressibility: Option<f64>,
    /// Impact-speed histogram of grain-grain collisions.
    pub grain_impact_speeds: Histogram,
    /// Impact-speed histogram of plate hits.
    pub plate_impact_speeds: Histogram,
    /// Cell exits, stale predictions, rechecks, predictions, pair tests.
    pub bookkeeping: BTreeMap<String, u64>,
}

/// What the summary needs to know besides the event stream.
#[derive(Debug, Clone, Copy)]
pub struct RunFacts {
    /// Number of grains.
    pub grains: usize,
    /// Simulated time covered, s.
    pub simulated_time: f64,
    /// Wall-clock time, s.
    pub wall_time: f64,
    /// Stopped early.
    pub interrupted: bool,
    /// Plate area `Lx Ly`, m^2.
    pub area: f64,
    /// Box volume, m^3.
    pub volume: f64,
    /// Time-averaged total kinetic energy, J, when the box is periodic.
    pub periodic_kinetic_energy: Option<f64>,
}

impl RunFacts {
    /// The facts of a completed run of `grains` grains over `simulated_time`
    /// in the cell of `scene`, with no wall time and no periodic energy.
    pub fn of_scene(scene: &Scene, grains: usize, simulated_time: f64) -> Self {
        let area = scene.cell.size[0] * scene.cell.size[1];
        RunFacts {
            grains,
            simulated_time,
            wall_time: 0.0,
            interrupted: false,
            area,
            volume: area * scene.cell.gap,
            periodic_kinetic_energy: None,
        }
    }
}

impl Statistics {
    /// The summary of a run.
    pub fn summary(&self, facts: RunFacts, counters: &Counters) -> Summary {
        let t = facts.simulated_time;
        let per_time = |x: f64| if t > 0.0 { x / t } else { 0.0 };
        let mean = |s: f64, n: u64| if n > 0 { s / n as f64 } else { 0.0 };
        let events = EventKind::ALL
            .iter()
            .map(|k| (k.name().to_string(), self.counts[k.index()]))
            .collect();
        let physical = counters.physical_events();
        let compressibility = facts.periodic_kinetic_energy.and_then(|ke| {
            // P V = N k T + virial / (3 t), with N k T = (2/3) KE.
            let nkt = 2.0 / 3.0 * ke;
            (nkt > 0.0 && t > 0.0).then(|| 1.0 + self.virial / (3.0 * t * nkt))
        });
        let bookkeeping = [
            ("cell_exits", counters.cell_exits),
            ("stale_predictions", counters.stale),
            ("rechecks", counters.rechecks),
            ("predictions", counters.predictions),
            ("pair_tests", counters.pair_tests),
            ("full_scans", counters.full_scans),
            ("plate_searches", counters.plate_searches),
            ("calendar_updates", counters.calendar_updates),
            ("calendar_pops", counters.calendar_pops),
            ("list_rebuilds", counters.list_rebuilds),
            ("zone_crossings", counters.zone_crossings),
            ("runner_ups", counters.runner_ups),
            ("field_zeros", counters.field_zeros),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
        Summary {
            grains: facts.grains,
            simulated_time: t,
            wall_time: facts.wall_time,
            interrupted: facts.interrupted,
            events,
            collisions: self.grain_impacts,
            physical_events: physical,
            events_per_second: if facts.wall_time > 0.0 {
                physical as f64 / facts.wall_time
            } else {
                0.0
            },
            dislodged: counters.dislodged,
            pressed_hops: counters.pressed_hops,
            collisions_per_grain_per_second: if facts.grains > 0 {
                per_time(2.0 * self.grain_impacts as f64) / facts.grains as f64
            } else {
                0.0
            },
            mean_grain_impact_speed: mean(self.grain_speed_sum, self.grain_impacts),
            mean_plate_impact_speed: mean(self.plate_speed_sum, self.plate_impacts),
            bottom_pressure: per_time(self.bottom_momentum) / facts.area,
            top_pressure: per_time(self.top_momentum) / facts.area,
            charge_to_top: self.charge_to_top,
            mean_current: per_time(self.charge_to_top),
            compressibility,
            grain_impact_speeds: self.grain_speeds.clone(),
            plate_impact_speeds: self.plate_speeds.clone(),
            bookkeeping,
        }
    }
}

impl Summary {
    /// A few human-readable lines (stderr).
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        s.push_str(&format!(
            "simulated {:.6} s of {} in {:.3} s wall{}\n",
            self.simulated_time,
            super::counted(self.grains as u64, "grain"),
            self.wall_time,
            if self.interrupted {
                " (interrupted)"
            } else {
                ""
            }
        ));
        // What happened, a collision of two grains once; then the rows of
        // the event stream, where it is one row per grain.
        let kinds: Vec<String> = self
            .events
            .iter()
            .map(|(k, &v)| match k.as_str() {
                "collision" => format!("{k} {}", self.collisions),
                _ => format!("{k} {v}"),
            })
            .collect();
        s.push_str(&format!(
            "events: {} physical (a collision once per pair), {:.4e} per second: {}\n",
            self.physical_events,
            self.events_per_second,
            kinds.join(", ")
        ));
        let rows: u64 = self.events.values().sum();
        s.push_str(&format!(
            "event stream: {} (one per grain and event: a collision is two rows)\n",
            super::counted(rows, "row")
        ));
        if self.collisions > 0 {
            s.push_str(&format!(
                "collisions per grain per second {:.6e}, mean impact speed {:.6e} m/s\n",
                self.collisions_per_grain_per_second, self.mean_grain_impact_speed
            ));
        }
        s.push_str(&format!(
            "plates: mean impact speed {:.6e} m/s, pressure bottom {:.6e} Pa, top {:.6e} Pa, current {:.6e} A\n",
            self.mean_plate_impact_speed, self.bottom_pressure, self.top_pressure, self.mean_current
        ));
        if self.dislodged > 0 {
            s.push_str(&format!(
                "resting grains dislodged by impacts: {}\n",
                self.dislodged
            ));
        }
        if self.pressed_hops > 0 {
            s.push_str(&format!(
                "pressed pairs hopped apart: {}\n",
                self.pressed_hops
            ));
        }
        if let Some(z) = self.compressibility {
            s.push_str(&format!("compressibility factor Z = {z:.6}\n"));
        }
        s
    }

    /// Writes the summary as JSON (`.json`) or as a two-column CSV of
    /// scalars (any other extension).
    pub fn write(&self, path: &Path) -> Result<()> {
        let io = |e: std::io::Error| Error::Io {
            path: path.to_path_buf(),
            source: e,
        };
        let is_json = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"));
        if is_json {
            let text =
                serde_json::to_string_pretty(self).map_err(|e| Error::Output(e.to_string()))?;
            std::fs::write(path, text + "\n").map_err(io)
        } else {
            let mut w = csv::Writer::from_path(path)
                .map_err(|e| Error::Output(format!("{}: {e}", path.display())))?;
            let mut rows: Vec<(String, String)> = vec![
                ("grains".into(), self.grains.to_string()),
                (
                    "simulated_time".into(),
                    format!("{:?}", self.simulated_time),
                ),
                ("wall_time".into(), format!("{:?}", self.wall_time)),
                ("interrupted".into(), self.interrupted.to_string()),
            ];
            for (k, v) in &self.events {
                rows.push((format!("events_{k}"), v.to_string()));
            }
            rows.extend([
                ("collisions".into(), self.collisions.to_string()),
                ("physical_events".into(), self.physical_events.to_string()),
                (
                    "events_per_second".into(),
                    format!("{:?}", self.events_per_second),
                ),
                ("dislodged".into(), self.dislodged.to_string()),
                ("pressed_hops".into(), self.pressed_hops.to_string()),
                (
                    "collisions_per_grain_per_second".into(),
                    format!("{:?}", self.collisions_per_grain_per_second),
                ),
                (
                    "mean_grain_impact_speed".into(),
                    format!("{:?}", self.mean_grain_impact_speed),
                ),
                (
                    "mean_plate_impact_speed".into(),
                    format!("{:?}", self.mean_plate_impact_speed),
                ),
                (
                    "bottom_pressure".into(),
                    format!("{:?}", self.bottom_pressure),
                ),
                ("top_pressure".into(), format!("{:?}", self.top_pressure)),
                ("charge_to_top".into(), format!("{:?}", self.charge_to_top)),
                ("mean_current".into(), format!("{:?}", self.mean_current)),
                (
                    "compressibility".into(),
                    self.compressibility
                        .map(|z| format!("{z:?}"))
                        .unwrap_or_default(),
                ),
            ]);
            for (k, v) in &self.bookkeeping {
                rows.push((k.clone(), v.to_string()));
            }
            w.write_record(["quantity", "value"])
                .map_err(|e| Error::Output(e.to_string()))?;
            for (k, v) in rows {
                w.write_record([k, v])
                    .map_err(|e| Error::Output(e.to_string()))?;
            }
            w.flush().map_err(io)
        }
    }
}
