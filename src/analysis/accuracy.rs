//! Speed against error: the event-driven engine at several root
//! tolerances and the time-stepped integrator at several steps, measured
//! against references that do not come from the method under test
//! (issue 6, point 3; `edgran accuracy`).
//!
//! Owns the cases of the study and their error measures:
//!
//! - [`plate_hit_errors`]: the first plate hits of one grain against the
//!   double-double reference of [`crate::reference`];
//! - [`liftoff_onset`]: the amplitude at which lift-off first happens
//!   within an observation time, found by bisection, against the analytic
//!   `E1` of docs/model.md;
//! - [`gas_statistics`]: collision count and mean impact speed of a gas,
//!   mean and standard error over seeds;
//! - [`perturbation_growth`] and [`ks_distance`]: how a tiny change of
//!   `E0` grows in a chaotic hopping grain, and distances between
//!   distributions where event-by-event comparison is meaningless.
//!
//! It drives both integrators through their public `step` functions and
//! never reaches into their state; it writes no files (the command line
//! and [`crate::output::accuracy_plot`] do).

use crate::analysis::coarsening::fit_power_law;
use crate::engine::Simulation;
use crate::error::{Error, Result};
use crate::model::events::{EventHandler, EventKind, EventRecord};
use crate::output::{RunFacts, Statistics};
use crate::reference::timestep::TimeStepper;
use crate::reference::SingleGrainReference;
use crate::scene::Scene;
use std::time::Instant;

/// A method and its accuracy knob.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// The event-driven engine with `numerics.root_tolerance` (0: round-off).
    Event {
        /// Relative root tolerance.
        root_tolerance: f64,
    },
    /// The time-stepped integrator with step `dt` (s) and the default
    /// contact duration.
    Timestep {
        /// Time step, s.
        dt: f64,
    },
}

impl Method {
    /// `event` or `timestep` (the CSV `method` column).
    pub fn name(&self) -> &'static str {
        match self {
            Method::Event { .. } => "event",
            Method::Timestep { .. } => "timestep",
        }
    }

    /// The knob's value: the root tolerance or `dt` (the CSV `knob`
    /// column).
    pub fn knob(&self) -> f64 {
        match *self {
            Method::Event { root_tolerance } => root_tolerance,
            Method::Timestep { dt } => dt,
        }
    }

    /// The knob's name: `root_tolerance` or `dt_s`.
    pub fn knob_name(&self) -> &'static str {
        match self {
            Method::Event { .. } => "root_tolerance",
            Method::Timestep { .. } => "dt_s",
        }
    }

    /// Checks the knob: a tolerance in `[0, 1e-3]`, a positive finite `dt`.
    pub fn validate(&self) -> Result<()> {
        match *self {
            Method::Event { root_tolerance } if !(0.0..=1e-3).contains(&root_tolerance) => {
                Err(Error::scene(
                    "--tolerances",
                    format!("root tolerance {root_tolerance:e} is outside [0, 1e-3]"),
                ))
            }
            Method::Timestep { dt } if !(dt.is_finite() && dt > 0.0) => Err(Error::scene(
                "--dts",
                format!("time step {dt:e} must be a positive number of seconds"),
            )),
            _ => Ok(()),
        }
    }
}

/// One integrator of a scene, stepped event by event (or step by step).
enum Stepper {
    Event(Box<Simulation>),
    Timestep(Box<TimeStepper>),
}

impl Stepper {
    /// Builds the method's integrator for `scene` (the tolerance goes into
    /// the scene's `numerics.root_tolerance`).
    fn new(scene: &Scene, method: Method) -> Result<Self> {
        method.validate()?;
        Ok(match method {
            Method::Event { root_tolerance } => {
                let mut scene = scene.clone();
                scene.numerics.root_tolerance = root_tolerance;
                scene.validate()?;
                Stepper::Event(Box::new(Simulation::new(&scene)?))
            }
            Method::Timestep { dt } => Stepper::Timestep(Box::new(TimeStepper::new(scene, dt)?)),
        })
    }

