//! Curved pair searches that look past the next cell exit
//! (`numerics.scan_ahead`, on by default) change when a pair's contact
//! time is computed, not which contacts there are: a collision found at
//! an earlier instant and kept across cell exits has the time of the
//! same contact computed from another anchor, equal to round-off. So the
//! event streams with and without it agree event for event, to
//! round-off, until the chaos of the gas (each collision multiplies a
//! difference of positions) has grown that round-off to a different
//! sequence; and from then on the statistics of the gas agree within
//! their scatter from seed to seed. Both are checked here on the dense
//! AC gas of the speed benchmarks, scaled down to 2000 grains in the same
//! planar density; the audit scenes (`tests/audit_runs.rs`) check the
//! default for overlaps and missed contacts.

mod common;

use common::Events;
use edgran::engine::{Simulation, Unmonitored};
use edgran::experiments::perf::advance;
use edgran::model::events::{EventKind, EventRecord, NoOutput};
use edgran::output::{RunFacts, Statistics};
use std::path::Path;

/// The letter's dense AC gas (copper grains at 3 E1, 40 Hz) with 2000
/// grains in 3.13 mm x 3.13 mm, the planar density of
/// `benches/scenes/letter-gas.toml`.
fn gas(ahead: bool, seed: u64, duration: f64) -> Vec<String> {
    vec![
        "grains.count=2000".into(),
        "cell.size=[3.13e-3, 3.13e-3]".into(),
        format!("run.seed={seed}"),
        format!("run.duration={duration}"),
        format!("numerics.scan_ahead={ahead}"),
    ]
}

fn scene(overrides: &[String]) -> edgran::scene::Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/scenes/letter-gas.toml");
    edgran::scene::load(&path, overrides).expect("scene")
}

/// Each grain's events in a run (a collision in both grains' lists), and
/// the run's full scans of 27 cells.
fn events(overrides: &[String]) -> (Vec<Vec<EventRecord>>, u64) {
    let mut sim = Simulation::new(&scene(overrides)).expect("builds");
    let mut events = Events::default();
    sim.run(&mut events, &mut Unmonitored).expect("runs");
    let mut per_grain = vec![Vec::new(); sim.grains().len()];
    for e in events.0 {
        per_grain[e.grain].push(e);
    }
    (per_grain, sim.counters().full_scans)
}

/// The same event: kind, grains, and time, position and velocity to
/// round-off grown by at most a factor 10^4.
fn same_event(a: &EventRecord, b: &EventRecord) -> bool {
    let close = |x: f64, y: f64, scale: f64| (x - y).abs() <= 1e-9 * scale;
    a.kind == b.kind
        && a.partner == b.partner
        && close(a.time, b.time, a.time.abs())
        && (0..3).all(|k| close(a.position[k], b.position[k], 1.5e-3))
        && (0..3).all(|k| close(a.velocity[k], b.velocity[k], 1.0))
}

