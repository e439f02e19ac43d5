//! Hysteresis loops and the phase diagram (the letter's Fig. 2): the field
//! amplitude ramped up in steps from the all-rest state and back down at a
//! fixed frequency, with the gas fraction and the clusters measured at every
//! step.
//!
//! Owns the staircase (as a field schedule of the scene), the measurement of
//! each step from sampled states (clusters as in [`crate::analysis`]), the
//! thresholds read off a loop (E1, E2, nucleation on the way down), the
//! model's analytic thresholds, and the parallel map over frequencies. It
//! runs the engine through its public interface only; it writes no files
//! (see [`crate::output::hysteresis_plot`] and the CLI).

use crate::analysis::{state_clusters, summarize};
use crate::engine::{Counters, RunEnd, RunMonitor, Simulation};
use crate::error::{Error, Result};
use crate::experiments::sweep::run_seed;
use crate::model::charge::ChargingLaw;
use crate::model::events::{EventHandler, EventKind, EventRecord};
use crate::numerics::grid::EvenGrid;
use crate::output::State;
use crate::scene::{Scene, ScheduleSegmentConfig};
use rayon::prelude::*;
use std::f64::consts::PI;

/// Which way the amplitude goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Increasing amplitude, from the all-rest state.
    Up,
    /// Decreasing amplitude, after the top step.
    Down,
}

impl Direction {
    /// `up` or `down`.
    pub fn name(self) -> &'static str {
        match self {
            Direction::Up => "up",
            Direction::Down => "down",
        }
    }
}

/// The amplitude staircase: `steps` amplitudes evenly from `from` to `to`,
/// each held for `dwell`, then the same amplitudes from `to` back to `from`.
///
/// The levels are computed in the user's unit as the doubles nearest to
/// their exact decimal values ([`EvenGrid`]), so `--from 0.8 --to 1.2
/// --steps 5` gives 0.8, 0.9, 1, 1.1, 1.2 and not 0.9000000000000001; the
/// field amplitude of a level is `level * unit`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Staircase {
    /// Lowest amplitude, in `unit`.
    pub from: f64,
    /// Highest amplitude, in `unit`.
    pub to: f64,
    /// The unit of `from` and `to`, V/m: 1 for amplitudes in V/m, E1 for
    /// amplitudes in units of the lift-off field.
    pub unit: f64,
    /// Number of amplitudes each way (>= 2).
    pub steps: usize,
    /// Time at each amplitude, s.
    pub dwell: f64,
    /// Field frequency, Hz.
    pub frequency: f64,
    /// States sampled over the second half of each dwell (>= 1).
    pub samples: usize,
}

impl Staircase {
    /// Checks the numbers; errors name the command-line option.
    pub fn validate(&self) -> Result<()> {
        let finite = |key: &str, x: f64| {
            if x.is_finite() {
                Ok(())
            } else {
                Err(Error::scene(
                    key,
                    format!("must be a finite number, got {x}"),
                ))
            }
        };
        finite("--from", self.from)?;
        finite("--to", self.to)?;
        if !(self.unit.is_finite() && self.unit > 0.0) {
            return Err(Error::scene(
                "--e1-units",
                format!("the unit must be a positive field, got {} V/m", self.unit),
            ));
        }
        finite("--dwell", self.dwell)?;
        finite("frequency", self.frequency)?;
        if self.from < 0.0 {
            return Err(Error::scene(
                "--from",
                format!("must be >= 0, got {}", self.from),
            ));
        }
        if self.to <= self.from {
            return Err(Error::scene(
                "--to",
                format!(
                    "must be larger than --from ({}), got {}",
                    self.from, self.to
                ),
            ));
        }
        if self.steps < 2 {
            return Err(Error::scene(
                "--steps",
                format!("must be at least 2, got {}", self.steps),
            ));
        }
        if self.dwell <= 0.0 {
            return Err(Error::scene(
                "--dwell",
                format!("must be a positive time in s, got {}", self.dwell),
            ));
        }
        if self.frequency < 0.0 {
            return Err(Error::scene(
                "frequency",
                format!("must be >= 0 Hz, got {}", self.frequency),
            ));
        }
        if self.samples == 0 {
            return Err(Error::scene("--samples", "must be at least 1, got 0"));
        }
        Ok(())
    }