    /// One event or one step; false at the end of the run.
    fn step(&mut self, handler: &mut dyn EventHandler) -> Result<bool> {
        match self {
            Stepper::Event(s) => s.step(handler),
            Stepper::Timestep(s) => s.step(handler),
        }
    }

    /// Simulated time so far, s.
    fn time(&self) -> f64 {
        match self {
            Stepper::Event(s) => s.time(),
            Stepper::Timestep(s) => s.time(),
        }
    }

    /// Counters so far.
    fn counters(&self) -> &crate::engine::Counters {
        match self {
            Stepper::Event(s) => s.counters(),
            Stepper::Timestep(s) => s.counters(),
        }
    }
}

/// One plate hit (`bottom`, `settle` or `top`) of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlateHit {
    /// Time, s.
    pub time: f64,
    /// Which kind.
    pub kind: EventKind,
    /// Normal approach speed, m/s.
    pub normal_speed: f64,
}

/// Collects plate hits and notes lift-offs.
#[derive(Debug, Default)]
struct PlateHitLog {
    hits: Vec<PlateHit>,
    liftoffs: usize,
}

impl EventHandler for PlateHitLog {
    fn on_event(&mut self, e: &EventRecord) -> Result<()> {
        match e.kind {
            EventKind::Bottom | EventKind::Settle | EventKind::Top => self.hits.push(PlateHit {
                time: e.time,
                kind: e.kind,
                normal_speed: e.normal_speed,
            }),
            EventKind::Liftoff => self.liftoffs += 1,
            EventKind::Collision => {}
        }
        Ok(())
    }
}

/// The first `count` plate hits of a method on `scene` (fewer when the
/// run, `run.duration`, ends first).
pub fn plate_hits(scene: &Scene, method: Method, count: usize) -> Result<Vec<PlateHit>> {
    let mut sim = Stepper::new(scene, method)?;
    let mut log = PlateHitLog::default();
    while log.hits.len() < count && sim.step(&mut log)? {}
    log.hits.truncate(count);
    Ok(log.hits)
}

/// The plate hits of a method over the whole of `run.duration`.
pub fn plate_hits_until_end(scene: &Scene, method: Method) -> Result<Vec<PlateHit>> {
    plate_hits(scene, method, usize::MAX)
}

/// The first `count` plate hits of the double-double reference, times
/// rounded to `f64`.
pub fn reference_plate_hits(scene: &Scene, count: usize) -> Result<Vec<PlateHit>> {
    let mut reference = SingleGrainReference::new(scene)?;
    Ok(reference
        .events(count, scene.run.duration)
        .into_iter()
        .filter(|e| e.kind != EventKind::Liftoff)
        .map(|e| PlateHit {
            time: e.time.to_f64(),
            kind: e.kind,
            normal_speed: e.normal_speed,
        })
        .collect())
}

/// How far a run's plate-hit times are from the reference's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HitTimeErrors {
    /// Hits compared (the shorter of both lists).
    pub compared: usize,
    /// Largest `|t_hit - t_ref|`, s.
    pub max: f64,
    /// Median `|t_hit - t_ref|`, s.
    pub median: f64,
    /// Hits whose kind (bottom, settle, top) differs from the reference's.
    pub kind_mismatches: usize,
}

/// Compares hit `k` with reference hit `k` for every `k` both have.
pub fn plate_hit_errors(hits: &[PlateHit], reference: &[PlateHit]) -> HitTimeErrors {
    let mut errors: Vec<f64> = hits
        .iter()
        .zip(reference)
        .map(|(h, r)| (h.time - r.time).abs())
        .collect();
    let kind_mismatches = hits
        .iter()
        .zip(reference)
        .filter(|(h, r)| h.kind != r.kind)
        .count();
    errors.sort_by(f64::total_cmp);
    HitTimeErrors {
        compared: errors.len(),
        max: errors.last().copied().unwrap_or(f64::NAN),
        median: median_of_sorted(&errors),
        kind_mismatches,
    }
}

/// The median of sorted numbers (NaN for none).
fn median_of_sorted(sorted: &[f64]) -> f64 {
    let n = sorted.len();
    match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => sorted[n / 2],
        _ => 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]),
    }
}