#[test]
fn the_events_agree_to_round_off_until_chaos_separates_them() {
    // Smooth plates, so that the run draws no random numbers (a draw
    // given to another grain would part the streams at once), and a gas
    // from the start.
    let smooth = |ahead: bool| {
        let mut overrides = gas(ahead, 1, 0.02);
        overrides.extend([
            "contact.plate_roughness=0".to_string(),
            "grains.init=\"gas\"".to_string(),
            "grains.speed=0.2".to_string(),
        ]);
        overrides
    };
    let (ahead, scans_ahead) = events(&smooth(true));
    let (before, scans_before) = events(&smooth(false));
    let rows: usize = ahead.iter().map(Vec::len).sum();
    assert!(rows > 10_000, "only {rows} rows");
    // The searches that look ahead let predictions after a cell exit
    // scan only the entered layer of cells.
    assert!(
        scans_ahead * 2 < scans_before,
        "full scans: {scans_ahead} ahead, {scans_before} without"
    );
    // Grain by grain (simultaneous events of different grains may come
    // in another order): the events that agree before the first that
    // does not, and that first one.
    let mut agreeing = 0;
    let mut first_difference: Option<(&EventRecord, &EventRecord)> = None;
    for (a, b) in ahead.iter().zip(&before) {
        let k = a
            .iter()
            .zip(b)
            .take_while(|(a, b)| same_event(a, b))
            .count();
        agreeing += a[..k]
            .iter()
            .filter(|e| e.kind == EventKind::Collision)
            .count();
        if let (Some(x), Some(y)) = (a.get(k), b.get(k)) {
            if first_difference.is_none_or(|(f, _)| x.time < f.time) {
                first_difference = Some((x, y));
            }
        }
    }
    // Round-off of a contact time computed from another instant is
    // amplified by the conditioning of the contact (a glancing one) and
    // then by every collision after it: thousands of collisions agree to
    // 1e-9 before chaos has grown the differences past that, and the
    // first event that does not is still the same event, its time equal
    // to 1e-9 (a contact missed or invented would show as another event).
    if let Some((a, b)) = first_difference {
        assert!(
            a.kind == b.kind && a.partner == b.partner && (a.time - b.time).abs() <= 1e-9 * a.time,
            "the first difference: {a:?} against {b:?}"
        );
    }
    eprintln!("{agreeing} collision rows agree; full scans {scans_ahead} against {scans_before}");
    assert!(
        agreeing > 2_000,
        "{agreeing} collision rows agree of {rows} rows"
    );
}

/// Collisions per grain per second, plate hits per grain per second and
/// the mean speed of the collisions, from 0.05 s to 0.15 s of a run.
fn gas_statistics(ahead: bool, seed: u64) -> [f64; 3] {
    let scene = scene(&gas(ahead, seed, 0.15));
    let mut sim = Simulation::new(&scene).expect("builds");
    while sim.time() < 0.05 {
        advance(&mut sim, 100, &mut NoOutput).expect("warms up");
    }
    let t0 = sim.time();
    let mut stats = Statistics::default();
    sim.run(&mut stats, &mut Unmonitored).expect("runs");
    let (n, t) = (2000, sim.time() - t0);
    let summary = stats.summary(RunFacts::of_scene(&scene, n, t), sim.counters());
    let plate_hits = (summary.events["bottom"] + summary.events["top"]) as f64;
    [
        summary.collisions_per_grain_per_second,
        plate_hits / (n as f64 * t),
        summary.mean_grain_impact_speed,
    ]
}

#[test]
fn the_statistics_of_the_gas_agree_within_their_scatter() {
    let seeds = [1, 2, 3, 4];
    let runs = |ahead: bool| -> Vec<[f64; 3]> {
        seeds.iter().map(|&s| gas_statistics(ahead, s)).collect()
    };
    let (ahead, before) = (runs(true), runs(false));
    for (k, name) in ["collision rate", "plate-hit rate", "collision speed"]
        .iter()
        .enumerate()
    {
        let mean = |runs: &[[f64; 3]]| runs.iter().map(|r| r[k]).sum::<f64>() / runs.len() as f64;
        let variance = |runs: &[[f64; 3]], m: f64| {
            runs.iter().map(|r| (r[k] - m).powi(2)).sum::<f64>() / (runs.len() - 1) as f64
        };
        let (ma, mb) = (mean(&ahead), mean(&before));
        // Standard error of the difference of the two means over the
        // seeds, with a floor of 0.5% of the mean (seeds of one scene
        // that scatter less than that still differ by their sampling).
        let n = seeds.len() as f64;
        let error = ((variance(&ahead, ma) + variance(&before, mb)) / n)
            .sqrt()
            .max(5e-3 * mb);
        eprintln!("{name}: {ma:.5e} ahead, {mb:.5e} without, error {error:.2e}");
        assert!(
            (ma - mb).abs() <= 3.0 * error,
            "{name}: {ma} ahead, {mb} without (error {error})"
        );
        assert!(mb > 0.0, "{name}: {mb}");
    }
}
