//! The benchmark systems and the per-event cost report.
//!
//! Owns the scenes the speed benches run (elastic hard spheres in a
//! periodic box at a given number and packing fraction), advancing a
//! simulation by a number of physical events, and turning the engine's
//! [`Counters`] into operations per event. It runs the engine only through
//! its public interface and changes nothing in it.

use crate::engine::calendar::CalendarKind;
use crate::engine::{Counters, Simulation};
use crate::error::Result;
use crate::model::events::EventHandler;
use std::f64::consts::PI;
use std::path::Path;
use std::time::Duration;

/// Radius of the benchmark hard spheres, m (the scale drops out).
const RADIUS: f64 = 0.5e-3;

/// The simulated time a benchmark's scene is given, s: longer than any
/// bench runs, and short enough that the clock resolves a 40 Hz field's
/// phase over all of it (a scene asking for `run.duration = 1e9` at 40 Hz
/// is refused, `scene/resolution.rs`).
pub const OPEN_ENDED_DURATION: f64 = 1e4;

/// The scene file `path` with `overrides` (`section.key=value`), set to
/// run for [`OPEN_ENDED_DURATION`], built: the benches' and profiles'
/// scenes, which they advance event by event.
pub fn open_ended(path: &Path, overrides: &[String]) -> Result<Simulation> {
    let mut all = vec![format!("run.duration={OPEN_ENDED_DURATION:?}")];
    all.extend(overrides.iter().cloned());
    Simulation::new(&crate::scene::load(path, &all)?)
}

/// `N` elastic hard spheres (radius 0.5 mm, unit speed spread, no gravity)
/// in a cubic periodic box sized for packing fraction `eta`, started on an
/// FCC lattice with random velocities (seed 1).
pub fn hard_sphere_box(n: usize, eta: f64) -> Result<Simulation> {
    hard_sphere_box_with_calendar(n, eta, CalendarKind::default())
}

/// [`hard_sphere_box`] with the given event calendar.
pub fn hard_sphere_box_with_calendar(
    n: usize,
    eta: f64,
    calendar: CalendarKind,
) -> Result<Simulation> {
    let a = RADIUS;
    let side = (n as f64 * 4.0 / 3.0 * PI * a * a * a / eta).cbrt();
    let text = format!(
        "[cell]\ngap = {side:?}\nsize = [{side:?}, {side:?}]\nwalls = \"periodic\"\n\
         [physics]\ngravity = 0.0\n\
         [grains]\ncount = {n}\nradius = {a:?}\ndensity = 1000.0\ninit = \"lattice\"\nspeed = 1.0\n\
         [run]\nduration = 1e9\nseed = 1\n"
    );
    let mut scene = crate::scene::from_toml_str(&text, "hard-sphere bench", Path::new("."), &[])?;
    scene.numerics.calendar = calendar;
    Simulation::new(&scene)
}

/// Lattice-melting events before a measurement: 20 collisions per grain,
/// at most 2 million events (10^6 grains are then measured on a fluid
/// that has not fully forgotten its lattice).
pub fn melting_events(n: usize) -> u64 {
    (10 * n as u64).min(2_000_000)
}

/// Runs `events` physical events (collisions once per pair, plate events),
/// feeding them to `output`; false when the run ended first.
pub fn advance(sim: &mut Simulation, events: u64, output: &mut dyn EventHandler) -> Result<bool> {
    let target = sim.counters().physical_events() + events;
    while sim.counters().physical_events() < target {
        if !sim.step(output)? {
            return Ok(false);
        }
    }
    Ok(true)
}

/// The engine's operations per physical event between two counter readings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostPerEvent {
    /// Physical events in the interval.
    pub events: u64,
    /// Pair tests (a pair's contact time asked for).
    pub pair_tests: f64,
    /// Grain predictions (full or partial neighbour scans).
    pub predictions: f64,
    /// Predictions that scanned the whole 3x3x3 block of cells.
    pub full_scans: f64,
    /// Cell exits processed.
    pub cell_exits: f64,
    /// Stale collisions popped and re-predicted.
    pub stale: f64,
    /// Horizon rechecks.
    pub rechecks: f64,
    /// Stale collisions answered by the runner-up of the last scan (no
    /// new scan).
    pub runner_ups: f64,
    /// Plate-hit searches (root finder) made.
    pub plate_searches: f64,
    /// Calendar entries set or replaced.
    pub calendar_updates: f64,
    /// Calendar pops (entries processed by the event loop).
    pub calendar_pops: f64,
    /// Neighbour lists rebuilt.
    pub list_rebuilds: f64,
}

impl CostPerEvent {
    /// Operations per event from `before` to `after`.
    pub fn between(before: &Counters, after: &Counters) -> Self {
        let events = after.physical_events() - before.physical_events();
        let per = |a: u64, b: u64| (a - b) as f64 / events.max(1) as f64;
        CostPerEvent {
            events,
            pair_tests: per(after.pair_tests, before.pair_tests),
            predictions: per(after.predictions, before.predictions),
            full_scans: per(after.full_scans, before.full_scans),
            cell_exits: per(after.cell_exits, before.cell_exits),
            stale: per(after.stale, before.stale),
            rechecks: per(after.rechecks, before.rechecks),
            runner_ups: per(after.runner_ups, before.runner_ups),
            plate_searches: per(after.plate_searches, before.plate_searches),
            calendar_updates: per(after.calendar_updates, before.calendar_updates),
            calendar_pops: per(after.calendar_pops, before.calendar_pops),
            list_rebuilds: per(after.list_rebuilds, before.list_rebuilds),
        }
    }
}

/// CPU time used by the calling thread so far (`CLOCK_THREAD_CPUTIME_ID`).
/// The benches measure this rather than wall time: on a machine shared
/// with other jobs the wall time counts their turns too, the thread's CPU
/// time much less so (caches and memory bandwidth are still shared).
pub fn thread_cpu_time() -> Duration {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; the clock id is a
    // constant that Linux has supported since 2.6.12.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID) failed");
    Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
}
