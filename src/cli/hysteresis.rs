//! `edgran hysteresis SCENE` and `edgran phase-diagram SCENE`: the shells
//! around [`crate::experiments::hysteresis`] (arguments, files, Ctrl-C).

use crate::error::{Error, Result};
use crate::experiments::hysteresis::{
    frequencies, loop_row, phase_diagram, phase_row, run_loop, ModelThresholds, Staircase,
    StopFlag, LOOP_HEADER, PHASE_HEADER,
};
use crate::output::counted;
use crate::output::hysteresis_plot::{write_loop_plot, write_phase_diagram_plot};
use crate::output::picture::ImageFormat;
use crate::scene::{self, Scene};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The staircase options shared by both commands.
#[derive(Debug, clap::Args)]
pub struct StairArgs {
    /// The scene file (TOML); its grains must start at rest.
    pub scene: PathBuf,
    /// Override a scene key, e.g. `--set grains.count=200` (repeatable).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    pub set: Vec<String>,
    /// Lowest amplitude, V/m (in units of E1 with `--e1-units`).
    #[arg(long, value_name = "A")]
    pub from: f64,
    /// Highest amplitude, V/m (in units of E1 with `--e1-units`).
    #[arg(long, value_name = "B")]
    pub to: f64,
    /// Number of amplitudes each way, `from` to `to` inclusive.
    #[arg(long, value_name = "N")]
    pub steps: usize,
    /// Time at each amplitude, s.
    #[arg(long, value_name = "T")]
    pub dwell: f64,
    /// States sampled over the second half of each dwell.
    #[arg(long, value_name = "K", default_value_t = 10)]
    pub samples: usize,
    /// `--from` and `--to` are multiples of the isolated grain's lift-off
    /// field E1 of the scene's grains (docs/model.md).
    #[arg(long)]
    pub e1_units: bool,
}

impl StairArgs {
    /// The scene, its model thresholds and the staircase at `frequency`
    /// (default: the scene's).
    fn resolve(&self, frequency: Option<f64>) -> Result<(Scene, ModelThresholds, Staircase)> {
        let scene = scene::load(&self.scene, &self.set)?;
        let model = ModelThresholds::of_scene(&scene);
        let unit = if self.e1_units {
            if !(model.e1 > 0.0 && model.e1.is_finite()) {
                return Err(Error::scene(
                    "--e1-units",
                    "needs gravity (physics.gravity > 0): without it E1 is 0",
                ));
            }
            model.e1
        } else {
            warn_below_e1(self.to, model.e1);
            1.0
        };
        let stairs = Staircase {
            from: self.from,
            to: self.to,
            unit,
            steps: self.steps,
            dwell: self.dwell,
            frequency: frequency.unwrap_or(scene.field.frequency),
            samples: self.samples,
        };
        stairs.validate()?;
        Ok((scene, model, stairs))
    }
}

/// Warns when the highest amplitude `to`, in V/m, is below the isolated
/// grain's lift-off field `e1`: screening only raises a grain's threshold,
/// so such a loop lifts nothing (unless a scattered threshold reaches
/// below E1), and `--from 0.8 --to 1.2` was most likely meant in units of
/// E1.
fn warn_below_e1(to: f64, e1: f64) {
    if e1 > 0.0 && to < e1 {
        eprintln!(
            "warning: --to {to} V/m is below the lift-off field of an isolated grain, \
             E1 = {e1:.4e} V/m: no grain lifts unless a scattered threshold reaches below E1; \
             for amplitudes in units of E1 give --e1-units"
        );
    }
}

/// Arguments of `edgran hysteresis`.
#[derive(Debug, clap::Args)]
pub struct HysteresisArgs {
    /// The scene and the staircase.
    #[command(flatten)]
    pub stairs: StairArgs,
    /// Field frequency, Hz (default: the scene's `field.frequency`).
    #[arg(long, value_name = "F")]
    pub frequency: Option<f64>,
    /// Write one CSV row per step here (default: standard output).
    #[arg(short = 'o', long, value_name = "PATH")]
    pub output: Option<PathBuf>,
    /// Draw the gas fraction against E0 (PNG or SVG by the extension;
    /// repeatable).
    #[arg(long, value_name = "PATH")]
    pub plot: Vec<PathBuf>,
}

