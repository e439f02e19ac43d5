//! Events per second with many grains: elastic hard spheres in a periodic
//! box (N = 4000 and 32000, packing fractions 0.26 and 0.45) and the
//! letter's cell with 10^4 copper grains in the gas phase (E0 = 3 E1,
//! 40 Hz).
//!
//! Run: `cargo bench --bench many_grains`. Each measurement runs a fixed
//! number of physical events (collisions counted once per pair, plate
//! events) on an equilibrated system; criterion reports events per second.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use edgran::engine::Simulation;
use edgran::events::NoOutput;
use std::f64::consts::PI;
use std::path::Path;
use std::time::{Duration, Instant};

/// Events per measured iteration.
const EVENTS: u64 = 200_000;

fn hard_spheres(n: usize, eta: f64) -> Simulation {
    let a = 0.5e-3;
    let side = (n as f64 * 4.0 / 3.0 * PI * a * a * a / eta).cbrt();
    let text = format!(
        "[cell]\ngap = {side:?}\nsize = [{side:?}, {side:?}]\nwalls = \"periodic\"\n\
         [physics]\ngravity = 0.0\n\
         [grains]\ncount = {n}\nradius = {a:?}\ndensity = 1000.0\ninit = \"lattice\"\nspeed = 1.0\n\
         [run]\nduration = 1e9\nseed = 1\n"
    );
    let scene = edgran::scene::from_toml_str(&text, "bench", Path::new("."), &[]).expect("scene");
    let mut sim = Simulation::new(&scene).expect("builds");
    // Melt the lattice: 20 collisions per grain.
    advance(&mut sim, 10 * n as u64);
    sim
}

fn letter_gas(n: usize) -> Simulation {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/aranson2000-fig5.toml");
    let overrides = [
        format!("grains.count={n}"),
        "field.amplitude=6.1707e5".to_string(),
        "screening.enabled=false".to_string(),
        "run.duration=1e9".to_string(),
    ];
    let scene = edgran::scene::load(&path, &overrides).expect("scene");
    let mut sim = Simulation::new(&scene).expect("builds");
    advance(&mut sim, 20 * n as u64);
    sim
}

/// Runs `events` physical events.
fn advance(sim: &mut Simulation, events: u64) {
    let target = sim.counters().physical_events() + events;
    while sim.counters().physical_events() < target {
        if !sim.step(&mut NoOutput).expect("step") {
            break;
        }
    }
}

fn bench(c: &mut Criterion, name: &str, mut sim: Simulation) {
    let mut group = c.benchmark_group("many_grains");
    group.throughput(Throughput::Elements(EVENTS));
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(10));
    group.bench_function(name, |b| {
        b.iter_custom(|iters| {
            let start = Instant::now();
            for _ in 0..iters {
                advance(&mut sim, EVENTS);
            }
            start.elapsed()
        })
    });
    group.finish();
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
