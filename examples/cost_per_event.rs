//! Operations, wall and CPU time per event for elastic hard spheres in a
//! periodic box: the data behind the choice of the next speed-up.
//!
//! `cargo run --release --example cost_per_event -- N ETA [EVENTS] [--csv]`
//! builds `N` spheres at packing fraction `ETA`, melts the lattice
//! ([`edgran::experiments::perf::melting_events`]), then runs `EVENTS` (default 200 000)
//! events and prints the engine's counters per event, the wall and thread
//! CPU time per event and the memory per grain. With `--csv` the events are written as
//! the event CSV to a sink (the cost of output); `--calendar KIND` picks
//! the event calendar (`numerics.calendar`: `heap`, `reference`,
//! `calendar-queue`, `tournament`). Under
//! `valgrind --tool=callgrind --toggle-collect='*measured_run*'` it gives
//! instruction counts per stage of the measured events alone.

use edgran::engine::calendar::CalendarKind;
use edgran::experiments::perf::{
    advance, hard_sphere_box_with_calendar, melting_events, thread_cpu_time, CostPerEvent,
};
use edgran::model::events::{EventHandler, NoOutput};
use edgran::output::EventCsvWriter;
use serde::Deserialize;
use std::time::Instant;

/// The measured events, in a function of their own so that
/// `valgrind --tool=callgrind --toggle-collect=*measured_run*` counts them
/// alone (not the set-up and melting).
#[inline(never)]
fn measured_run(
    sim: &mut edgran::engine::Simulation,
    events: u64,
    output: &mut dyn EventHandler,
) -> edgran::error::Result<bool> {
    advance(sim, events, output)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: cost_per_event N ETA [EVENTS] [--csv] [--calendar KIND]";
    let calendar = match args.iter().position(|a| a == "--calendar") {
        Some(k) => {
            let kind = args.get(k + 1).ok_or(usage)?.clone();
            args.drain(k..k + 2);
            CalendarKind::deserialize(
                serde::de::value::StrDeserializer::<serde::de::value::Error>::new(&kind),
            )?
        }
        None => CalendarKind::default(),
    };
    let csv = args.iter().any(|a| a == "--csv");
    let args: Vec<&String> = args.iter().filter(|a| *a != "--csv").collect();
    let n: usize = args.first().ok_or(usage)?.parse()?;
    let eta: f64 = args.get(1).ok_or(usage)?.parse()?;
    let events: u64 = args.get(2).map_or(Ok(200_000), |s| s.parse())?;
    let mut sim = hard_sphere_box_with_calendar(n, eta, calendar)?;
    advance(&mut sim, melting_events(n), &mut NoOutput)?;
    let mut output: Box<dyn EventHandler> = if csv {
        Box::new(EventCsvWriter::new(std::io::sink())?)
    } else {
        Box::new(NoOutput)
    };
    let before = *sim.counters();
    let start = Instant::now();
    let cpu_start = thread_cpu_time();
    measured_run(&mut sim, events, &mut *output)?;
    let cpu = (thread_cpu_time() - cpu_start).as_secs_f64();
    let wall = start.elapsed().as_secs_f64();
    let cost = CostPerEvent::between(&before, sim.counters());
    println!(
        "N = {n}, eta = {eta}, {} events, csv output: {csv}, calendar: {calendar:?}",
        cost.events
    );
    println!("{cost:#?}");
    println!(
        "wall: {:.1} ns/event ({:.0} events/s)",
        wall / cost.events as f64 * 1e9,
        cost.events as f64 / wall
    );
    println!(
        "cpu: {:.1} ns/event ({:.0} events/s)",
        cpu / cost.events as f64 * 1e9,
        cost.events as f64 / cpu
    );
    println!("memory: {:.1} bytes/grain", sim.bytes_per_grain());
    Ok(())
}