    /// The levels on the way up, in `unit`.
    fn grid(&self) -> EvenGrid {
        EvenGrid::new(self.from, self.to, self.steps - 1)
    }

    /// The amplitude step in `unit` (0.1 for `--from 0.8 --to 1.2 --steps
    /// 5`).
    pub fn level_spacing(&self) -> f64 {
        self.grid().spacing()
    }

    /// The amplitude step, V/m.
    pub fn spacing(&self) -> f64 {
        self.level_spacing() * self.unit
    }

    /// The lowest and highest amplitude, V/m.
    pub fn range(&self) -> [f64; 2] {
        [self.from * self.unit, self.to * self.unit]
    }

    /// When step `k` (from 0) begins: `k dwell`, the double nearest to
    /// the exact product when `dwell` is a short decimal (0.15, not
    /// 0.15000000000000002).
    pub fn start(&self, k: usize) -> f64 {
        EvenGrid::new(0.0, self.dwell, 1).point(k)
    }

    /// Every step in time order: its direction and level, in `unit`.
    pub fn levels(&self) -> Vec<(Direction, f64)> {
        let grid = self.grid();
        let mut out: Vec<(Direction, f64)> = (0..self.steps)
            .map(|k| (Direction::Up, grid.point(k)))
            .collect();
        let down: Vec<(Direction, f64)> = out
            .iter()
            .rev()
            .map(|&(_, a)| (Direction::Down, a))
            .collect();
        out.extend(down);
        out
    }

    /// Every step in time order: its direction and amplitude, V/m.
    pub fn amplitudes(&self) -> Vec<(Direction, f64)> {
        self.levels()
            .into_iter()
            .map(|(d, level)| (d, level * self.unit))
            .collect()
    }

    /// The scene run by the loop: `base` with the staircase as its field
    /// schedule and the duration of the whole loop.
    pub fn scene(&self, base: &Scene) -> Result<Scene> {
        self.validate()?;
        if !base.field.schedule.is_empty() {
            return Err(Error::scene(
                "field.schedule",
                "the loop makes its own schedule: remove [[field.schedule]] from the scene",
            ));
        }
        let mut scene = base.clone();
        let steps = self.amplitudes();
        scene.field.amplitude = steps[0].1;
        scene.field.frequency = self.frequency;
        scene.field.schedule = steps
            .iter()
            .enumerate()
            .skip(1)
            .map(|(k, &(_, amplitude))| ScheduleSegmentConfig {
                start: self.start(k),
                amplitude,
                frequency: None,
            })
            .collect();
        scene.run.duration = self.start(steps.len());
        scene.validate()?;
        Ok(scene)
    }
}

/// What one step of the loop measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepMeasure {
    /// Up or down.
    pub direction: Direction,
    /// Field amplitude of the step, V/m.
    pub amplitude: f64,
    /// The same in the staircase's unit (V/m, or E1 with `--e1-units`),
    /// as the user's decimals.
    pub level: f64,
    /// When the step began, s.
    pub start: f64,
    /// Fraction of flying grains, averaged over the samples of the second
    /// half of the dwell.
    pub gas_fraction: f64,
    /// Number of clusters (>= `analysis.min_cluster` grains), averaged over
    /// the same samples.
    pub clusters: f64,
    /// Number of clusters at the last sample.
    pub clusters_end: usize,
    /// Largest number of clusters in any sample.
    pub clusters_max: usize,
    /// Mean cluster radius at the last sample, m (0 without clusters).
    pub mean_radius: f64,
    /// Grains resting at the last sample.
    pub resting_end: usize,
    /// Lift-off events during the step.
    pub liftoffs: u64,
}

/// The thresholds read off a loop (all in V/m; `None` when the loop does not
/// show it).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Thresholds {
    /// First step on the way up with a lift-off.
    pub e1: Option<f64>,
    /// First step on the way up, at or after `e1`, in which no sample shows
    /// a cluster: the last cluster has dissolved.
    pub e2: Option<f64>,
    /// First step on the way down whose last sample shows a cluster.
    pub nucleation: Option<f64>,
}

impl Thresholds {
    /// Reads the thresholds off the steps of a loop.
    pub fn of_steps(steps: &[StepMeasure]) -> Self {
        let up = || steps.iter().filter(|s| s.direction == Direction::Up);
        let e1 = up().find(|s| s.liftoffs > 0).map(|s| s.amplitude);
        let e2 = e1.and_then(|e1| {
            up().find(|s| s.amplitude >= e1 && s.clusters_max == 0)
                .map(|s| s.amplitude)
        });
        let nucleation = steps
            .iter()
            .find(|s| s.direction == Direction::Down && s.clusters_end > 0)
            .map(|s| s.amplitude);
        Thresholds { e1, e2, nucleation }
    }
}

