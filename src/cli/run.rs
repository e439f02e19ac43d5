//! `edgran run SCENE.toml`.

use crate::engine::{Counters, RunEnd, RunMonitor};
use crate::error::{Error, Result};
use crate::output::{EventFilter, EventSink, RunFacts, SeriesWriter, SnapshotWriter, Statistics};
use crate::reference::timestep::{build_integrator, IntegratorKind};
use crate::scene::{self, Walls};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Arguments of `edgran run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Override a scene key, e.g. `--set field.amplitude=3e5` (repeatable).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    pub set: Vec<String>,
    /// Write the event stream to this CSV file (`-` for standard output);
    /// a name ending in `.gz` writes it gzip-compressed, `.zst`
    /// Zstandard-compressed (pandas reads both as they are).
    #[arg(long, value_name = "PATH")]
    pub events: Option<PathBuf>,
    /// With `--events`: keep only the rows of these kinds, comma-separated
    /// (`liftoff`, `bottom`, `settle`, `top`, `collision`).
    #[arg(long, value_name = "KIND,...", requires = "events")]
    pub kinds: Option<String>,
    /// With `--events`: keep only the rows of these grains (column `i`),
    /// comma-separated indices and inclusive ranges, e.g. `0-99,200`.
    #[arg(long, value_name = "I,J-K,...", requires = "events")]
    pub grains: Option<String>,
    /// Simulated duration, s (overrides `run.duration`).
    #[arg(long, value_name = "T")]
    pub duration: Option<f64>,
    /// Seed (overrides `run.seed`).
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,
    /// Also write the summary to this file (`.json`, else CSV).
    #[arg(long, value_name = "PATH")]
    pub summary: Option<PathBuf>,
    /// Write the time series to this CSV: a row every `run.sample_interval`
    /// (clusters, resting and flying grains, current, energy, collisions).
    #[arg(long, value_name = "PATH")]
    pub series: Option<PathBuf>,
    /// Folder for the snapshots at `run.snapshots` (state CSV, XYZ frame,
    /// PNG and SVG top views); default `snapshots`.
    #[arg(long, value_name = "DIR")]
    pub snapshots: Option<PathBuf>,
    /// Check after every event that no grains overlap and all are inside the
    /// gap (slower).
    #[arg(long)]
    pub audit: bool,
    /// `event` (exact, default) or `timestep` (fixed-step soft-contact
    /// reference for comparisons; needs `--dt`).
    #[arg(long, value_enum, default_value_t = IntegratorKind::Event)]
    pub integrator: IntegratorKind,
    /// Time step of `--integrator timestep`, s.
    #[arg(long, value_name = "DT")]
    pub dt: Option<f64>,
    /// Contact duration of `--integrator timestep` in steps (default 20).
    #[arg(long, value_name = "N")]
    pub contact_steps: Option<f64>,
    /// Write a checkpoint of the whole run to this file at its end, on
    /// SIGINT or SIGTERM, and every `--checkpoint-every` seconds; `edgran
    /// resume PATH` continues it bit for bit (docs/long-runs.md).
    #[arg(long, value_name = "PATH")]
    pub checkpoint: Option<PathBuf>,
    /// Also write the checkpoint every T seconds of wall time (needs
    /// `--checkpoint`).
    #[arg(long, value_name = "T", requires = "checkpoint")]
    pub checkpoint_every: Option<f64>,
}

/// Progress bar, the flag of SIGINT and SIGTERM, and the clock of the
/// periodic checkpoints.
pub(super) struct Monitor {
    stop: Arc<AtomicBool>,
    pub(super) bar: Option<indicatif::ProgressBar>,
    duration: f64,
    /// Wall seconds between checkpoints, when periodic ones are asked.
    checkpoint_every: Option<f64>,
    /// Since the last checkpoint.
    last_checkpoint: Instant,
}

