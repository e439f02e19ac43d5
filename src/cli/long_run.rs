//! `edgran run --checkpoint PATH` and `edgran resume PATH`: runs of the
//! event engine that survive their end, SIGINT and SIGTERM
//! (docs/long-runs.md).
//!
//! A checkpoint holds the engine's whole state
//! ([`Simulation::saved_state`]) and what the outputs need to go on as
//! the uninterrupted run would have: the scene, the end and the last
//! pause written (series rows, snapshots), the statistics of the summary,
//! the time series' sums since its last row, the kinetic energy at the
//! start, the wall time so far, and the length of the event and series
//! files when it was written. A resumed run continuing a file it wrote
//! cuts the file back to that length (rows written after a periodic
//! checkpoint by a run then killed hard) and appends; another file gets
//! a header and the continuation.
//!
//! Owns this record and the order of things at a pause; the framing of
//! the file is [`crate::output::checkpoint`].

use super::run::{interrupted_error, Monitor, RunArgs};
use crate::engine::{RunEnd, Simulation};
use crate::error::{Error, Result};
use crate::model::events::EventHandler;
use crate::output::checkpoint::{read_checkpoint, write_checkpoint};
use crate::output::{
    EventCsvWriter, RunFacts, SeriesCarry, SeriesWriter, SnapshotWriter, Statistics, SERIES_HEADER,
};
use crate::reference::timestep::IntegratorKind;
use crate::scene::{Scene, Walls};
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `edgran resume`.
#[derive(Debug, clap::Args)]
pub struct ResumeArgs {
    /// The checkpoint, written by `edgran run --checkpoint` or by an
    /// earlier `resume` (which writes it again, at its end, on SIGINT or
    /// SIGTERM and every `--checkpoint-every` seconds).
    pub checkpoint: PathBuf,
    /// Simulated seconds to run on from the checkpoint's time (default:
    /// on to the end of the run that wrote it).
    #[arg(long, value_name = "T")]
    pub duration: Option<f64>,
    /// Continue the event stream in this CSV: the file the run wrote is
    /// cut back to the checkpoint and continued; another file gets the
    /// header and the continuation (`-` for standard output).
    #[arg(long, value_name = "PATH")]
    pub events: Option<PathBuf>,
    /// Continue the time series in this CSV, as `--events` (the run must
    /// have written a series).
    #[arg(long, value_name = "PATH")]
    pub series: Option<PathBuf>,
    /// Write the summary of the whole run, from `t = 0`, to this file
    /// (`.json`, else CSV).
    #[arg(long, value_name = "PATH")]
    pub summary: Option<PathBuf>,
    /// Folder for the snapshots still to come (default: the run's).
    #[arg(long, value_name = "DIR")]
    pub snapshots: Option<PathBuf>,
    /// Write the new checkpoints to this file instead of over the one
    /// read.
    #[arg(long, value_name = "PATH")]
    pub checkpoint_to: Option<PathBuf>,
    /// Also write the checkpoint every T seconds of wall time.
    #[arg(long, value_name = "T")]
    pub checkpoint_every: Option<f64>,
}

/// Where a file stood when the checkpoint was written.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct FileMark {
    /// The file, absolute.
    path: PathBuf,
    /// Its length, bytes (whole rows).
    bytes: u64,
}

/// The run's record in a checkpoint file. The payload is its length (8
/// bytes, little-endian), the record, then [`Simulation::saved_state`]:
/// the engine's state, the bulk, is not copied into the record.
#[derive(serde::Serialize, serde::Deserialize)]
struct SavedRun {
    /// The scene after `--set`, as TOML.
    scene: String,
    /// The scene file's folder.
    base_dir: PathBuf,
    /// The simulated time the run goes to, s.
    end: f64,
    /// The last pause (series row, snapshot) written, s.
    done_until: f64,
    /// The series' sample interval, s (fixed by the first run).
    series_interval: f64,
    stats: Statistics,
    /// The series' sums since its last row, when a series is written.
    series: Option<SeriesCarry>,
    events: Option<FileMark>,
    series_file: Option<FileMark>,
    snapshots_dir: Option<PathBuf>,
    /// The snapshots' XYZ trajectory (appended to frame by frame).
    trajectory: Option<FileMark>,
    /// Kinetic energy at `t = 0`, J.
    ke_start: f64,
    /// Wall time of the runs so far, s.
    wall_time: f64,
}