/// The model's thresholds for the scene's main species (docs/model.md,
/// "Lift-off" and "Screening in clusters"), V/m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelThresholds {
    /// `E1 = sqrt(m g / (kF a^2))`, the isolated grain's lift-off field.
    pub e1: f64,
    /// `E2 = E1 / sqrt(chi_min)` with screening on, else `E1`.
    pub e2: f64,
}

impl ModelThresholds {
    /// The thresholds of `scene`.
    pub fn of_scene(scene: &Scene) -> Self {
        let a = scene.grains.radius;
        let mass = 4.0 / 3.0 * PI * a.powi(3) * scene.grains.density;
        let law = ChargingLaw::new(&scene.screening);
        let e1 = law.liftoff_field(a, mass, scene.physics.gravity, 1.0);
        let e2 = match law.screening {
            Some(s) => law.liftoff_field(a, mass, scene.physics.gravity, s.min_factor),
            None => e1,
        };
        ModelThresholds { e1, e2 }
    }
}

/// A finished (or interrupted) loop.
#[derive(Debug, Clone, PartialEq)]
pub struct HysteresisLoop {
    /// The field frequency, Hz.
    pub frequency: f64,
    /// The steps measured, in time order.
    pub steps: Vec<StepMeasure>,
    /// The thresholds they show.
    pub thresholds: Thresholds,
    /// True when the run was stopped before the last step.
    pub interrupted: bool,
}

/// Counts the lift-offs of each step. A run to the end of a step also
/// processes the events at that very instant, which is the start of the
/// next step: a grain whose charge already exceeds its weight when the
/// amplitude jumps up lifts off exactly then (always with a DC field, and
/// with an AC field whenever the jump does not fall on a zero of the
/// sine). Such a lift-off belongs to the step that starts at that instant,
/// so events at or after `next_start` are held for the next step.
#[derive(Debug)]
struct LiftoffCounter {
    /// The start of the next step, s.
    next_start: f64,
    /// Lift-offs of the current step.
    current: u64,
    /// Lift-offs at or after `next_start`.
    next: u64,
}

impl LiftoffCounter {
    /// Closes the current step (returning its count) and opens the one that
    /// ends at `next_start`.
    fn close_step(&mut self, next_start: f64) -> u64 {
        let done = self.current;
        self.current = std::mem::take(&mut self.next);
        self.next_start = next_start;
        done
    }
}

impl EventHandler for LiftoffCounter {
    fn on_event(&mut self, e: &EventRecord) -> Result<()> {
        if e.kind == EventKind::Liftoff {
            if e.time >= self.next_start {
                self.next += 1;
            } else {
                self.current += 1;
            }
        }
        Ok(())
    }
}

