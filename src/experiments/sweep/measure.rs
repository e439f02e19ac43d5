//! One run of a sweep and the numbers it reports.
//!
//! Owns the measuring window and which observables a sweep row holds; the
//! observables themselves come from the shared code: sample times of the
//! time series ([`crate::output::sample_times`]), the run statistics
//! ([`Statistics`]) and the cluster analysis ([`state_clusters`]). It only
//! reads the simulation it runs.

use crate::analysis::{state_clusters, summarize};
use crate::engine::{RunEnd, RunMonitor, Simulation};
use crate::error::{Error, Result};
use crate::model::events::NoOutput;
use crate::output::{sample_times, RunFacts, State, Statistics};
use crate::scene::Scene;

/// What one run of a sweep measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunMeasurement {
    /// Fraction of grains flying (not resting on the bottom plate), averaged
    /// over the samples in the measuring window.
    pub gas_fraction: f64,
    /// Clusters of at least `analysis.min_cluster` resting grains at the end.
    pub clusters: usize,
    /// Their mean radius at the end, m (0 without clusters).
    pub mean_radius: f64,
    /// Mean current into the top plate over the window, A.
    pub current: f64,
    /// Grain-grain collisions per grain per second over the window.
    pub collisions_per_grain_per_second: f64,
    /// Physical events of the whole run (collisions once per pair).
    pub events: u64,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RunStatus {
    /// The run reached its duration.
    Completed(RunMeasurement),
    /// The monitor stopped it (Ctrl-C, or another run failed).
    Interrupted,
}

/// The measuring window `[T/2, T]` of a run of duration `T`: the first half
/// lets the state forget the initial placement.
pub fn measuring_window(duration: f64) -> [f64; 2] {
    [0.5 * duration, duration]
}

/// The instants at which the gas fraction is sampled: the time-series
/// instants `k dt` (`dt = run.sample_interval`, default a hundredth of the
/// duration) inside the measuring window.
pub fn window_samples(scene: &Scene) -> Vec<f64> {
    let [window_start, _] = measuring_window(scene.run.duration);
    sample_times(scene.run.duration, scene.run.series_interval())
        .into_iter()
        .filter(|&t| t >= window_start)
        .collect()
}

/// Checks that the measuring window of `scene` holds a gas-fraction sample.
pub fn check_window(scene: &Scene) -> Result<()> {
    if window_samples(scene).is_empty() {
        let [a, b] = measuring_window(scene.run.duration);
        return Err(Error::scene(
            "run.sample_interval",
            format!(
                "{:?} s leaves no gas-fraction sample in the measuring window [{a:?}, {b:?}] s: \
                 set a smaller one (e.g. --set run.sample_interval={:?})",
                scene.run.series_interval(),
                (b - a) / 50.0
            ),
        ));
    }
    Ok(())
}

/// Runs the event engine on `scene` to `run.duration` and measures it.
///
/// The gas fraction is sampled at the time-series instants `k dt`
/// (`dt = run.sample_interval`, default a hundredth of the duration) that
/// lie in the measuring window; current and collision rate are the run
/// statistics of the events inside the window; clusters are those of the
/// final state. Pausing at the sample times does not change the events.
pub fn measure_run(scene: &Scene, monitor: &mut dyn RunMonitor) -> Result<RunStatus> {
    let mut sim = Simulation::new(scene)?;
    let duration = scene.run.duration;
    let [window_start, window_end] = measuring_window(duration);
    let samples = window_samples(scene);

    sim.set_end(window_start);
    if sim.run(&mut NoOutput, monitor)? == RunEnd::Interrupted {
        return Ok(RunStatus::Interrupted);
    }
    let mut window_stats = Statistics::default();
    let grains = sim.grains().len();
    let mut flying_sum = 0.0;
    for &t in &samples {
        sim.set_end(t);
        if sim.run(&mut window_stats, monitor)? == RunEnd::Interrupted {
            return Ok(RunStatus::Interrupted);
        }
        let state = State::from_simulation(&sim);
        flying_sum += (grains - state.resting_count()) as f64 / grains as f64;
    }
    sim.set_end(window_end);
    if sim.run(&mut window_stats, monitor)? == RunEnd::Interrupted {
        return Ok(RunStatus::Interrupted);
    }

    let end_state = State::from_simulation(&sim);
    let clusters = summarize(
        &state_clusters(&end_state, scene.cluster_reach()),
        scene.analysis.min_cluster,
    );
    let facts = RunFacts::of_scene(scene, grains, window_end - window_start);
    let window = window_stats.summary(facts, sim.counters());
    Ok(RunStatus::Completed(RunMeasurement {
        // `check_window` guarantees a sample; a window without one gives NaN.
        gas_fraction: flying_sum / samples.len() as f64,
        clusters: clusters.clusters,
        mean_radius: clusters.mean_radius,
        current: window.mean_current,
        collisions_per_grain_per_second: window.collisions_per_grain_per_second,
        events: sim.counters().physical_events(),
    }))
}