impl RunMonitor for Monitor {
    fn tick(&mut self, time: f64, _counters: &Counters) -> bool {
        if let Some(bar) = &self.bar {
            bar.set_position((time / self.duration * 1000.0) as u64);
        }
        let due = self
            .checkpoint_every
            .is_some_and(|every| self.last_checkpoint.elapsed().as_secs_f64() >= every);
        !(due || self.stop.load(Ordering::Relaxed))
    }
}

impl Monitor {
    /// Asks for a checkpoint every `every` wall seconds from now.
    pub(super) fn checkpoint_every(&mut self, every: Option<f64>) {
        self.checkpoint_every = every;
        self.last_checkpoint = Instant::now();
    }

    /// A checkpoint was written: the next is due `every` seconds later.
    pub(super) fn checkpoint_written(&mut self) {
        self.last_checkpoint = Instant::now();
    }
}

/// `E1` of the scene's main species, `sqrt(m g / (kF a^2))`, to label
/// pictures (none without gravity).
pub(super) fn isolated_liftoff_field(scene: &scene::Scene) -> Option<f64> {
    let g = scene.physics.gravity;
    let a = scene.grains.radius;
    let m = 4.0 / 3.0 * std::f64::consts::PI * a.powi(3) * scene.grains.density;
    (g > 0.0)
        .then(|| (m * g / (crate::model::constants::contact_force_coefficient() * a * a)).sqrt())
}

/// Runs a scene: events to the CSV, summary to stderr (and a file).
pub fn run(args: RunArgs) -> Result<()> {
    let scene = load_scene(&args)?;
    check_outputs(&args, &scene)?;
    if let Some(path) = &args.checkpoint {
        return super::long_run::run_checkpointed(&args, scene, path);
    }
    let mut sim = build_integrator(
        &scene,
        args.integrator,
        args.dt,
        args.contact_steps,
        args.audit,
    )?;
    let duration = scene.run.duration;
    let mut sink = open_events(&args, sim.grain_count(), duration)?;
    let mut monitor = Monitor::start(duration);
    let mut stats = Statistics::default();
    let periodic = scene.cell.walls == Walls::Periodic;
    let ke_start = sim.kinetic_energy_now();
    let started = Instant::now();
    let mut series = open_series(args.series.as_deref(), &scene)?;
    let snapshot_times: Vec<f64> = scene
        .run
        .snapshots
        .iter()
        .copied()
        .filter(|&t| t <= duration)
        .collect();
    let snapshot_writer = open_snapshots(args.snapshots.as_deref(), &scene, &snapshot_times)?;
    let outcome = if series.is_some() || snapshot_writer.is_some() {
        let Some(engine) = sim.as_event_engine() else {
            return Err(Error::scene(
                "--series",
                "series and snapshots are written by the event integrator only",
            ));
        };
        let interval = series.is_some().then(|| scene.run.series_interval());
        super::sampling::run_with_samples(
            engine,
            duration,
            interval,
            &snapshot_times,
            series.as_mut(),
            snapshot_writer.as_ref(),
            &mut (&mut sink, &mut stats),
            &mut monitor,
        )
    } else {
        let mut both = (&mut sink, &mut stats);
        sim.run(&mut both, &mut monitor)
    };
    let wall = started.elapsed().as_secs_f64();
    if let Some(bar) = &monitor.bar {
        bar.finish_and_clear();
    }
    let rows_written = sink.rows();
    // Whatever happened, what was written stays valid (and a compressed
    // stream complete).
    let flushed = sink.finish();
    let end = match outcome {
        Ok(end) => end,
        Err(e) => {
            flushed?;
            return Err(e);
        }
    };
    flushed?;
    let t = sim.time();
    let ke_end = sim.kinetic_energy_now();
    let facts = RunFacts {
        wall_time: wall,
        interrupted: end == RunEnd::Interrupted,
        periodic_kinetic_energy: periodic.then_some(0.5 * (ke_start + ke_end)),
        ..RunFacts::of_scene(&scene, sim.grain_count(), t)
    };
    let summary = stats.summary(facts, sim.counters());
    let mut err = std::io::stderr();
    let _ = err.write_all(summary.to_text().as_bytes());
    if args.kinds.is_some() || args.grains.is_some() {
        let _ = writeln!(
            err,
            "event stream written: {rows_written} rows kept by --kinds/--grains"
        );
    }
    if let Some(path) = &args.summary {
        summary.write(path)?;
    }
    interrupted_error(end, t)
}

