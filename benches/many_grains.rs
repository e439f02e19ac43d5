//! Events per second with many grains: elastic hard spheres in a periodic
//! box (N = 4000 and 32000, packing fractions 0.26 and 0.45) and the
//! letter's cell with 10^4 copper grains in the gas phase (E0 = 3 E1,
//! 40 Hz).
//!
//! Run: `cargo bench --bench many_grains`. Each measurement runs a fixed
//! number of physical events (collisions counted once per pair, plate
//! events) on an equilibrated system; criterion reports events per second
//! of the benchmark thread's CPU time ([`edgran::experiments::perf::thread_cpu_time`]).

mod common;

use common::bench_events;
use criterion::{criterion_group, criterion_main, Criterion};
use edgran::engine::Simulation;
use edgran::experiments::perf::{advance, hard_sphere_box, open_ended};
use edgran::model::events::NoOutput;
use std::path::Path;

/// Events per measured iteration.
const EVENTS: u64 = 200_000;

fn hard_spheres(n: usize, eta: f64) -> Simulation {
    let mut sim = hard_sphere_box(n, eta).expect("builds");
    // Melt the lattice: 20 collisions per grain.
    advance(&mut sim, 10 * n as u64, &mut NoOutput).expect("melts");
    sim
}

fn letter_gas(n: usize) -> Simulation {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/aranson2000-fig5-first-model.toml");
    let overrides = [
        format!("grains.count={n}"),
        "field.amplitude=6.1707e5".to_string(),
        "screening.enabled=false".to_string(),
    ];
    let mut sim = open_ended(&path, &overrides).expect("builds");
    advance(&mut sim, 20 * n as u64, &mut NoOutput).expect("melts");
    sim
}

fn bench(c: &mut Criterion, name: &str, mut sim: Simulation) {
    bench_events(c, "many_grains", name, EVENTS, || {
        advance(&mut sim, EVENTS, &mut NoOutput).expect("runs");
    });
}

fn many_grains(c: &mut Criterion) {
    bench(c, "hard_spheres_N4000_eta0.26", hard_spheres(4000, 0.26));
    bench(c, "hard_spheres_N4000_eta0.45", hard_spheres(4000, 0.45));
    bench(c, "hard_spheres_N32000_eta0.26", hard_spheres(32000, 0.26));
    bench(c, "hard_spheres_N32000_eta0.45", hard_spheres(32000, 0.45));
    bench(c, "letter_cell_N10000_3E1_40Hz", letter_gas(10000));
}

criterion_group!(benches, many_grains);
criterion_main!(benches);