/// A run with its outputs, between pauses.
struct LongRun {
    scene: Scene,
    sim: Simulation,
    end: f64,
    done_until: f64,
    series_interval: f64,
    stats: Statistics,
    sink: Sink,
    events_path: Option<PathBuf>,
    series: Option<SeriesWriter<BufWriter<File>>>,
    series_path: Option<PathBuf>,
    snapshots: Option<SnapshotWriter>,
    snapshots_dir: Option<PathBuf>,
    ke_start: f64,
    wall_before: f64,
    started: Instant,
    checkpoint: PathBuf,
}

/// `path` absolute, through its links when it exists.
fn absolute(path: &Path) -> PathBuf {
    std::fs::canonicalize(path)
        .or_else(|_| std::path::absolute(path))
        .unwrap_or_else(|_| path.to_path_buf())
}

/// Checks `--checkpoint-every`.
/// A checkpointed run writes the plain, unfiltered event stream: its
/// resume cuts the file back to the checkpoint's length and appends, which
/// a compressed file does not allow, and a filter would have to be carried
/// in the checkpoint.
fn plain_stream_only(args: &RunArgs) -> Result<()> {
    if args.kinds.is_some() || args.grains.is_some() {
        return Err(Error::Input(
            "--kinds and --grains: not with --checkpoint (a checkpointed run writes the whole \
             event stream; filter it afterwards)"
                .into(),
        ));
    }
    let compressed = args.events.as_deref().is_some_and(|p| {
        let name = p.to_string_lossy();
        name.ends_with(".gz") || name.ends_with(".zst")
    });
    if compressed {
        return Err(Error::Input(
            "--events: a checkpointed run writes a plain CSV (its resume appends to it); \
             compress it afterwards"
                .into(),
        ));
    }
    Ok(())
}

fn check_every(every: Option<f64>) -> Result<()> {
    match every {
        Some(t) if !(t.is_finite() && t > 0.0) => Err(Error::scene(
            "--checkpoint-every",
            format!("must be a positive number of seconds, got {t}"),
        )),
        _ => Ok(()),
    }
}

/// The scene as TOML, checked to read back to the same scene.
fn scene_text(scene: &Scene) -> Result<String> {
    let text = toml::to_string(scene)
        .map_err(|e| Error::Output(format!("cannot write the scene in a checkpoint: {e}")))?;
    let mut back: Scene = toml::from_str(&text)
        .map_err(|e| Error::Output(format!("cannot read back the checkpoint's scene: {e}")))?;
    back.base_dir.clone_from(&scene.base_dir);
    if back != *scene {
        return Err(Error::Output(
            "the scene does not read back the same from a checkpoint".into(),
        ));
    }
    Ok(text)
}

/// `edgran run SCENE --checkpoint PATH`.
pub fn run_checkpointed(args: &RunArgs, scene: Scene, path: &Path) -> Result<()> {
    if args.integrator != IntegratorKind::Event {
        return Err(Error::scene(
            "--checkpoint",
            "is written by the event integrator only (--integrator event)",
        ));
    }
    check_every(args.checkpoint_every)?;
    plain_stream_only(args)?;
    scene_text(&scene)?;
    let mut sim = Simulation::new(&scene)?;
    sim.set_audit(args.audit);
    let end = scene.run.duration;
    let sink = Sink::open(args.events.as_deref())?;
    let events_path = file_sink_path(&sink, args.events.as_deref());
    let series = super::run::open_series(args.series.as_deref(), &scene)?;
    let snapshot_times = snapshot_times(&scene, end);
    let snapshots_dir = (!snapshot_times.is_empty())
        .then(|| absolute(args.snapshots.as_deref().unwrap_or(Path::new("snapshots"))));
    let snapshots = super::run::open_snapshots(snapshots_dir.as_deref(), &scene, &snapshot_times)?;
    let ke_start = sim.kinetic_energy(sim.time());
    let run = LongRun {
        series_interval: scene.run.series_interval(),
        series_path: args.series.as_deref().map(absolute),
        scene,
        sim,
        end,
        done_until: f64::NEG_INFINITY,
        stats: Statistics::default(),
        sink,
        events_path,
        series,
        snapshots,
        snapshots_dir,
        ke_start,
        wall_before: 0.0,
        started: Instant::now(),
        checkpoint: path.to_path_buf(),
    };
    run.go(args.checkpoint_every, args.summary.as_deref())
}

