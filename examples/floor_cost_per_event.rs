//! Operations and CPU time per collision of the speed floor
//! (`benches/floor`): the minimal hard-sphere loop that
//! `benches/hard_sphere_floor.rs` measures, for callgrind.
//!
//! `cargo run --release --example floor_cost_per_event -- N ETA [EVENTS] [SKIN] [--prefetch]`
//! starts from edgran's bench box, melts it
//! ([`edgran::experiments::perf::melting_events`]), runs `EVENTS` collisions (default
//! 200 000) with list skin `SKIN` sigma (default [`floor::skin_for`]) and prints
//! the operations and CPU time per collision; with `--prefetch` a
//! collision first prefetches its particles' neighbours
//! ([`floor::Floor::set_prefetch`]). Under
//! `valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*measured_run*'`
//! it counts the instructions of the measured collisions alone, as
//! `cost_per_event` does for the engine.

#[path = "../benches/floor/mod.rs"]
#[allow(dead_code)]
mod floor;

use edgran::experiments::perf::{melting_events, thread_cpu_time};
use floor::Floor;

/// The measured collisions, in a function of their own for callgrind.
#[inline(never)]
fn measured_run(sim: &mut Floor, events: u64) {
    sim.run(events);
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let prefetch = args.iter().any(|a| a == "--prefetch");
    args.retain(|a| a != "--prefetch");
    let usage = "usage: floor_cost_per_event N ETA [EVENTS] [SKIN] [--prefetch]";
    let n: usize = args.first().ok_or(usage)?.parse()?;
    let eta: f64 = args.get(1).ok_or(usage)?.parse()?;
    let events: u64 = args.get(2).map_or(Ok(200_000), |s| s.parse())?;
    let skin: f64 = args
        .get(3)
        .map_or(Ok(floor::skin_for(eta)), |s| s.parse())?;
    let mut sim = Floor::from_engine(n, eta, skin);
    sim.set_prefetch(prefetch);
    sim.run(melting_events(n));
    let before = sim.counters();
    let start = thread_cpu_time();
    measured_run(&mut sim, events);
    let cpu = (thread_cpu_time() - start).as_secs_f64();
    let after = sim.counters();
    let per = |a: u64, b: u64| (a - b) as f64 / events as f64;
    println!(
        "floor: N = {n}, eta = {eta}, skin = {skin} sigma, {events} collisions, prefetch: {prefetch}"
    );
    println!(
        "per collision: {:.2} pair tests, {:.3} predictions, {:.4} stale, {:.4} list rebuilds",
        per(after.pair_tests, before.pair_tests),
        per(after.predictions, before.predictions),
        per(after.stale, before.stale),
        per(after.rebuilds, before.rebuilds),
    );
    println!(
        "cpu: {:.1} ns/collision ({:.0} collisions/s)",
        cpu / events as f64 * 1e9,
        events as f64 / cpu
    );
    Ok(())
}