/// Wall time of `work`, s: one call, or the mean of enough calls to last
/// `min_total` seconds when one is shorter (fast event runs).
pub fn wall_time<T>(min_total: f64, mut work: impl FnMut() -> Result<T>) -> Result<(T, f64)> {
    let started = Instant::now();
    let out = work()?;
    let once = started.elapsed().as_secs_f64();
    if once >= min_total {
        return Ok((out, once));
    }
    let repeats = ((min_total / once.max(1e-9)).ceil() as usize).min(10_000);
    let started = Instant::now();
    for _ in 0..repeats {
        work()?;
    }
    Ok((out, started.elapsed().as_secs_f64() / repeats as f64))
}

/// True when the method lifts the resting grain of `scene` within
/// `run.duration` at field amplitude `amplitude`.
pub fn lifts_within(scene: &Scene, method: Method, amplitude: f64) -> Result<bool> {
    let mut scene = scene.clone();
    scene.field.amplitude = amplitude;
    let mut sim = Stepper::new(&scene, method)?;
    let mut log = PlateHitLog::default();
    while log.liftoffs == 0 && sim.step(&mut log)? {}
    Ok(log.liftoffs > 0)
}

/// The lift-off onset amplitude found by bisection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Onset {
    /// Midpoint of the final bracket, V/m.
    pub amplitude: f64,
    /// Final bracket `[no lift-off, lift-off]`, V/m.
    pub bracket: [f64; 2],
    /// Bisection steps taken.
    pub steps: usize,
}

/// Bisects the amplitude at which the resting grain of `scene` first lifts
/// within `run.duration`, from `bracket = [lo, hi]` (no lift-off at `lo`,
/// lift-off at `hi`, else an error) until the bracket is narrower than
/// `relative_width` of `hi`.
pub fn liftoff_onset(
    scene: &Scene,
    method: Method,
    bracket: [f64; 2],
    relative_width: f64,
) -> Result<Onset> {
    let [mut lo, mut hi] = bracket;
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return Err(Error::scene(
            "onset bracket",
            format!("needs 0 < lo < hi, got [{lo:e}, {hi:e}] V/m"),
        ));
    }
    if relative_width.is_nan() || relative_width <= 0.0 {
        return Err(Error::scene(
            "onset width",
            "the relative bracket width must be positive",
        ));
    }
    if lifts_within(scene, method, lo)? {
        return Err(Error::scene(
            "onset bracket",
            format!("the grain already lifts at the lower end {lo:e} V/m"),
        ));
    }
    if !lifts_within(scene, method, hi)? {
        return Err(Error::scene(
            "onset bracket",
            format!("the grain does not lift at the upper end {hi:e} V/m"),
        ));
    }
    let mut steps = 0;
    while hi - lo > relative_width * hi {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if lifts_within(scene, method, mid)? {
            hi = mid;
        } else {
            lo = mid;
        }
        steps += 1;
    }
    Ok(Onset {
        amplitude: 0.5 * (lo + hi),
        bracket: [lo, hi],
        steps,
    })
}

/// What one gas run counts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GasRun {
    /// Grain-grain collisions (pairs).
    pub collisions: f64,
    /// Mean normal impact speed of the collisions, m/s.
    pub mean_impact_speed: f64,
}

/// Mean and standard error of the mean over seeds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeedMean {
    /// Mean over the seeds.
    pub mean: f64,
    /// Standard error of the mean (sample standard deviation / sqrt(n);
    /// NaN for one seed).
    pub standard_error: f64,
}

impl SeedMean {
    /// Mean and standard error of `values`.
    pub fn of(values: &[f64]) -> SeedMean {
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
        SeedMean {
            mean,
            standard_error: if values.len() > 1 {
                (var / n).sqrt()
            } else {
                f64::NAN
            },
        }
    }

    /// `|self - reference| / reference` and its standard error (both
    /// errors combined as independent).
    pub fn relative_difference(&self, reference: &SeedMean) -> (f64, f64) {
        let d = (self.mean - reference.mean).abs() / reference.mean.abs();
        let e = self.standard_error.hypot(reference.standard_error) / reference.mean.abs();
        (d, e)
    }
}