/// `edgran resume PATH`.
pub fn resume(args: ResumeArgs) -> Result<()> {
    check_every(args.checkpoint_every)?;
    let refused = |reason: String| Error::Checkpoint {
        path: args.checkpoint.clone(),
        reason,
    };
    let file = read_checkpoint(&args.checkpoint)?;
    let payload = file.payload();
    let (len, rest) = payload
        .split_first_chunk::<8>()
        .ok_or_else(|| refused("no run record".into()))?;
    let (record, engine) = rest
        .split_at_checked(u64::from_le_bytes(*len) as usize)
        .ok_or_else(|| refused("the run record is cut".into()))?;
    let saved: SavedRun =
        postcard::from_bytes(record).map_err(|e| refused(format!("unreadable run: {e}")))?;
    let mut scene: Scene =
        toml::from_str(&saved.scene).map_err(|e| refused(format!("unreadable scene: {e}")))?;
    scene.base_dir = saved.base_dir.clone();
    let sim = Simulation::from_saved_state(engine)
        .map_err(|e| refused(format!("unreadable engine state: {e}")))?;
    let end = match args.duration {
        Some(t) if !(t.is_finite() && t >= 0.0) => {
            return Err(Error::scene(
                "--duration",
                format!("must be a number of seconds >= 0, got {t}"),
            ))
        }
        Some(t) => sim.time() + t,
        None => saved.end,
    };
    scene.run.duration = end;
    let (sink, events_path) = continued_events(args.events.as_deref(), saved.events.as_ref())?;
    let series = match &args.series {
        Some(p) => Some(continued_series(p, &saved, &scene)?),
        None => None,
    };
    let snapshot_times = snapshot_times(&scene, end);
    let snapshots_dir = args
        .snapshots
        .as_deref()
        .map(absolute)
        .or(saved.snapshots_dir.clone());
    if let Some(mark) = &saved.trajectory {
        // Frames appended after the checkpoint by a run killed hard.
        if std::fs::metadata(&mark.path).is_ok_and(|m| m.len() > mark.bytes) {
            cut_back(&mark.path, mark.bytes)?;
        }
    }
    let snapshots = match (&snapshots_dir, snapshot_times.is_empty()) {
        (Some(dir), false) => super::run::open_snapshots(Some(dir), &scene, &snapshot_times)?,
        _ => None,
    };
    let run = LongRun {
        scene,
        sim,
        end,
        done_until: saved.done_until,
        series_interval: saved.series_interval,
        stats: saved.stats,
        sink,
        events_path,
        series,
        series_path: args.series.as_deref().map(absolute),
        snapshots,
        snapshots_dir,
        ke_start: saved.ke_start,
        wall_before: saved.wall_time,
        started: Instant::now(),
        checkpoint: args.checkpoint_to.unwrap_or(args.checkpoint),
    };
    run.go(args.checkpoint_every, args.summary.as_deref())
}

/// The snapshot times of `scene` up to `end`.
fn snapshot_times(scene: &Scene, end: f64) -> Vec<f64> {
    scene
        .run
        .snapshots
        .iter()
        .copied()
        .filter(|&t| t <= end)
        .collect()
}

/// The absolute path of a sink that writes a file.
fn file_sink_path(sink: &Sink, events: Option<&Path>) -> Option<PathBuf> {
    match sink {
        Sink::File(_) => events.map(absolute),
        _ => None,
    }
}

/// `path` opened to continue at byte `bytes`: cut back to it (rows
/// written after the checkpoint) and positioned there.
fn cut_back(path: &Path, bytes: u64) -> Result<BufWriter<File>> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut file = std::fs::OpenOptions::new()
        .write(true)
        .open(path)
        .map_err(io)?;
    let len = file.metadata().map_err(io)?.len();
    if len < bytes {
        return Err(Error::Input(format!(
            "{}: {len} bytes, shorter than the {bytes} bytes it had at the checkpoint: not the file of this run",
            path.display()
        )));
    }
    file.set_len(bytes).map_err(io)?;
    file.seek(SeekFrom::Start(bytes)).map_err(io)?;
    Ok(BufWriter::with_capacity(1 << 16, file))
}