/// Runs the staircase on `base` (which must start with every grain at rest)
/// and measures every step; `on_step` sees each step as soon as it is done
/// (to write it out), `monitor` may stop the run.
pub fn run_loop(
    base: &Scene,
    stairs: &Staircase,
    on_step: &mut dyn FnMut(&StepMeasure) -> Result<()>,
    monitor: &mut dyn RunMonitor,
) -> Result<HysteresisLoop> {
    let scene = stairs.scene(base)?;
    let mut sim = Simulation::new(&scene)?;
    if let Some(i) = sim.grains().iter().position(|g| g.is_flying()) {
        return Err(Error::scene(
            "grains.init",
            format!("the loop starts from the all-rest state, but grain {i} flies at t = 0 (use init = \"rest\")"),
        ));
    }
    let n = sim.grains().len().max(1) as f64;
    let reach = scene.cluster_reach();
    let min_cluster = scene.analysis.min_cluster;
    let mut steps = Vec::new();
    let mut interrupted = false;
    let mut liftoffs = LiftoffCounter {
        next_start: stairs.start(1),
        current: 0,
        next: 0,
    };
    'steps: for (k, (direction, level)) in stairs.levels().into_iter().enumerate() {
        let amplitude = level * stairs.unit;
        let (start, end) = (stairs.start(k), stairs.start(k + 1));
        let (mut gas, mut clusters, mut clusters_max) = (0.0, 0.0, 0);
        let mut last = None;
        for j in 0..stairs.samples {
            // Midpoints of equal slices of the second half.
            let t = start + stairs.dwell * (0.5 + 0.5 * (j as f64 + 0.5) / stairs.samples as f64);
            sim.set_end(t);
            if sim.run(&mut liftoffs, monitor)? == RunEnd::Interrupted {
                interrupted = true;
                break 'steps;
            }
            let state = State::from_simulation(&sim);
            let summary = summarize(&state_clusters(&state, reach), min_cluster);
            let resting = state.resting_count();
            gas += (state.grains.len() - resting) as f64 / n;
            clusters += summary.clusters as f64;
            clusters_max = clusters_max.max(summary.clusters);
            last = Some((summary, resting));
        }
        sim.set_end(end);
        if sim.run(&mut liftoffs, monitor)? == RunEnd::Interrupted {
            interrupted = true;
            break;
        }
        let (summary, resting_end) = last.expect("at least one sample");
        let m = stairs.samples as f64;
        let step = StepMeasure {
            direction,
            amplitude,
            level,
            start,
            gas_fraction: gas / m,
            clusters: clusters / m,
            clusters_end: summary.clusters,
            clusters_max,
            mean_radius: summary.mean_radius,
            resting_end,
            liftoffs: liftoffs.close_step(stairs.start(k + 2)),
        };
        on_step(&step)?;
        steps.push(step);
    }
    Ok(HysteresisLoop {
        frequency: stairs.frequency,
        thresholds: Thresholds::of_steps(&steps),
        steps,
        interrupted,
    })
}

/// The header of the loop CSV.
pub const LOOP_HEADER: &str = "direction,amplitude,amplitude_e1,start,gas_fraction,clusters,clusters_end,clusters_max,mean_radius,resting_end,liftoffs";

/// One row of the loop CSV of `stairs` (`e1` scales the `amplitude_e1`
/// column; with the staircase in units of `e1` it is the step's level as
/// given).
pub fn loop_row(step: &StepMeasure, stairs: &Staircase, e1: f64) -> String {
    let amplitude_e1 = if stairs.unit == e1 {
        step.level
    } else {
        step.amplitude / e1
    };
    format!(
        "{},{:?},{:?},{:?},{:?},{:?},{},{},{:?},{},{}",
        step.direction.name(),
        step.amplitude,
        amplitude_e1,
        step.start,
        step.gas_fraction,
        step.clusters,
        step.clusters_end,
        step.clusters_max,
        step.mean_radius,
        step.resting_end,
        step.liftoffs
    )
}

/// One frequency of the phase diagram.
#[derive(Debug, Clone, PartialEq)]
pub struct PhasePoint {
    /// Frequency, Hz.
    pub frequency: f64,
    /// The seed its run used.
    pub seed: u64,
    /// The loop measured there.
    pub measured: Thresholds,
    /// True when the loop was stopped early.
    pub interrupted: bool,
}

/// `points` frequencies evenly from `fmin` to `fmax` (one point: `fmin`),
/// each the double nearest to its exact decimal value ([`EvenGrid`]).
pub fn frequencies(fmin: f64, fmax: f64, points: usize) -> Vec<f64> {
    if points <= 1 {
        return vec![fmin];
    }
    EvenGrid::new(fmin, fmax, points - 1).points()
}

/// Runs the loop of `stairs` at each frequency, in parallel (rayon), the run
/// of frequency `k` seeded with [`run_seed`]`(scene seed, k)` (the seeding of sweeps); the points come
/// back in frequency order whatever the number of threads. `monitor` makes
/// each run's monitor (e.g. one that watches a shared Ctrl-C flag);
/// `on_point` sees each point as soon as its loop is done (in the order
/// they finish), e.g. to report progress.
pub fn phase_diagram<M, F, P>(
    base: &Scene,
    stairs: &Staircase,
    frequencies: &[f64],
    make_monitor: F,
    on_point: P,
) -> Result<Vec<PhasePoint>>
where
    M: RunMonitor,
    F: Fn(usize) -> M + Sync,
    P: Fn(&PhasePoint) + Sync,
{
    for (k, &f) in frequencies.iter().enumerate() {
        Staircase {
            frequency: f,
            ..*stairs
        }
        .validate()
        .map_err(|e| Error::Scene(format!("frequency {k} ({f} Hz): {e}")))?;
    }
    frequencies
        .par_iter()
        .enumerate()
        .map(|(k, &f)| {
            let mut scene = base.clone();
            scene.run.seed = run_seed(base.run.seed, k);
            let here = Staircase {
                frequency: f,
                ..*stairs
            };
            let mut monitor = make_monitor(k);
            let lp = run_loop(&scene, &here, &mut |_| Ok(()), &mut monitor)?;
            let point = PhasePoint {
                frequency: f,
                seed: scene.run.seed,
                measured: lp.thresholds,
                interrupted: lp.interrupted,
            };
            on_point(&point);
            Ok(point)
        })
        .collect()
}

