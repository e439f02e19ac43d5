//! Per-stage counters of a run (rapier's counters), the run monitor and
//! why a run ended.
//!
//! Owns these plain records; the loop and the predictions count, nothing
//! here acts on a run.

/// Per-stage counters of a run (rapier's counters).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Counters {
    /// Stream events by kind (collisions counted once per pair), indexed by
    /// [`EventKind::index`](crate::model::events::EventKind::index).
    pub events: [u64; 5],
    /// Cell exits processed.
    pub cell_exits: u64,
    /// Stale collision predictions discarded.
    pub stale: u64,
    /// Horizon rechecks.
    pub rechecks: u64,
    /// Grain predictions made.
    pub predictions: u64,
    /// Pair searches made.
    pub pair_tests: u64,
    /// Predictions that scanned all 27 neighbouring cells (the rest
    /// scanned only the layer a cell exit brought into reach).
    pub full_scans: u64,
    /// Plate-hit searches made (the rest were answered from the cache).
    pub plate_searches: u64,
    /// Calendar entries set or replaced.
    pub calendar_updates: u64,
    /// Calendar entries processed by the event loop.
    pub calendar_pops: u64,
    /// Neighbour lists rebuilt (skin-sphere exits).
    pub list_rebuilds: u64,
    /// Resting grains dislodged by impacts (`contact.dislodge`).
    pub dislodged: u64,
    /// Image-force zone crossings (`image_force`; bookkeeping).
    pub zone_crossings: u64,
    /// Stale collisions followed by the runner-up of the grain's last
    /// scan instead of a new scan (hard-sphere gas with lists).
    pub runner_ups: u64,
    /// Zeros of the field at which the resting grains drew new threshold
    /// offsets (`screening.threshold_scatter`; system events).
    pub field_zeros: u64,
    /// Pairs pressed together after a collision that hopped apart (a Zeno
    /// stall cut off; without `contact.min_separation_speed`).
    pub pressed_hops: u64,
}

impl Counters {
    /// All stream events (collisions once per pair).
    pub fn physical_events(&self) -> u64 {
        self.events.iter().sum()
    }
}

/// Consulted during a run: progress display and interruption.
pub trait RunMonitor {
    /// Called every few thousand events; returning false stops the run.
    fn tick(&mut self, time: f64, counters: &Counters) -> bool;
}

/// A monitor that never stops a run.
#[derive(Debug, Default, Clone, Copy)]
pub struct Unmonitored;

impl RunMonitor for Unmonitored {
    fn tick(&mut self, _time: f64, _counters: &Counters) -> bool {
        true
    }
}

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunEnd {
    /// The duration was reached (or nothing was left to happen).
    Completed,
    /// The monitor asked to stop (Ctrl-C).
    Interrupted,
}