/// Collision count and mean impact speed of a gas over seeds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GasStatistics {
    /// Collisions per run.
    pub collisions: SeedMean,
    /// Mean impact speed, m/s.
    pub mean_impact_speed: SeedMean,
    /// Seeds run.
    pub seeds: usize,
}

/// One gas run of `scene` (its `run.seed`, `run.duration`) with a method.
pub fn gas_run(scene: &Scene, method: Method) -> Result<GasRun> {
    let mut sim = Stepper::new(scene, method)?;
    let mut stats = Statistics::default();
    while sim.step(&mut stats)? {}
    let facts = RunFacts::of_scene(scene, 0, sim.time());
    let summary = stats.summary(facts, sim.counters());
    // Two records per collision.
    let records = summary.events.get("collision").copied().unwrap_or(0);
    Ok(GasRun {
        collisions: (records / 2) as f64,
        mean_impact_speed: summary.mean_grain_impact_speed,
    })
}

/// [`gas_run`] for each seed, summarized.
pub fn gas_statistics(scene: &Scene, method: Method, seeds: &[u64]) -> Result<GasStatistics> {
    let mut runs = Vec::with_capacity(seeds.len());
    for &seed in seeds {
        let mut scene = scene.clone();
        scene.run.seed = seed;
        runs.push(gas_run(&scene, method)?);
    }
    let pick = |f: fn(&GasRun) -> f64| runs.iter().map(f).collect::<Vec<f64>>();
    Ok(GasStatistics {
        collisions: SeedMean::of(&pick(|r| r.collisions)),
        mean_impact_speed: SeedMean::of(&pick(|r| r.mean_impact_speed)),
        seeds: seeds.len(),
    })
}

/// An exponential growth `y ~ exp(rate x)` fitted to `ln y`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GrowthFit {
    /// `rate`, per unit of `x`.
    pub rate: f64,
    /// Its standard error.
    pub rate_error: f64,
    /// Points used.
    pub points: usize,
}

/// Fits `ln y = c + rate x` over the points with `x` in `[from, to]` and
/// `y > 0`. This is the power law `y = A (e^x)^rate`, so the fit is
/// [`fit_power_law`] of `y` against `e^x`.
pub fn fit_growth(x: &[f64], y: &[f64], from: f64, to: f64) -> Option<GrowthFit> {
    let ex: Vec<f64> = x.iter().map(|v| v.exp()).collect();
    let fit = fit_power_law(&ex, y, from.exp(), to.exp())?;
    Some(GrowthFit {
        rate: fit.exponent,
        rate_error: fit.exponent_error,
        points: fit.points,
    })
}

/// How a perturbation grows in the plate-hit times of a chaotic grain.
#[derive(Debug, Clone, PartialEq)]
pub struct PerturbationGrowth {
    /// `|t_k - t'_k|` of hit `k` (from 0), s.
    pub separation: Vec<f64>,
    /// Time of hit `k` of the unperturbed run, s.
    pub hit_time: Vec<f64>,
    /// Mean time between hits, s.
    pub mean_interval: f64,
    /// Growth per hit (Lyapunov exponent per hit), over the hits where the
    /// separation lies between [`GROWTH_WINDOW`] bounds.
    pub per_hit: Option<GrowthFit>,
    /// Growth per second over the same hits.
    pub per_second: Option<GrowthFit>,
    /// First hit whose separation exceeds [`LOST_FRACTION`] of the mean
    /// interval: event-by-event identity is lost from there on.
    pub lost_at_hit: Option<usize>,
}

/// Fit window of the growth: separations above `GROWTH_WINDOW[0]` times
/// the round-off `eps t_k` of the hit times and below `GROWTH_WINDOW[1]`
/// times the mean hit interval (before saturation).
pub const GROWTH_WINDOW: [f64; 2] = [64.0, 1e-3];

/// Separation, as a fraction of the mean hit interval, at which two runs
/// no longer hit the plates at recognisably the same instants.
pub const LOST_FRACTION: f64 = 0.1;

