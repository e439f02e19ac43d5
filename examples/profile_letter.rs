//! Operations and CPU time per event of a scene after a warm-up: the data
//! behind the stage breakdown of the letter's workloads
//! (docs/performance.md, "The letter's workloads").
//!
//! `cargo run --release --example profile_letter -- SCENE WARM_UP EVENTS
//! [KEY=VALUE ...]` loads `SCENE` (with the overrides), runs it to the
//! simulated time `WARM_UP` (s), then `EVENTS` physical events, and prints
//! the engine's counters per event and the thread CPU time per event.
//! Under `valgrind --tool=callgrind --collect-atstart=no
//! --toggle-collect='*measured_run*'` it counts the measured events alone.

use edgran::engine::Simulation;
use edgran::experiments::perf::{advance, open_ended, thread_cpu_time, CostPerEvent};
use edgran::model::events::NoOutput;
use std::path::Path;

/// The measured events, in a function of their own so that callgrind's
/// `--toggle-collect=*measured_run*` counts them alone.
#[inline(never)]
fn measured_run(sim: &mut Simulation, events: u64) -> edgran::error::Result<bool> {
    advance(sim, events, &mut NoOutput)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: profile_letter SCENE WARM_UP EVENTS [KEY=VALUE ...]";
    let path = args.first().ok_or(usage)?;
    let warm_up: f64 = args.get(1).ok_or(usage)?.parse()?;
    let events: u64 = args.get(2).ok_or(usage)?.parse()?;
    let overrides: Vec<String> = args.iter().skip(3).cloned().collect();
    let mut sim = open_ended(Path::new(path), &overrides)?;
    while sim.time() < warm_up {
        advance(&mut sim, 1000, &mut NoOutput)?;
    }
    let (before, t_start) = (*sim.counters(), sim.time());
    let cpu_start = thread_cpu_time();
    measured_run(&mut sim, events)?;
    let cpu = (thread_cpu_time() - cpu_start).as_secs_f64();
    let cost = CostPerEvent::between(&before, sim.counters());
    println!(
        "{path} from t = {t_start:.4} s: {} events in {:.4} simulated s",
        cost.events,
        sim.time() - t_start
    );
    println!("{cost:#?}");
    println!(
        "cpu: {:.1} ns/event ({:.0} events/s, {:.4} simulated s per CPU s)",
        cpu / cost.events as f64 * 1e9,
        cost.events as f64 / cpu,
        (sim.time() - t_start) / cpu
    );
    Ok(())
}