/// Arguments of `edgran phase-diagram`.
#[derive(Debug, clap::Args)]
pub struct PhaseDiagramArgs {
    /// The scene and the staircase run at every frequency.
    #[command(flatten)]
    pub stairs: StairArgs,
    /// Lowest frequency, Hz.
    #[arg(long, value_name = "F", default_value_t = 5.0)]
    pub fmin: f64,
    /// Highest frequency, Hz.
    #[arg(long, value_name = "F", default_value_t = 250.0)]
    pub fmax: f64,
    /// Number of frequencies, evenly from `fmin` to `fmax`.
    #[arg(long, value_name = "K", default_value_t = 10)]
    pub points: usize,
    /// Threads (default: all cores); the output does not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Write one CSV row per frequency here.
    #[arg(short = 'o', long, value_name = "PATH")]
    pub output: PathBuf,
    /// Draw the phase diagram (PNG or SVG by the extension; repeatable).
    #[arg(long, value_name = "PATH")]
    pub plot: Vec<PathBuf>,
}

fn create(path: &Path) -> Result<std::io::BufWriter<std::fs::File>> {
    std::fs::File::create(path)
        .map(std::io::BufWriter::new)
        .map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })
}

fn io_error(e: std::io::Error) -> Error {
    Error::Output(e.to_string())
}

fn field_text(e: Option<f64>, e1: f64) -> String {
    match e {
        Some(e) => format!("{e:.6e} V/m ({:.4} E1)", e / e1),
        None => "not reached".into(),
    }
}

/// Runs `edgran hysteresis`.
pub fn run_hysteresis(args: HysteresisArgs) -> Result<()> {
    let (scene, model, stairs) = args.stairs.resolve(args.frequency)?;
    for p in &args.plot {
        ImageFormat::from_path(p)?;
    }
    super::outputs::check_files(args.output.iter().chain(&args.plot).map(PathBuf::as_path))?;
    let mut out: Box<dyn Write> = match &args.output {
        Some(p) => Box::new(create(p)?),
        None => Box::new(std::io::stdout()),
    };
    writeln!(out, "{LOOP_HEADER}").map_err(io_error)?;
    let stop = super::progress::interrupt_flag();
    let total = stairs.levels().len();
    let started = std::time::Instant::now();
    let mut done = 0;
    let unit = if args.stairs.e1_units { " E1" } else { " V/m" };
    let lp = run_loop(
        &scene,
        &stairs,
        &mut |step| {
            done += 1;
            // One line a step, so that a batch job's log shows it too.
            eprintln!(
                "hysteresis: step {done} of {total} ({} {}{unit}): gas {:.3}, {:.1} clusters, {}; {:.1} s wall",
                step.direction.name(),
                step.level,
                step.gas_fraction,
                step.clusters,
                counted(step.liftoffs, "lift-off"),
                started.elapsed().as_secs_f64()
            );
            writeln!(out, "{}", loop_row(step, &stairs, model.e1))
                .and_then(|_| out.flush())
                .map_err(io_error)
        },
        &mut StopFlag(&stop),
    )?;
    out.flush().map_err(io_error)?;
    let t = &lp.thresholds;
    let spacing = if args.stairs.e1_units {
        format!("{} E1", stairs.level_spacing())
    } else {
        format!("{} V/m", stairs.level_spacing())
    };
    eprintln!(
        "hysteresis loop at f = {} Hz, {} steps of {spacing}, dwell {} s{}",
        stairs.frequency,
        lp.steps.len(),
        stairs.dwell,
        if lp.interrupted { " (interrupted)" } else { "" }
    );
    eprintln!(
        "E1 (first lift-off, up):          {}",
        field_text(t.e1, model.e1)
    );
    eprintln!(
        "E2 (last cluster dissolves, up):  {}",
        field_text(t.e2, model.e1)
    );
    eprintln!(
        "clusters nucleate (down):         {}",
        field_text(t.nucleation, model.e1)
    );
    eprintln!(
        "model: E1 = {:.6e} V/m, E2 = E1/sqrt(chi_min) = {:.6e} V/m",
        model.e1, model.e2
    );
    for p in &args.plot {
        write_loop_plot(p, &lp, &model, &scene.medium.caption())?;
    }
    if lp.interrupted {
        return Err(Error::Interrupted(format!(
            "the loop stopped after {} whole steps",
            lp.steps.len()
        )));
    }
    Ok(())
}

