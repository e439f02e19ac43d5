//! Plate events per second for the letter's cell with one copper grain
//! (data/scenes/letter-single-grain.toml: 40 Hz, E0 = 1.5 E1).
//!
//! Run: `cargo bench --bench single_grain`. Criterion reports the
//! throughput in plate events (elements) per second.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use edgran::engine::{Simulation, Unmonitored};
use edgran::model::events::NoOutput;
use std::path::Path;

fn bench_single_grain(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/letter-single-grain.toml");
    // 200 s of simulated time: about 54 000 plate events.
    let scene = edgran::scene::load(&path, &["run.duration=200.0".to_string()])
        .expect("shipped scene loads");
    let events = {
        let mut sim = Simulation::new(&scene).expect("scene builds");
        sim.run(&mut NoOutput, &mut Unmonitored).expect("run");
        sim.counters().physical_events()
    };
    let mut group = c.benchmark_group("single_grain");
    group.throughput(Throughput::Elements(events));
    group.sample_size(20);
    group.bench_function("letter_cell_40Hz_1.5E1", |b| {
        b.iter_batched(
            || Simulation::new(&scene).expect("scene builds"),
            |mut sim| {
                sim.run(&mut NoOutput, &mut Unmonitored).expect("run");
                sim.counters().physical_events()
            },
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

criterion_group!(benches, bench_single_grain);
criterion_main!(benches);
