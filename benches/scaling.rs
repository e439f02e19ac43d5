//! Cost per event against the number of grains: elastic hard spheres in a
//! periodic box at packing fractions 0.26 and 0.45, N = 10^3 to 10^6, and
//! the cost of writing the event CSV at N = 4000.
//!
//! Run: `cargo bench --bench scaling`; the picture and the table:
//! `cargo run --release --example scaling_plot`. Each system is built and
//! its lattice melted outside the measurement
//! ([`edgran::experiments::perf::melting_events`]); an iteration then runs 20 000
//! physical events on it, so criterion's time per iteration is the cost of
//! those events alone, after a warm-up. While the systems are built, the
//! engine's operations per event and the memory per grain are printed.
//!
//! The group `heap_calendar_eta0.45` runs the same systems at packing
//! fraction 0.45 with the indexed-heap calendar instead of the default
//! calendar queue, for the comparison in the same run.
//!
//! The time measured is the CPU time of the benchmark thread
//! ([`edgran::experiments::perf::thread_cpu_time`]), not wall time.

use criterion::{
    criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode, Throughput,
};
use edgran::engine::calendar::CalendarKind;
use edgran::engine::Simulation;
use edgran::experiments::perf::{
    advance, hard_sphere_box_with_calendar, melting_events, thread_cpu_time, CostPerEvent,
};
use edgran::model::events::{EventHandler, NoOutput};
use edgran::output::EventCsvWriter;
use std::time::Duration;

/// Physical events per measured iteration.
const EVENTS: u64 = 20_000;

/// Grain counts of the scaling curve.
const COUNTS: [usize; 4] = [1_000, 10_000, 100_000, 1_000_000];

/// A melted system, with its operations per event over 20 000 events.
fn melted(n: usize, eta: f64) -> Simulation {
    melted_with_calendar(n, eta, CalendarKind::default())
}

/// [`melted`] with the given event calendar.
fn melted_with_calendar(n: usize, eta: f64, calendar: CalendarKind) -> Simulation {
    let mut sim =
        hard_sphere_box_with_calendar(n, eta, calendar).expect("hard-sphere scene builds");
    advance(&mut sim, melting_events(n), &mut NoOutput).expect("melts");
    let before = *sim.counters();
    advance(&mut sim, EVENTS, &mut NoOutput).expect("runs");
    let cost = CostPerEvent::between(&before, sim.counters());
    eprintln!(
        "N = {n}, eta = {eta}, {calendar:?}: {:.1} bytes/grain; per event: {:.1} pair tests, \
         {:.2} predictions ({:.2} full scans), {:.3} cell exits, {:.3} stale, \
         {:.2} calendar updates",
        sim.bytes_per_grain(),
        cost.pair_tests,
        cost.predictions,
        cost.full_scans,
        cost.cell_exits,
        cost.stale,
        cost.calendar_updates
    );
    sim
}

/// Times `EVENTS` events per iteration of `sim`, feeding them to `output`.
fn time_events(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    id: BenchmarkId,
    sim: &mut Simulation,
    output: &mut dyn EventHandler,
) {
    group.bench_function(id, |b| {
        b.iter_custom(|iters| {
            let start = thread_cpu_time();
            for _ in 0..iters {
                advance(sim, EVENTS, output).expect("runs");
            }
            thread_cpu_time() - start
        })
    });
}

fn configure(group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>) {
    group.throughput(Throughput::Elements(EVENTS));
    group.sampling_mode(SamplingMode::Flat);
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(3));
}

/// One group: the systems of `COUNTS` at packing fraction `eta` with the
/// given calendar.
fn time_counts(c: &mut Criterion, name: &str, eta: f64, calendar: CalendarKind) {
    let mut group = c.benchmark_group(name);
    configure(&mut group);
    for n in COUNTS {
        let mut sim = melted_with_calendar(n, eta, calendar);
        time_events(
            &mut group,
            BenchmarkId::from_parameter(n),
            &mut sim,
            &mut NoOutput,
        );
    }
    group.finish();
}

fn scaling(c: &mut Criterion) {
    for eta in [0.26, 0.45] {
        let name = format!("hard_spheres_eta{eta}");
        time_counts(c, &name, eta, CalendarKind::default());
    }
    // The indexed heap, the calendar before the calendar queue, side by
    // side in the same run.
    time_counts(c, "heap_calendar_eta0.45", 0.45, CalendarKind::Heap);
    let mut group = c.benchmark_group("event_csv_eta0.45");
    configure(&mut group);
    let mut sim = melted(4000, 0.45);
    let mut csv = EventCsvWriter::new(std::io::sink()).expect("sink");
    time_events(
        &mut group,
        BenchmarkId::from_parameter(4000),
        &mut sim,
        &mut csv,
    );
    group.finish();
}

criterion_group!(benches, scaling);
criterion_main!(benches);