/// Measures the growth from two lists of hit times (unperturbed first).
pub fn perturbation_growth(base: &[f64], perturbed: &[f64]) -> PerturbationGrowth {
    let n = base.len().min(perturbed.len());
    let separation: Vec<f64> = (0..n).map(|k| (base[k] - perturbed[k]).abs()).collect();
    let hit_time = base[..n].to_vec();
    let mean_interval = if n > 1 {
        (hit_time[n - 1] - hit_time[0]) / (n - 1) as f64
    } else {
        f64::NAN
    };
    let lost_at_hit = separation
        .iter()
        .position(|&s| s > LOST_FRACTION * mean_interval);
    // Fit over the hits before the first one past the window's top, whose
    // separation is above its bottom.
    let top = GROWTH_WINDOW[1] * mean_interval;
    let end = separation.iter().position(|&s| s > top).unwrap_or(n);
    let keep: Vec<usize> = (0..end)
        .filter(|&k| separation[k] > GROWTH_WINDOW[0] * f64::EPSILON * hit_time[k].abs())
        .collect();
    let xs = |f: &dyn Fn(usize) -> f64| keep.iter().map(|&k| f(k)).collect::<Vec<f64>>();
    let y = xs(&|k| separation[k]);
    let index = xs(&|k| k as f64);
    let times = xs(&|k| hit_time[k]);
    let fit = |x: &[f64]| {
        let (lo, hi) = x
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        fit_growth(x, &y, lo, hi)
    };
    // Times are shifted to the first kept hit so that e^t stays finite.
    let t0 = times.first().copied().unwrap_or(0.0);
    let shifted: Vec<f64> = times.iter().map(|t| t - t0).collect();
    PerturbationGrowth {
        per_hit: fit(&index),
        per_second: fit(&shifted),
        separation,
        hit_time,
        mean_interval,
        lost_at_hit,
    }
}

/// The two-sample Kolmogorov-Smirnov distance: the largest difference of
/// the empirical distribution functions (0 for equal samples, 1 for
/// disjoint ones; NaN when either is empty).
pub fn ks_distance(a: &[f64], b: &[f64]) -> f64 {
    if a.is_empty() || b.is_empty() {
        return f64::NAN;
    }
    let mut a = a.to_vec();
    let mut b = b.to_vec();
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let (mut i, mut j, mut d) = (0usize, 0usize, 0.0f64);
    while i < a.len() && j < b.len() {
        let x = a[i].min(b[j]);
        while i < a.len() && a[i] <= x {
            i += 1;
        }
        while j < b.len() && b[j] <= x {
            j += 1;
        }
        d = d.max((i as f64 / na - j as f64 / nb).abs());
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ks_distance_of_equal_disjoint_and_shifted_samples() {
        let a: Vec<f64> = (0..100).map(|k| k as f64).collect();
        assert_eq!(ks_distance(&a, &a), 0.0);
        let far: Vec<f64> = a.iter().map(|x| x + 1000.0).collect();
        assert_eq!(ks_distance(&a, &far), 1.0);
        // Shifted by a quarter of the range: the distributions differ by 1/4.
        let shifted: Vec<f64> = a.iter().map(|x| x + 25.0).collect();
        assert!((ks_distance(&a, &shifted) - 0.25).abs() < 1e-12);
    }

    #[test]
    fn growth_fit_recovers_an_exponential() {
        let x: Vec<f64> = (0..20).map(|k| k as f64).collect();
        let y: Vec<f64> = x.iter().map(|k| 1e-14 * (0.7 * k).exp()).collect();
        let fit = fit_growth(&x, &y, 0.0, 19.0).unwrap();
        assert!((fit.rate - 0.7).abs() < 1e-9);
    }

    #[test]
    fn seed_mean_and_difference() {
        let m = SeedMean::of(&[1.0, 2.0, 3.0]);
        assert_eq!(m.mean, 2.0);
        assert!((m.standard_error - (1.0f64 / 3.0).sqrt()).abs() < 1e-15);
        let (d, _) = SeedMean::of(&[3.0, 3.0]).relative_difference(&m);
        assert!((d - 0.5).abs() < 1e-15);
    }
}
