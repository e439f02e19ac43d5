//! What the event-rate benches share: one criterion measurement of a
//! fixed number of events per iteration, timed by the benchmark thread's
//! CPU time ([`edgran::experiments::perf::thread_cpu_time`]; on a shared machine the
//! wall time counts the other jobs' turns too).

use criterion::{Criterion, Throughput};
use edgran::experiments::perf::thread_cpu_time;
use std::time::Duration;

/// Benchmarks `run` (which processes `events` events per call) as `name`
/// in `group`: 10 samples over 10 s, throughput in events.
pub fn bench_events(
    c: &mut Criterion,
    group: &str,
    name: &str,
    events: u64,
    mut run: impl FnMut(),
) {
    let mut group = c.benchmark_group(group);
    group.throughput(Throughput::Elements(events));
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(10));
    group.bench_function(name, |b| {
        b.iter_custom(|iters| {
            let start = thread_cpu_time();
            for _ in 0..iters {
                run();
            }
            thread_cpu_time() - start
        })
    });
    group.finish();
}