/// Whether `path` names the file of `mark`.
fn is_marked_file(path: &Path, mark: Option<&FileMark>) -> Option<u64> {
    mark.filter(|m| path.as_os_str() != "-" && absolute(path) == m.path)
        .map(|m| m.bytes)
}

/// The event sink of a resumed run and its file.
fn continued_events(
    events: Option<&Path>,
    mark: Option<&FileMark>,
) -> Result<(Sink, Option<PathBuf>)> {
    let Some(path) = events else {
        return Ok((Sink::None, None));
    };
    match is_marked_file(path, mark) {
        Some(bytes) => Ok((
            Sink::File(EventCsvWriter::continuing(cut_back(path, bytes)?)),
            Some(absolute(path)),
        )),
        None => {
            let sink = Sink::open(Some(path))?;
            let file = file_sink_path(&sink, Some(path));
            Ok((sink, file))
        }
    }
}

/// The series writer of a resumed run writing to `path`.
fn continued_series(
    path: &Path,
    saved: &SavedRun,
    scene: &Scene,
) -> Result<SeriesWriter<BufWriter<File>>> {
    let Some(carry) = saved.series else {
        return Err(Error::scene(
            "--series",
            format!(
                "{}: the checkpoint's run wrote no time series to continue",
                path.display()
            ),
        ));
    };
    let (reach, min_cluster) = (scene.cluster_reach(), scene.analysis.min_cluster);
    match is_marked_file(path, saved.series_file.as_ref()) {
        Some(bytes) => Ok(SeriesWriter::continuing(
            cut_back(path, bytes)?,
            reach,
            min_cluster,
            carry,
        )),
        None => {
            // A new file: the header, then the rows from the interval
            // under way (its sums carried).
            let io = |source| Error::Io {
                path: path.to_path_buf(),
                source,
            };
            let mut out = BufWriter::new(File::create(path).map_err(io)?);
            writeln!(out, "{SERIES_HEADER}").map_err(io)?;
            Ok(SeriesWriter::continuing(out, reach, min_cluster, carry))
        }
    }
}

/// The length of a file being written, once flushed.
fn length_of(file: &File, path: &Path) -> Result<u64> {
    file.metadata()
        .map(|m| m.len())
        .map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })
}

impl LongRun {
    /// Runs to the end (or a signal), writing checkpoints every `every`
    /// wall seconds and at the end, then the summary.
    fn go(mut self, every: Option<f64>, summary: Option<&Path>) -> Result<()> {
        let mut monitor = Monitor::start(self.end);
        monitor.checkpoint_every(every);
        let outcome = self.drive(&mut monitor);
        if let Some(bar) = &monitor.bar {
            bar.finish_and_clear();
        }
        // Whatever happened, what was written stays valid.
        let flushed = self.sink.flush();
        let end = outcome?;
        flushed?;
        self.save()?;
        let t = self.sim.time();
        let facts = RunFacts {
            wall_time: self.wall_time(),
            interrupted: end == RunEnd::Interrupted,
            periodic_kinetic_energy: (self.scene.cell.walls == Walls::Periodic)
                .then_some(0.5 * (self.ke_start + self.sim.kinetic_energy(t))),
            ..RunFacts::of_scene(&self.scene, self.sim.grains().len(), t)
        };
        let summary_text = self.stats.summary(facts, self.sim.counters());
        let _ = std::io::stderr().write_all(summary_text.to_text().as_bytes());
        if let Some(path) = summary {
            summary_text.write(path)?;
        }
        interrupted_error(end, t)
    }

    /// The pauses and segments of the run; a pause for a periodic
    /// checkpoint writes it and goes on.
    fn drive(&mut self, monitor: &mut Monitor) -> Result<RunEnd> {
        let interval = self.series.is_some().then_some(self.series_interval);
        let snapshot_times = match self.snapshots {
            Some(_) => snapshot_times(&self.scene, self.end),
            None => Vec::new(),
        };
        loop {
            let mut handler = (&mut self.sink, &mut self.stats);
            let end = super::sampling::run_samples_after(
                &mut self.sim,
                self.end,
                interval,
                &snapshot_times,
                self.series.as_mut(),
                self.snapshots.as_ref(),
                &mut handler,
                monitor,
                &mut self.done_until,
            )?;
            if end == RunEnd::Interrupted && !super::progress::interrupted() {
                // Not a signal: a periodic checkpoint is due.
                self.sink.flush()?;
                self.save()?;
                monitor.checkpoint_written();
                continue;
            }
            return Ok(end);
        }
    }

