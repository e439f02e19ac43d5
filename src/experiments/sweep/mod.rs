//! Parameter sweeps: many independent runs of one scene with some keys
//! varied, on all cores, one CSV row per run (`edgran sweep`, `edgran
//! merge`).
//!
//! Owns the plan of a sweep (which scene each run simulates, with which
//! seed) and its execution on a rayon thread pool. It changes scenes only
//! through the `--set` override path of [`crate::scene`], so every key can be
//! varied and every bad key or value is reported before any run starts; the
//! one key it sets itself is `run.seed` of each run ([`run_seed`]). The
//! physics and the observables stay where they are (engine, output,
//! analysis); nothing here changes a simulation while it runs.
//!
//! - [`grid`]: `--vary` specifications, run numbering, seeds, shards;
//! - [`measure`]: one run and its measurement;
//! - [`table`]: the results file, the reorder buffer, the merge of shards.

pub mod grid;
pub mod measure;
pub mod table;

pub use grid::{run_seed, PlannedRun, Shard, SweepGrid, Vary};
pub use measure::{
    check_window, measure_run, measuring_window, window_samples, RunMeasurement, RunStatus,
};
pub use table::{
    merge_results, parse_results, results_row, scene_content_hash, RowOrder, SweepDescription,
};

use crate::engine::{Counters, RunMonitor};
use crate::error::{Error, Result};
use crate::scene::{self, Scene};
use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::Instant;

/// A sweep whose every grid point has been read and validated.
#[derive(Debug, Clone)]
pub struct PreparedSweep {
    /// The runs.
    pub grid: SweepGrid,
    /// The scene of each grid point (before its seed is set).
    pub scenes: Vec<Scene>,
    /// The heading of the results file.
    pub description: SweepDescription,
}

/// Reads the scene file once and checks it with `sets` and with every grid
/// point of `grid`, so a bad key or value stops the sweep before any run.
///
/// The overrides of a grid point are `sets` followed by its `--vary`
/// values. Errors of the file or of `sets` come as for `edgran run`; an
/// error of a varied key or value names it and the `--vary` option.
pub fn prepare_sweep(path: &Path, sets: &[String], grid: SweepGrid) -> Result<PreparedSweep> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let origin = path.display().to_string();
    let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    // A scene of the sweep: read, overridden, validated, with a sample in
    // its measuring window.
    let load = |overrides: &[String]| {
        let scene = scene::from_toml_str(&text, &origin, &base_dir, overrides)?;
        check_window(&scene).map_err(|e| Error::Scene(format!("{origin}: {e}")))?;
        Ok::<Scene, Error>(scene)
    };
    let content = scene_content_hash(&load(sets)?)?;
    let scenes = (0..grid.point_count())
        .map(|point| {
            let point_sets = grid.point_overrides(point);
            let overrides: Vec<String> = sets.iter().chain(&point_sets).cloned().collect();
            load(&overrides).map_err(|e| {
                let message = e.to_string();
                // Only the varied keys can fail here: `sets` passed above.
                match message.strip_prefix("--set ") {
                    Some(rest) => Error::Scene(format!("--vary {rest}")),
                    None => Error::Scene(format!("--vary {}: {message}", point_sets.join(" "))),
                }
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let description = SweepDescription {
        scene: origin,
        sets: sets.to_vec(),
        varies: grid.varies.iter().map(|v| v.spec.clone()).collect(),
        keys: grid.varies.iter().map(|v| v.key.clone()).collect(),
        seeds: grid.seeds,
        runs: grid.run_count(),
        content,
    };
    Ok(PreparedSweep {
        grid,
        scenes,
        description,
    })
}

impl PreparedSweep {
    /// The scene of a run: its grid point's scene with `run.seed` replaced
    /// by [`run_seed`] of the point's seed and the run index.
    pub fn run_scene(&self, run: &PlannedRun) -> Scene {
        let mut scene = self.scenes[run.point].clone();
        scene.run.seed = run_seed(scene.run.seed, run.index);
        scene
    }

    /// `--vary` assignments and seed of a run, for messages.
    fn run_label(&self, run: &PlannedRun) -> String {
        let mut parts = self.grid.point_overrides(run.point);
        parts.push(format!("run.seed={}", self.run_scene(run).run.seed));
        format!("run {} ({})", run.index, parts.join(", "))
    }
}

/// How a sweep ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepEnd {
    /// Every run of the shard is written.
    Completed,
    /// Stopped early; the file holds the first rows.
    Interrupted,
}

/// What [`run_sweep`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepReport {
    /// How it ended.
    pub end: SweepEnd,
    /// Rows written.
    pub written: usize,
    /// Runs in the shard.
    pub planned: usize,
    /// Summed wall time of the finished runs, s (not in the file).
    pub run_wall_time: f64,
}

/// Stops a run when the flag is raised.
struct StopFlag<'a>(&'a AtomicBool);

impl RunMonitor for StopFlag<'_> {
    fn tick(&mut self, _time: f64, _counters: &Counters) -> bool {
        !self.0.load(Ordering::Relaxed)
    }
}

