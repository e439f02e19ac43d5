//! The letter's workloads (Aranson et al. 2000): events per second and
//! simulated seconds per CPU second.
//!
//! - `letter_condensed`: clusters in a gas. The 3000-grain cell of
//!   `aranson2000-fig5-nucleation.toml` at 1200 s (2740 grains resting in
//!   clusters), at 1.08 E1, with the range-8 dipole kernel, threshold
//!   scatter and image-force zones (`benches/scenes/letter-condensed.toml`).
//! - `letter_gas`: the dense AC gas. 10^4 copper grains in the letter's
//!   cell at 3 E1, 40 Hz, screening off (`benches/scenes/letter-gas.toml`),
//!   after every grain has lifted.
//!
//! Run: `cargo bench --bench letter`. Each measured iteration runs a fixed
//! number of physical events (collisions once per pair); criterion reports
//! events per second of the benchmark thread's CPU time, and the bench
//! prints the simulated seconds per CPU second over all its iterations.

mod common;

use common::bench_events;
use criterion::{criterion_group, criterion_main, Criterion};
use edgran::engine::Simulation;
use edgran::experiments::perf::{advance, open_ended, thread_cpu_time};
use edgran::model::events::NoOutput;
use std::path::Path;
use std::time::Duration;

/// A simulation of the shipped bench scene `name`, run for `warm_up`
/// simulated seconds first.
fn scene(name: &str, warm_up: f64) -> Simulation {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("benches/scenes")
        .join(name);
    let mut sim = open_ended(&path, &[]).expect("builds");
    while sim.time() < warm_up {
        advance(&mut sim, 1000, &mut NoOutput).expect("warms up");
    }
    sim
}

/// Benchmarks `events` events per iteration of `sim` as `name`, then
/// prints its simulated seconds per CPU second.
fn bench(c: &mut Criterion, name: &str, mut sim: Simulation, events: u64) {
    let (t_start, mut cpu) = (sim.time(), Duration::ZERO);
    bench_events(c, "letter", name, events, || {
        let start = thread_cpu_time();
        advance(&mut sim, events, &mut NoOutput).expect("runs");
        cpu += thread_cpu_time() - start;
    });
    let simulated = sim.time() - t_start;
    println!(
        "letter/{name}: {:.4} simulated s per CPU s ({simulated:.3} s simulated in {:.2} s)",
        simulated / cpu.as_secs_f64(),
        cpu.as_secs_f64()
    );
}

fn letter(c: &mut Criterion) {
    // Two half-periods of the field: the chattering edge grains and the
    // gas have settled into their rhythm.
    bench(
        c,
        "letter_condensed",
        scene("letter-condensed.toml", 0.025),
        20_000,
    );
    // Every grain has lifted at the first half-period and flies.
    bench(c, "letter_gas", scene("letter-gas.toml", 0.1), 20_000);
}

criterion_group!(benches, letter);
criterion_main!(benches);