    fn wall_time(&self) -> f64 {
        self.wall_before + self.started.elapsed().as_secs_f64()
    }

    /// The length of the snapshots' XYZ trajectory, once it exists.
    fn trajectory_mark(&self) -> Result<Option<FileMark>> {
        let Some(dir) = &self.snapshots_dir else {
            return Ok(None);
        };
        let path = dir.join("trajectory.xyz");
        match std::fs::metadata(&path) {
            Ok(m) => Ok(Some(FileMark {
                path,
                bytes: m.len(),
            })),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(source) => Err(Error::Io { path, source }),
        }
    }

    /// Writes the checkpoint of now (the event file flushed).
    fn save(&mut self) -> Result<()> {
        let events = match (&self.sink, &self.events_path) {
            (Sink::File(w), Some(path)) => Some(FileMark {
                bytes: length_of(w.get_ref().get_ref(), path)?,
                path: path.clone(),
            }),
            _ => None,
        };
        let series_file = match (&mut self.series, &self.series_path) {
            (Some(s), Some(path)) => {
                s.flush()?;
                Some(FileMark {
                    bytes: length_of(s.get_ref().get_ref(), path)?,
                    path: path.clone(),
                })
            }
            _ => None,
        };
        let saved = SavedRun {
            scene: scene_text(&self.scene)?,
            base_dir: self.scene.base_dir.clone(),
            end: self.end,
            done_until: self.done_until,
            series_interval: self.series_interval,
            stats: self.stats.clone(),
            series: self.series.as_ref().map(SeriesWriter::carry),
            events,
            series_file,
            snapshots_dir: self.snapshots_dir.clone(),
            trajectory: self.trajectory_mark()?,
            ke_start: self.ke_start,
            wall_time: self.wall_time(),
        };
        let record = postcard::to_allocvec(&saved)
            .map_err(|e| Error::Output(format!("cannot encode the checkpoint: {e}")))?;
        let engine = self.sim.saved_state()?;
        let len = (record.len() as u64).to_le_bytes();
        write_checkpoint(&self.checkpoint, &[&len, &record, &engine])
    }
}

/// Where a checkpointed run's events go (a plain CSV: its resume cuts
/// the file back and appends).
pub(super) enum Sink {
    /// No `--events`.
    None,
    /// A file.
    File(EventCsvWriter<std::io::BufWriter<std::fs::File>>),
    /// `--events -`.
    Stdout(EventCsvWriter<std::io::BufWriter<std::io::Stdout>>),
}

impl EventHandler for Sink {
    fn on_event(&mut self, e: &crate::model::events::EventRecord) -> Result<()> {
        match self {
            Sink::None => Ok(()),
            Sink::File(w) => w.on_event(e),
            Sink::Stdout(w) => w.on_event(e),
        }
    }
}

impl Sink {
    /// Flushes the rows written so far (whole rows).
    pub(super) fn flush(&mut self) -> Result<()> {
        match self {
            Sink::None => Ok(()),
            Sink::File(w) => w.flush(),
            Sink::Stdout(w) => w.flush(),
        }
    }
}

impl Sink {
    /// The sink of `--events`: none, standard output for `-`, else a file.
    pub(super) fn open(events: Option<&Path>) -> Result<Sink> {
        Ok(match events {
            None => Sink::None,
            Some(p) if p.as_os_str() == "-" => Sink::Stdout(EventCsvWriter::new(
                std::io::BufWriter::with_capacity(1 << 16, std::io::stdout()),
            )?),
            Some(p) => {
                let file = std::fs::File::create(p).map_err(|e| Error::Io {
                    path: p.to_path_buf(),
                    source: e,
                })?;
                Sink::File(EventCsvWriter::new(std::io::BufWriter::with_capacity(
                    1 << 16,
                    file,
                ))?)
            }
        })
    }
}