/// A run done: its position among the runs of the shard, its outcome and
/// its wall time, s.
type FinishedRun = (usize, Result<RunStatus>, f64);

/// The worker threads: `jobs` of them, or one per core when `None`.
fn worker_pool(jobs: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = jobs {
        builder = builder.num_threads(n);
    }
    builder
        .build()
        .map_err(|e| Error::Output(format!("cannot start the worker threads: {e}")))
}

/// One worker: claims the next run in index order and measures it, until
/// the runs are all claimed, `stop` is raised or the collector has gone.
fn claim_runs(
    sweep: &PreparedSweep,
    runs: &[PlannedRun],
    next: &AtomicUsize,
    stop: &AtomicBool,
    sender: &mpsc::Sender<FinishedRun>,
) {
    loop {
        let position = next.fetch_add(1, Ordering::Relaxed);
        if position >= runs.len() || stop.load(Ordering::Relaxed) {
            break;
        }
        let started = Instant::now();
        let outcome = measure_run(&sweep.run_scene(&runs[position]), &mut StopFlag(stop));
        let wall = started.elapsed().as_secs_f64();
        if sender.send((position, outcome, wall)).is_err() {
            break;
        }
    }
}

/// What the collector gathered: the earliest failing run, the first error
/// writing a row, and the wall time of the completed runs, s.
struct Collected {
    failure: Option<(usize, Error)>,
    write_error: Option<Error>,
    run_wall_time: f64,
}

/// Receives the finished runs and writes each row in order; a failing run
/// or a failed write raises `stop`.
fn collect_runs<W: Write>(
    sweep: &PreparedSweep,
    runs: &[PlannedRun],
    receiver: mpsc::Receiver<FinishedRun>,
    rows: &mut RowOrder<W>,
    stop: &AtomicBool,
    on_done: &mut dyn FnMut(usize, f64),
) -> Collected {
    let mut failure: Option<(usize, Error)> = None;
    let mut write_error: Option<Error> = None;
    let mut run_wall_time = 0.0;
    for (position, outcome, wall) in receiver {
        let run = &runs[position];
        match outcome {
            Ok(RunStatus::Completed(m)) => {
                run_wall_time += wall;
                let scene_seed = sweep.run_scene(run).run.seed;
                let values = sweep.grid.point_values(run.point);
                let row = results_row(run, scene_seed, &values, &m);
                if let Err(e) = rows.add(position, row) {
                    stop.store(true, Ordering::Relaxed);
                    write_error.get_or_insert(e);
                }
                on_done(run.index, wall);
            }
            Ok(RunStatus::Interrupted) => {}
            Err(e) => {
                stop.store(true, Ordering::Relaxed);
                if failure.as_ref().is_none_or(|(p, _)| position < *p) {
                    failure = Some((position, e));
                }
            }
        }
    }
    Collected {
        failure,
        write_error,
        run_wall_time,
    }
}

/// Runs the runs of `shard` on `jobs` threads (all cores when `None`) and
/// writes the results file to `out`, each row as soon as it and all
/// earlier rows are done.
///
/// Workers claim runs in index order, so the rows waiting in the reorder
/// buffer are few. Raising `stop` (Ctrl-C) interrupts the runs in flight;
/// the rows written stay valid. A failing run stops the sweep with an error
/// naming the run and its parameters. `on_done(index, wall_seconds)` is
/// called on this thread after every finished run (progress display).
pub fn run_sweep<W: Write>(
    sweep: &PreparedSweep,
    shard: Shard,
    jobs: Option<usize>,
    out: W,
    stop: &AtomicBool,
    on_done: &mut dyn FnMut(usize, f64),
) -> Result<SweepReport> {
    let runs: Vec<PlannedRun> = (0..sweep.grid.run_count())
        .filter(|&k| shard.holds(k))
        .map(|k| sweep.grid.run(k))
        .collect();
    let pool = worker_pool(jobs)?;
    let mut rows = RowOrder::new(out, &sweep.description.heading())?;
    let next = AtomicUsize::new(0);
    let (sender, receiver) = mpsc::channel::<FinishedRun>();
    let Collected {
        failure,
        write_error,
        run_wall_time,
    } = std::thread::scope(|scope| {
        scope.spawn(|| {
            pool.broadcast(|_| {
                let sender = sender.clone();
                claim_runs(sweep, &runs, &next, stop, &sender);
            });
            drop(sender);
        });
        collect_runs(sweep, &runs, receiver, &mut rows, stop, on_done)
    });
    if let Some(e) = write_error {
        return Err(e);
    }
    if let Some((position, e)) = failure {
        return Err(Error::Scene(format!(
            "{}: {e}",
            sweep.run_label(&runs[position])
        )));
    }
    let written = rows.written();
    Ok(SweepReport {
        end: if written == runs.len() {
            SweepEnd::Completed
        } else {
            SweepEnd::Interrupted
        },
        written,
        planned: runs.len(),
        run_wall_time,
    })
}
