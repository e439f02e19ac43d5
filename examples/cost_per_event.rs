//! Operations and wall time per event for elastic hard spheres in a
//! periodic box: the data behind the choice of the next speed-up.
//!
//! `cargo run --release --example cost_per_event -- N ETA [EVENTS]` builds
//! `N` spheres at packing fraction `ETA`, melts the lattice (20 collisions
//! per grain, at most 2 million events), then runs `EVENTS` (default
//! 200 000) events and prints the engine's counters per event, the wall
//! time per event and the memory per grain. Under
//! `valgrind --tool=callgrind` it gives instruction counts per stage.

use edgran::perf::{advance, hard_sphere_box, CostPerEvent};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: cost_per_event N ETA [EVENTS]";
    let n: usize = args.first().ok_or(usage)?.parse()?;
    let eta: f64 = args.get(1).ok_or(usage)?.parse()?;
    let events: u64 = args.get(2).map_or(Ok(200_000), |s| s.parse())?;
    let mut sim = hard_sphere_box(n, eta)?;
    advance(&mut sim, (10 * n as u64).min(2_000_000))?;
    let before = *sim.counters();
    let start = Instant::now();
    advance(&mut sim, events)?;
    let wall = start.elapsed().as_secs_f64();
    let cost = CostPerEvent::between(&before, sim.counters());
    println!("N = {n}, eta = {eta}, {} events", cost.events);
    println!("{cost:#?}");
    println!("wall: {:.1} ns/event ({:.0} events/s)", wall / cost.events as f64 * 1e9, cost.events as f64 / wall);
    println!("memory: {:.1} bytes/grain", sim.bytes_per_grain());
    Ok(())
}
