//! The event calendars alone, in the hold model of the event loop: pop
//! the front grain, give it a new time, and give 2.5 other grains (chosen
//! at random) new times too, as the hard-sphere engine does (3.5 calendar
//! updates per event). New times lie an exponential interval (mean 1)
//! after the popped time, so the entries keep a steady spread.
//!
//! Run: `cargo bench --bench calendars`. Each calendar is filled and
//! warmed up (2 pops per grain) outside the measurement; an iteration is
//! 20 000 pops. The time measured is the benchmark thread's CPU time
//! ([`edgran::experiments::perf::thread_cpu_time`]). Only the calendar's own tables
//! are in memory here, so at 10^6 grains this understates the cache
//! misses it suffers beside the engine's grain table.

use criterion::{
    criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode, Throughput,
};
use edgran::engine::calendar::{Calendar, CalendarKind, EventTime};
use edgran::experiments::perf::thread_cpu_time;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Exp1};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::time::Duration;

/// Pops per measured iteration.
const POPS: u64 = 20_000;

/// A calendar in the hold model, with its random stream.
struct Hold {
    calendar: Calendar,
    rng: Xoshiro256PlusPlus,
    n: usize,
    pops: u64,
}

impl Hold {
    fn new(kind: CalendarKind, n: usize) -> Self {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let mut calendar = Calendar::new(kind, n);
        for g in 0..n {
            let t: f64 = Exp1.sample(&mut rng);
            calendar.schedule(g, EventTime::new(t).expect("a number"));
        }
        Hold {
            calendar,
            rng,
            n,
            pops: 0,
        }
    }

    /// One pop and its 3.5 updates on average.
    #[inline]
    fn pop(&mut self) {
        let (g, t) = self.calendar.peek().expect("never empty");
        let t = t.into_inner();
        let others = 2 + (self.pops & 1) as usize;
        self.pops += 1;
        for k in 0..=others {
            let grain = if k == 0 {
                g
            } else {
                self.rng.random_range(0..self.n)
            };
            let dt: f64 = Exp1.sample(&mut self.rng);
            self.calendar
                .schedule(grain, EventTime::new(t + dt).expect("a number"));
        }
    }
}

fn calendars(c: &mut Criterion) {
    let mut group = c.benchmark_group("calendar_hold");
    group.throughput(Throughput::Elements(POPS));
    group.sampling_mode(SamplingMode::Flat);
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(2));
    for n in [4000usize, 1_000_000] {
        for (name, kind) in [
            ("heap", CalendarKind::Heap),
            ("calendar-queue", CalendarKind::CalendarQueue),
        ] {
            let mut hold = Hold::new(kind, n);
            for _ in 0..2 * n {
                hold.pop();
            }
            group.bench_function(BenchmarkId::new(name, n), |b| {
                b.iter_custom(|iters| {
                    let start = thread_cpu_time();
                    for _ in 0..iters * POPS {
                        hold.pop();
                    }
                    thread_cpu_time() - start
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, calendars);
criterion_main!(benches);