/// `1 frequency`, `3 frequencies`.
fn frequencies_text(n: usize) -> String {
    if n == 1 {
        "1 frequency".into()
    } else {
        format!("{n} frequencies")
    }
}

/// Runs `edgran phase-diagram`.
pub fn run_phase_diagram(args: PhaseDiagramArgs) -> Result<()> {
    let (scene, model, stairs) = args.stairs.resolve(Some(args.fmin))?;
    if !(args.fmin.is_finite() && args.fmin > 0.0) {
        return Err(Error::scene(
            "--fmin",
            format!("must be a positive frequency in Hz, got {}", args.fmin),
        ));
    }
    if !(args.fmax.is_finite() && args.fmax >= args.fmin) {
        return Err(Error::scene(
            "--fmax",
            format!("must be >= --fmin ({} Hz), got {}", args.fmin, args.fmax),
        ));
    }
    if args.points == 0 {
        return Err(Error::scene("--points", "must be at least 1, got 0"));
    }
    if args.threads == Some(0) {
        return Err(Error::scene("--threads", "must be at least 1, got 0"));
    }
    for p in &args.plot {
        ImageFormat::from_path(p)?;
    }
    super::outputs::check_files(
        std::iter::once(&args.output)
            .chain(&args.plot)
            .map(PathBuf::as_path),
    )?;
    let mut out = create(&args.output)?;
    let freqs = frequencies(args.fmin, args.fmax, args.points);
    let stop = super::progress::interrupt_flag();
    let started = std::time::Instant::now();
    let finished = std::sync::atomic::AtomicUsize::new(0);
    let total = freqs.len();
    // One line a finished frequency, so that a batch job's log shows it too.
    let report = |p: &crate::experiments::hysteresis::PhasePoint| {
        let k = finished.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        let field =
            |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{:.4} E1", x / model.e1));
        eprintln!(
            "phase-diagram: {} Hz done ({k} of {total}){}: E1 {}, E2 {}; {:.1} s wall",
            p.frequency,
            if p.interrupted { ", interrupted" } else { "" },
            field(p.measured.e1),
            field(p.measured.e2),
            started.elapsed().as_secs_f64()
        );
    };
    let work = || phase_diagram(&scene, &stairs, &freqs, |_| StopFlag(&stop), report);
    let points = match args.threads {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| Error::Output(format!("thread pool: {e}")))?
            .install(work)?,
        None => work()?,
    };
    let done: Vec<_> = points.into_iter().filter(|p| !p.interrupted).collect();
    writeln!(out, "{PHASE_HEADER}").map_err(io_error)?;
    for p in &done {
        writeln!(out, "{}", phase_row(p, &model)).map_err(io_error)?;
    }
    out.flush().map_err(io_error)?;
    eprintln!(
        "phase diagram: {} from {} to {} Hz; model E1 = {:.6e} V/m, E2 = {:.6e} V/m",
        frequencies_text(done.len()),
        args.fmin,
        args.fmax,
        model.e1,
        model.e2
    );
    for p in &args.plot {
        write_phase_diagram_plot(p, &done, &model, stairs.range(), &scene.medium.caption())?;
    }
    if done.len() < freqs.len() {
        return Err(Error::Interrupted(format!(
            "{} holds {} of {}",
            args.output.display(),
            frequencies_text(done.len()),
            freqs.len()
        )));
    }
    Ok(())
}
