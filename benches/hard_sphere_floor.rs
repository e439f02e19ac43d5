//! The speed floor for hard spheres (issue 3 point 8): events per second
//! of a minimal, exact event-driven loop for identical elastic hard
//! spheres in a periodic box ([`floor`]: no plates, fields or charges, none
//! of edgran's engine), on the start of `many_grains`'s hard-sphere boxes
//! (N = 4000, eta = 0.45 and 0.26, FCC lattice, seed 1, melted for
//! [`edgran::experiments::perf::melting_events`] collisions).
//!
//! It answers how fast the leanest correct loop runs on this machine, so
//! that edgran's `many_grains` numbers can be read against the host: run
//! both side by side (`cargo bench --bench hard_sphere_floor` and
//! `cargo bench --bench many_grains`). Each measurement runs a fixed
//! number of collisions; criterion reports collisions per second of the
//! benchmark thread's CPU time ([`edgran::experiments::perf::thread_cpu_time`]), the
//! same measure as `many_grains`. Before measuring, the set-up checks on a
//! copy that the floor is a real simulation (energy, overlaps, Enskog's
//! collision rate; also `tests/hard_sphere_floor.rs`) and prints its
//! operations per collision.
//!
//! The groups `floor_scaling_eta0.45` and `floor_scaling_eta0.26` run the
//! floor on the systems of `benches/scaling.rs` (N = 10^3 to 10^6, the same
//! start and melt, 20 000 collisions per iteration), so that its growth
//! with N can be read against the engine's (`cargo bench --bench scaling`).
//! Only N up to 4000 is checked (the overlap check is brute force).

mod common;
mod floor;

use common::bench_events;
use criterion::{criterion_group, criterion_main, Criterion};
use edgran::experiments::perf::melting_events;
use floor::{check, skin_for, Floor};

/// Collisions per measured iteration (as `many_grains`).
const EVENTS: u64 = 200_000;

/// Collisions per measured iteration of the scaling groups (as
/// `benches/scaling.rs`).
const SCALING_EVENTS: u64 = 20_000;

/// Grain counts of the scaling groups (as `benches/scaling.rs`).
const COUNTS: [usize; 4] = [1_000, 10_000, 100_000, 1_000_000];

/// Largest N whose floor is checked against physics before it is timed
/// (the overlap check is `O(N^2)`).
const CHECKED_UP_TO: usize = 4000;

/// The melted floor at `n`, `eta`, with its operations per collision over
/// `events` collisions printed; checked on a copy first up to
/// [`CHECKED_UP_TO`] particles.
fn melted(n: usize, eta: f64, events: u64) -> Floor {
    let skin = skin_for(eta);
    let mut sim = Floor::from_engine(n, eta, skin);
    if n <= CHECKED_UP_TO {
        let c = check(
            &mut Floor::from_engine(n, eta, skin),
            50 * n as u64,
            50 * n as u64,
        );
        assert!(
            c.energy_drift < 1e-10 && c.min_distance > 1.0 - 1e-9,
            "not exact: {c:?}"
        );
        assert!(
            (c.frequency / c.enskog - 1.0).abs() < 0.02,
            "off Enskog: {c:?}"
        );
        eprintln!(
            "floor N = {n}, eta = {eta}: rate {:.4} x Enskog",
            c.frequency / c.enskog
        );
    }
    sim.run(melting_events(n));
    let before = sim.counters();
    sim.run(events);
    let after = sim.counters();
    let per = |a: u64, b: u64| (a - b) as f64 / events as f64;
    eprintln!(
        "floor N = {n}, eta = {eta}, skin = {skin} sigma: {:.1} pair tests, {:.2} predictions, \
         {:.3} stale, {:.3} list rebuilds per collision",
        per(after.pair_tests, before.pair_tests),
        per(after.predictions, before.predictions),
        per(after.stale, before.stale),
        per(after.rebuilds, before.rebuilds),
    );
    sim
}

fn bench(c: &mut Criterion, group: &str, name: &str, events: u64, mut sim: Floor) {
    bench_events(c, group, name, events, || sim.run(events));
}

fn hard_sphere_floor(c: &mut Criterion) {
    for eta in [0.45, 0.26] {
        let name = format!("N4000_eta{eta}");
        bench(
            c,
            "hard_sphere_floor",
            &name,
            EVENTS,
            melted(4000, eta, EVENTS),
        );
    }
    for eta in [0.45, 0.26] {
        let group = format!("floor_scaling_eta{eta}");
        for n in COUNTS {
            let sim = melted(n, eta, SCALING_EVENTS);
            bench(c, &group, &n.to_string(), SCALING_EVENTS, sim);
        }
    }
}

criterion_group!(benches, hard_sphere_floor);
criterion_main!(benches);