/// The error of a run that a signal stopped at `t` (exit 130 or 143), once
/// its rows and summary are written.
pub(super) fn interrupted_error(end: RunEnd, t: f64) -> Result<()> {
    match end {
        RunEnd::Completed => Ok(()),
        RunEnd::Interrupted => Err(Error::Interrupted(format!(
            "stopped at t = {t:?} s; the rows written are whole, the summary is marked interrupted"
        ))),
    }
}

/// The event stream of `--events` with the filter of `--kinds` and
/// `--grains`, or none.
fn open_events(args: &RunArgs, grain_count: usize, duration: f64) -> Result<EventSink> {
    let filter = EventFilter::parse(args.kinds.as_deref(), args.grains.as_deref(), grain_count)?;
    match &args.events {
        None => Ok(EventSink::none()),
        Some(path) => EventSink::open(path, filter, duration),
    }
}

/// Every output of `args` can be written (folders made) before the run:
/// the events, summary and series files, and the snapshot folder when the
/// scene has snapshots within the run.
fn check_outputs(args: &RunArgs, scene: &scene::Scene) -> Result<()> {
    let files = [&args.events, &args.summary, &args.series];
    super::outputs::check_files(files.into_iter().flatten().map(PathBuf::as_path))?;
    if scene.run.snapshots.iter().any(|&t| t <= scene.run.duration) {
        super::outputs::check_folder(args.snapshots.as_deref().unwrap_or(Path::new("snapshots")))?;
    }
    Ok(())
}

/// The scene of `args`, with `--set`, `--duration` and `--seed` applied.
pub(super) fn load_scene(args: &RunArgs) -> Result<scene::Scene> {
    let mut overrides = args.set.clone();
    if let Some(d) = args.duration {
        overrides.push(format!("run.duration={d:?}"));
    }
    if let Some(s) = args.seed {
        overrides.push(format!("run.seed={s}"));
    }
    scene::load(&args.scene, &overrides)
}

impl Monitor {
    /// The progress bar over a run of `duration` simulated seconds, and the
    /// Ctrl-C flag.
    pub(super) fn start(duration: f64) -> Monitor {
        let stop = super::progress::interrupt_flag();
        let bar = super::progress::progress_bar(
            1000,
            "{elapsed_precise} [{bar:40}] {percent}% of simulated time, eta {eta}",
        );
        Monitor {
            stop,
            bar,
            duration,
            checkpoint_every: None,
            last_checkpoint: Instant::now(),
        }
    }
}

/// The writer of `--series`, if asked for.
pub(super) fn open_series(
    path: Option<&Path>,
    scene: &scene::Scene,
) -> Result<Option<SeriesWriter<std::io::BufWriter<std::fs::File>>>> {
    Ok(match path {
        Some(p) => {
            let file = std::fs::File::create(p).map_err(|e| Error::Io {
                path: p.to_path_buf(),
                source: e,
            })?;
            Some(SeriesWriter::new(
                std::io::BufWriter::new(file),
                scene.cluster_reach(),
                scene.analysis.min_cluster,
            )?)
        }
        None => None,
    })
}

/// The writer of the snapshots at `snapshot_times` into `--snapshots`
/// (default `snapshots`), if there are any.
pub(super) fn open_snapshots(
    dir: Option<&Path>,
    scene: &scene::Scene,
    snapshot_times: &[f64],
) -> Result<Option<SnapshotWriter>> {
    Ok(if snapshot_times.is_empty() {
        None
    } else {
        let dir = dir.unwrap_or(Path::new("snapshots"));
        Some(SnapshotWriter::new(
            dir,
            scene.field_schedule(),
            isolated_liftoff_field(scene),
            crate::output::ClusterColours {
                reach: scene.cluster_reach(),
                min_cluster: scene.analysis.min_cluster,
            },
        )?)
    })
}