/// The header of the phase-diagram CSV.
pub const PHASE_HEADER: &str =
    "frequency,seed,e1,e2,nucleation,e1_model,e2_model,e1_over_model,e2_over_model";

/// One row of the phase-diagram CSV (empty cells where the loop shows no
/// threshold).
pub fn phase_row(p: &PhasePoint, model: &ModelThresholds) -> String {
    let cell = |x: Option<f64>| x.map_or(String::new(), |x| format!("{x:?}"));
    format!(
        "{:?},{},{},{},{},{:?},{:?},{},{}",
        p.frequency,
        p.seed,
        cell(p.measured.e1),
        cell(p.measured.e2),
        cell(p.measured.nucleation),
        model.e1,
        model.e2,
        cell(p.measured.e1.map(|e| e / model.e1)),
        cell(p.measured.e2.map(|e| e / model.e2)),
    )
}

/// A monitor that only watches a stop flag.
#[derive(Debug, Clone, Copy)]
pub struct StopFlag<'a>(pub &'a std::sync::atomic::AtomicBool);

impl RunMonitor for StopFlag<'_> {
    fn tick(&mut self, _time: f64, _counters: &Counters) -> bool {
        !self.0.load(std::sync::atomic::Ordering::Relaxed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step(direction: Direction, amplitude: f64, liftoffs: u64, clusters: usize) -> StepMeasure {
        StepMeasure {
            direction,
            amplitude,
            level: amplitude,
            start: 0.0,
            gas_fraction: 0.0,
            clusters: clusters as f64,
            clusters_end: clusters,
            clusters_max: clusters,
            mean_radius: 0.0,
            resting_end: 0,
            liftoffs,
        }
    }

    #[test]
    fn thresholds_of_a_loop() {
        use Direction::*;
        let steps = [
            step(Up, 1.0, 0, 3),
            step(Up, 2.0, 5, 3),
            step(Up, 3.0, 9, 1),
            step(Up, 4.0, 2, 0),
            step(Down, 4.0, 0, 0),
            step(Down, 3.0, 0, 0),
            step(Down, 2.0, 0, 2),
            step(Down, 1.0, 0, 4),
        ];
        let t = Thresholds::of_steps(&steps);
        assert_eq!(t.e1, Some(2.0));
        assert_eq!(t.e2, Some(4.0));
        assert_eq!(t.nucleation, Some(2.0));
    }

    #[test]
    fn staircase_goes_up_and_back() {
        let s = Staircase {
            from: 1.0,
            to: 2.0,
            unit: 1.0,
            steps: 3,
            dwell: 0.5,
            frequency: 40.0,
            samples: 4,
        };
        let a: Vec<f64> = s.amplitudes().iter().map(|x| x.1).collect();
        assert_eq!(a, vec![1.0, 1.5, 2.0, 2.0, 1.5, 1.0]);
        // Levels and start times print as the decimals given.
        let s = Staircase {
            from: 0.8,
            to: 1.2,
            steps: 5,
            dwell: 0.05,
            ..s
        };
        let text: Vec<String> = s.levels().iter().map(|x| format!("{}", x.1)).collect();
        assert_eq!(
            text,
            ["0.8", "0.9", "1", "1.1", "1.2", "1.2", "1.1", "1", "0.9", "0.8"]
        );
        assert_eq!(format!("{}", s.level_spacing()), "0.1");
        assert_eq!(format!("{} {}", s.start(3), s.start(7)), "0.15 0.35");
        assert!(Staircase { steps: 1, ..s }.validate().is_err());
        assert!(Staircase { to: 0.5, ..s }.validate().is_err());
    }
}
