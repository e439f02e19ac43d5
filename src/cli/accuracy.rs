//! `edgran accuracy`: speed against error of the event-driven engine (at
//! several root tolerances) and the time-stepped integrator (at several
//! steps) on four cases, written as a CSV and a log-log picture.
//!
//! The cases and their references (see [`crate::analysis::accuracy`]):
//!
//! - `single_grain_hits`: the first plate hits of the single-grain scene
//!   against the double-double reference of [`crate::reference`];
//! - `e1_onset`: the lift-off onset amplitude by bisection against the
//!   analytic `E1` of docs/model.md;
//! - `gas`: collision count and mean impact speed of a gas against the
//!   event engine at round-off tolerance, mean and standard error over
//!   seeds;
//! - `chaos`: a grain at 3 E1 and 10 kHz: growth of a `1e-13` change of
//!   `E0` in the plate-hit times, then hit rate and impact-speed
//!   distribution (KS distance) against the event engine at round-off.

use crate::analysis::accuracy::{
    gas_statistics, ks_distance, liftoff_onset, perturbation_growth, plate_hit_errors, plate_hits,
    plate_hits_until_end, reference_plate_hits, wall_time, GasStatistics, Method,
    PerturbationGrowth, PlateHit, SeedMean,
};
use crate::error::{Error, Result};
use crate::output::{write_accuracy_plot, AccuracyPanel, AccuracyPoint};
use crate::reference::{isolated_liftoff_field_dd, SingleGrainReference};
use crate::scene::{self, Scene};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Arguments of `edgran accuracy`.
#[derive(Debug, clap::Args)]
pub struct AccuracyArgs {
    /// Output folder, created if missing: `accuracy.csv`, `accuracy.png`,
    /// `accuracy.svg`, `chaos_growth.csv`, `chaos_fit.csv` (default
    /// `accuracy` in the current folder).
    #[arg(long, value_name = "DIR", default_value = "accuracy")]
    pub out: PathBuf,
    /// The single-grain AC scene (cases `single_grain_hits`, `e1_onset`,
    /// and, at 3 E1 and 10 kHz, `chaos`); default the shipped
    /// `letter-single-grain.toml`, built into the binary.
    #[arg(long, value_name = "SCENE")]
    pub scene: Option<PathBuf>,
    /// The scene the gas is made from (its cell, grains and contacts; the
    /// command sets the count, 3 E1, `init = "gas"` and screening off);
    /// default the shipped `aranson2000-fig5-first-model.toml`, built
    /// into the binary.
    #[arg(long, value_name = "SCENE")]
    pub gas_scene: Option<PathBuf>,
    /// Root tolerances of the event engine, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "0,1e-12,1e-9,1e-6,1e-3")]
    pub tolerances: Vec<f64>,
    /// Time steps of the time-stepped integrator, s, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "1e-4,1e-5,1e-6,1e-7,1e-8"
    )]
    pub dts: Vec<f64>,
    /// Plate hits compared in `single_grain_hits`.
    #[arg(long, default_value_t = 100)]
    pub hits: usize,
    /// Grains of the gas.
    #[arg(long, default_value_t = 1000)]
    pub gas_grains: usize,
    /// Simulated time of each gas run, s.
    #[arg(long, default_value_t = 0.05)]
    pub gas_duration: f64,
    /// Seeds of the gas runs (1..=N).
    #[arg(long, default_value_t = 4)]
    pub gas_seeds: u64,
    /// RMS initial speed component of the gas, m/s.
    #[arg(long, default_value_t = 0.1)]
    pub gas_speed: f64,
    /// Time steps below this are not run on the gas (too slow), s.
    #[arg(long, default_value_t = 1e-7)]
    pub gas_min_dt: f64,
    /// Plate hits followed in the chaos growth measurement.
    #[arg(long, default_value_t = 200)]
    pub chaos_hits: usize,
    /// Simulated time of the chaos statistics runs, s.
    #[arg(long, default_value_t = 1.0)]
    pub chaos_duration: f64,
}

/// The default single-grain scene, as shipped.
const SINGLE_GRAIN_SCENE: (&str, &str) = (
    "letter-single-grain.toml",
    include_str!("../../data/scenes/letter-single-grain.toml"),
);

/// The default scene of the gas, as shipped.
const GAS_SCENE: (&str, &str) = (
    "aranson2000-fig5-first-model.toml",
    include_str!("../../data/scenes/aranson2000-fig5-first-model.toml"),
);

/// The scene in `path` with `overrides`, or the built-in `default` (its
/// name and text) when no path is given.
fn load_scene(path: Option<&Path>, default: (&str, &str), overrides: &[String]) -> Result<Scene> {
    match path {
        Some(path) => scene::load(path, overrides),
        None => scene::from_toml_str(
            default.1,
            &format!("{} (built in)", default.0),
            Path::new("."),
            overrides,
        ),
    }
}

/// One row of `accuracy.csv`.
struct Row {
    method: String,
    knob_name: &'static str,
    knob: f64,
    case: &'static str,
    quantity: &'static str,
    error: f64,
    error_aux: f64,
    error_bar: f64,
    wall_time: f64,
    status: &'static str,
    note: String,
}

/// Header of `accuracy.csv`.
const HEADER: &str =
    "method,knob_name,knob,case,quantity,error,error_aux,error_bar,wall_time_s,status,note";

impl Row {
    fn new(method: &Method, case: &'static str, quantity: &'static str) -> Row {
        Row {
            method: method.name().to_string(),
            knob_name: method.knob_name(),
            knob: method.knob(),
            case,
            quantity,
            error: f64::NAN,
            error_aux: f64::NAN,
            error_bar: f64::NAN,
            wall_time: f64::NAN,
            status: "ok",
            note: String::new(),
        }
    }

    fn failed(mut self, e: &Error) -> Row {
        self.status = "failed";
        self.note = e.to_string();
        self
    }

    fn csv_line(&self) -> String {
        let note = self.note.replace('"', "'");
        format!(
            "{},{},{:e},{},{},{:e},{:e},{:e},{:.6e},{},\"{}\"",
            self.method,
            self.knob_name,
            self.knob,
            self.case,
            self.quantity,
            self.error,
            self.error_aux,
            self.error_bar,
            self.wall_time,
            self.status,
            note
        )
    }
}

/// Checks the arguments before any work.
fn check(args: &AccuracyArgs) -> Result<Vec<Method>> {
    let bad = |key: &str, why: String| Err(Error::scene(key, why));
    if args.tolerances.is_empty() && args.dts.is_empty() {
        return bad("--tolerances", "no method to measure (and no --dts)".into());
    }
    if args.hits == 0 {
        return bad("--hits", "must be at least 1".into());
    }
    if args.chaos_hits < 10 {
        return bad("--chaos-hits", "must be at least 10 to fit a growth".into());
    }
    for (key, v) in [
        ("--gas-duration", args.gas_duration),
        ("--chaos-duration", args.chaos_duration),
        ("--gas-min-dt", args.gas_min_dt),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return bad(key, format!("must be a positive number, got {v}"));
        }
    }
    if !(args.gas_speed.is_finite() && args.gas_speed >= 0.0) {
        return bad(
            "--gas-speed",
            format!("must be >= 0, got {}", args.gas_speed),
        );
    }
    if args.gas_grains == 0 || args.gas_seeds < 2 {
        return bad(
            "--gas-seeds",
            "the gas needs at least 1 grain and 2 seeds (error bars)".into(),
        );
    }
    let methods: Vec<Method> = args
        .tolerances
        .iter()
        .map(|&root_tolerance| Method::Event { root_tolerance })
        .chain(args.dts.iter().map(|&dt| Method::Timestep { dt }))
        .collect();
    for m in &methods {
        m.validate()?;
    }
    Ok(methods)
}

fn progress(text: &str) {
    eprintln!("accuracy: {text}");
}

/// Case (a): first plate hits against the double-double reference.
fn single_grain_hits(
    scene: &Scene,
    methods: &[Method],
    count: usize,
    rows: &mut Vec<Row>,
) -> Result<()> {
    let (reference, ref_wall) = wall_time(0.05, || reference_plate_hits(scene, count))?;
    if reference.len() < count {
        return Err(Error::scene(
            "run.duration",
            format!(
                "the reference finds only {} plate hits in the scene's duration, {count} asked",
                reference.len()
            ),
        ));
    }
    progress(&format!(
        "single grain: reference {} hits in {ref_wall:.3} s",
        reference.len()
    ));
    let mut r = Row::new(
        &Method::Event {
            root_tolerance: 0.0,
        },
        "single_grain_hits",
        "hit_time_abs_error_s",
    );
    r.method = "reference_dd".into();
    r.knob_name = "none";
    r.error = 0.0;
    r.error_aux = 0.0;
    r.wall_time = ref_wall;
    r.note = "double-double closed form, scan + bisection".into();
    rows.push(r);
    for m in methods {
        let mut row = Row::new(m, "single_grain_hits", "hit_time_abs_error_s");
        match wall_time(0.05, || plate_hits(scene, *m, count)) {
            Ok((hits, wall)) => {
                let e = plate_hit_errors(&hits, &reference);
                row.error = e.max;
                row.error_aux = e.median;
                row.wall_time = wall;
                row.note = format!(
                    "max (error) and median (error_aux) over {} hits; {} kind mismatches",
                    e.compared, e.kind_mismatches
                );
                if e.compared < count {
                    row.status = "short";
                }
            }
            Err(e) => row = row.failed(&e),
        }
        progress(&format!(
            "single grain {} {:e}: max {:e} s, median {:e} s, {:.3e} s wall {}",
            row.method, row.knob, row.error, row.error_aux, row.wall_time, row.note
        ));
        rows.push(row);
    }
    Ok(())
}

/// Case (b): the lift-off onset by bisection against the analytic E1.
fn e1_onset(scene: &Scene, methods: &[Method], rows: &mut Vec<Row>) -> Result<f64> {
    let e1 = isolated_liftoff_field_dd(
        scene.grains.density,
        scene.physics.gravity,
        scene.grains.radius,
    )
    .to_f64();
    let mut scene = scene.clone();
    // Half a period from phase 0 holds one field maximum.
    scene.run.duration = 0.5 / scene.field.frequency;
    for m in methods {
        let mut row = Row::new(m, "e1_onset", "relative_error");
        match wall_time(0.05, || {
            liftoff_onset(&scene, *m, [0.5 * e1, 1.5 * e1], 1e-15)
        }) {
            Ok((onset, wall)) => {
                row.error = (onset.amplitude / e1 - 1.0).abs();
                row.error_aux = onset.amplitude;
                row.wall_time = wall;
                row.note = format!(
                    "onset (error_aux) in V/m, analytic E1 = {e1:e} V/m, {} bisection steps, observation {:e} s",
                    onset.steps, scene.run.duration
                );
            }
            Err(e) => row = row.failed(&e),
        }
        progress(&format!(
            "E1 onset {} {:e}: relative error {:e}, {:.3e} s wall",
            row.method, row.knob, row.error, row.wall_time
        ));
        rows.push(row);
    }
    Ok(e1)
}

/// The gas scene: `base` with `n` grains in a gas at `3 E1`, no screening.
fn gas_scene(args: &AccuracyArgs, e1: f64) -> Result<Scene> {
    let overrides = [
        format!("grains.count={}", args.gas_grains),
        format!("field.amplitude={:?}", 3.0 * e1),
        "screening.enabled=false".to_string(),
        "grains.init=\"gas\"".to_string(),
        format!("grains.speed={:?}", args.gas_speed),
        format!("run.duration={:?}", args.gas_duration),
        "run.snapshots=[]".to_string(),
    ];
    load_scene(args.gas_scene.as_deref(), GAS_SCENE, &overrides)
}

/// A gas quantity's CSV name and how to read it from the statistics.
type GasQuantity = (&'static str, fn(&GasStatistics) -> SeedMean);

/// Case (c): gas statistics over seeds against the event engine at
/// round-off tolerance.
fn gas(args: &AccuracyArgs, e1: f64, methods: &[Method], rows: &mut Vec<Row>) -> Result<()> {
    let scene = gas_scene(args, e1)?;
    let seeds: Vec<u64> = (1..=args.gas_seeds).collect();
    let reference_method = Method::Event {
        root_tolerance: 0.0,
    };
    let (reference, ref_wall) =
        wall_time(0.0, || gas_statistics(&scene, reference_method, &seeds))?;
    progress(&format!(
        "gas reference: {:.1} +- {:.1} collisions, impact speed {:.4e} +- {:.1e} m/s, {:.2} s wall per run",
        reference.collisions.mean,
        reference.collisions.standard_error,
        reference.mean_impact_speed.mean,
        reference.mean_impact_speed.standard_error,
        ref_wall / seeds.len() as f64
    ));
    for m in methods {
        let skip = matches!(*m, Method::Timestep { dt } if dt < args.gas_min_dt);
        let outcome: Result<(GasStatistics, f64)> = if skip {
            Err(Error::Output(String::new()))
        } else if *m == reference_method {
            Ok((reference, ref_wall))
        } else {
            wall_time(0.0, || gas_statistics(&scene, *m, &seeds))
        };
        let quantities: [GasQuantity; 2] = [
            ("collisions", |g| g.collisions),
            ("mean_impact_speed", |g| g.mean_impact_speed),
        ];
        for (quantity, pick) in quantities {
            let mut row = Row::new(m, "gas", quantity);
            match &outcome {
                Ok((stats, wall)) => {
                    let got = pick(stats);
                    let want = pick(&reference);
                    let (d, bar) = if *m == reference_method {
                        (0.0, got.standard_error / got.mean)
                    } else {
                        got.relative_difference(&want)
                    };
                    row.error = d;
                    row.error_bar = bar;
                    row.error_aux = got.mean;
                    row.wall_time = wall / seeds.len() as f64;
                    row.note = format!(
                        "relative difference of the seed mean (error_aux) from the event engine at tolerance 0 ({:e}); {} seeds, {} grains, {:e} s",
                        want.mean, seeds.len(), args.gas_grains, args.gas_duration
                    );
                }
                Err(_) if skip => {
                    row.status = "skipped";
                    row.note = format!("dt below --gas-min-dt {:e} s (too slow)", args.gas_min_dt);
                }
                Err(e) => row = row.failed(e),
            }
            progress(&format!(
                "gas {quantity} {} {:e}: {:e} +- {:e}, {:.3e} s wall {}",
                row.method, row.knob, row.error, row.error_bar, row.wall_time, row.status
            ));
            rows.push(row);
        }
    }
    Ok(())
}

/// The chaos scene: the single-grain scene at `3 E1` and 10 kHz, with a
/// settle speed of 1e-4 m/s (with the shipped 1e-3 the grain settles every
/// few periods and its motion is periodic).
fn chaos_scene(args: &AccuracyArgs, e1: f64, amplitude_factor: f64) -> Result<Scene> {
    let overrides = [
        format!("field.amplitude={:?}", 3.0 * e1 * amplitude_factor),
        "field.frequency=1e4".to_string(),
        "contact.settle_speed=1e-4".to_string(),
        format!("run.duration={:?}", args.chaos_duration),
    ];
    load_scene(args.scene.as_deref(), SINGLE_GRAIN_SCENE, &overrides)
}

/// Relative change of `E0` in the chaos measurement.
const PERTURBATION: f64 = 1e-13;

/// Case (d): perturbation growth, then statistics.
fn chaos(args: &AccuracyArgs, e1: f64, methods: &[Method], rows: &mut Vec<Row>) -> Result<()> {
    let base = chaos_scene(args, e1, 1.0)?;
    let perturbed = chaos_scene(args, e1, 1.0 + PERTURBATION)?;
    let exact = Method::Event {
        root_tolerance: 0.0,
    };
    let [truth, engine, engine_vs_dd] = chaos_growth(args, &base, &perturbed, exact)?;
    chaos_statistics(args, &base, &perturbed, exact, methods, rows)?;
    write_chaos_fit(args, &truth, &engine, &engine_vs_dd)
}

/// The growth of the perturbation of `E0` by hit: the double-double
/// reference against itself perturbed, the event engine (`exact`) against
/// itself perturbed, and the engine against the reference; written to
/// `chaos_growth.csv`.
fn chaos_growth(
    args: &AccuracyArgs,
    base: &Scene,
    perturbed: &Scene,
    exact: Method,
) -> Result<[PerturbationGrowth; 3]> {
    let times = |hits: Vec<PlateHit>| hits.iter().map(|h| h.time).collect::<Vec<f64>>();
    let n = args.chaos_hits;
    let long = |s: &Scene| {
        let mut s = s.clone();
        s.run.duration = 1e3;
        s
    };
    let dd_base = times(reference_plate_hits(&long(base), n)?);
    let dd_perturbed = times(reference_plate_hits(&long(perturbed), n)?);
    let ev_base = times(plate_hits(&long(base), exact, n)?);
    let ev_perturbed = times(plate_hits(&long(perturbed), exact, n)?);
    let truth = perturbation_growth(&dd_base, &dd_perturbed);
    let engine = perturbation_growth(&ev_base, &ev_perturbed);
    let engine_vs_dd = perturbation_growth(&dd_base, &ev_base);
    write_growth(args, &truth, &engine, &engine_vs_dd)?;
    Ok([truth, engine, engine_vs_dd])
}

/// The statistics of plate impacts over the duration, of every method
/// and of the noise floor (the exact engine with `E0` perturbed), against
/// the exact engine: two rows each (impact speeds, hit rate).
fn chaos_statistics(
    args: &AccuracyArgs,
    base: &Scene,
    perturbed: &Scene,
    exact: Method,
    methods: &[Method],
    rows: &mut Vec<Row>,
) -> Result<()> {
    // Statistics over the duration.
    let reference = plate_hits_until_end(base, exact)?;
    let speeds = |h: &[PlateHit]| h.iter().map(|x| x.normal_speed).collect::<Vec<f64>>();
    let ref_speeds = speeds(&reference);
    let rate = |h: &[PlateHit]| h.len() as f64 / args.chaos_duration;
    let ref_rate = rate(&reference);
    let mut record = |method: String, m: &Method, outcome: Result<(Vec<PlateHit>, f64)>| {
        let mut ks = Row::new(m, "chaos", "impact_speed_ks");
        let mut hr = Row::new(m, "chaos", "hit_rate");
        ks.method = method.clone();
        hr.method = method;
        match outcome {
            Ok((hits, wall)) => {
                ks.error = ks_distance(&speeds(&hits), &ref_speeds);
                ks.error_aux = hits.len() as f64;
                ks.wall_time = wall;
                ks.note = format!(
                    "KS distance of plate impact speeds from the event engine at tolerance 0 ({} hits (error_aux) vs {}), {:e} s at 3 E1, 10 kHz",
                    hits.len(), reference.len(), args.chaos_duration
                );
                hr.error = (rate(&hits) / ref_rate - 1.0).abs();
                // Poisson-like counting error of both rates.
                hr.error_bar =
                    (1.0 / hits.len().max(1) as f64 + 1.0 / reference.len() as f64).sqrt();
                hr.error_aux = rate(&hits);
                hr.wall_time = wall;
                hr.note = format!(
                    "relative difference of the hit rate (error_aux, 1/s) from {ref_rate:e} 1/s"
                );
            }
            Err(e) => {
                ks = ks.failed(&e);
                hr = hr.failed(&e);
            }
        }
        progress(&format!(
            "chaos {} {:e}: KS {:.4}, hit rate diff {:.3e}, {:.3e} s wall",
            ks.method, ks.knob, ks.error, hr.error, ks.wall_time
        ));
        rows.push(ks);
        rows.push(hr);
    };
    // The floor: the same method, E0 changed by 1e-13.
    record(
        "noise_floor".into(),
        &exact,
        wall_time(0.05, || plate_hits_until_end(perturbed, exact)),
    );
    for m in methods {
        record(
            m.name().into(),
            m,
            wall_time(0.05, || plate_hits_until_end(base, *m)),
        );
    }
    Ok(())
}

/// `chaos_fit.csv`: the fitted growth rates of the three separations.
fn write_chaos_fit(
    args: &AccuracyArgs,
    truth: &PerturbationGrowth,
    engine: &PerturbationGrowth,
    engine_vs_dd: &PerturbationGrowth,
) -> Result<()> {
    let fit = |g: &PerturbationGrowth, which: &str| -> String {
        let f = |x: Option<crate::analysis::accuracy::GrowthFit>| {
            x.map(|f| format!("{:e},{:e},{}", f.rate, f.rate_error, f.points))
                .unwrap_or_else(|| "NaN,NaN,0".into())
        };
        format!(
            "{which},per_hit,{}\n{which},per_second,{}\n{which},lost_at_hit,{},NaN,0\n{which},mean_interval_s,{:e},NaN,0\n",
            f(g.per_hit),
            f(g.per_second),
            g.lost_at_hit.map_or(-1.0, |k| k as f64),
            g.mean_interval
        )
    };
    let text = format!(
        "series,quantity,value,error,points\n{}{}{}",
        fit(truth, "reference_dd_perturbed"),
        fit(engine, "event_perturbed"),
        fit(engine_vs_dd, "event_vs_reference_dd")
    );
    write_file(&args.out.join("chaos_fit.csv"), &text)?;
    progress(&format!("chaos growth:\n{text}"));
    Ok(())
}

/// `chaos_growth.csv`: the three separations by hit.
fn write_growth(
    args: &AccuracyArgs,
    truth: &PerturbationGrowth,
    engine: &PerturbationGrowth,
    engine_vs_dd: &PerturbationGrowth,
) -> Result<()> {
    let mut text = String::from(
        "hit,t_s,separation_reference_dd_perturbed_s,separation_event_perturbed_s,event_vs_reference_dd_s\n",
    );
    let n = truth
        .separation
        .len()
        .min(engine.separation.len())
        .min(engine_vs_dd.separation.len());
    for k in 0..n {
        text.push_str(&format!(
            "{k},{:?},{:e},{:e},{:e}\n",
            truth.hit_time[k],
            truth.separation[k],
            engine.separation[k],
            engine_vs_dd.separation[k]
        ));
    }
    write_file(&args.out.join("chaos_growth.csv"), &text)
}

fn write_file(path: &Path, text: &str) -> Result<()> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    crate::output::replace_file(path, false, |f| f.write_all(text.as_bytes()).map_err(io))
}

/// The panels' titles and y axes, in order: each panel has its own
/// letter, and the titles give the run's own numbers (`--hits`, the
/// scene's frequency and amplitude, the gas's grains and duration).
fn panel_texts(args: &AccuracyArgs, scene: &Scene, e1: f64) -> [(String, &'static str); 6] {
    let amplitude = scene.field.amplitude / e1;
    let hits = crate::output::counted(args.hits as u64, "plate hit");
    let gas = format!("{} grains, {} s", args.gas_grains, args.gas_duration);
    [
        (
            format!(
                "(a) first {hits}, {} Hz, {amplitude:.2} E1",
                scene.field.frequency
            ),
            "max |t - t_ref| (s)",
        ),
        (
            "(b) lift-off onset by bisection".into(),
            "|E_onset / E1 - 1|",
        ),
        (
            format!("(c) gas ({gas}): collisions"),
            "relative difference",
        ),
        (
            format!("(d) gas ({gas}): mean impact speed"),
            "relative difference",
        ),
        (
            format!(
                "(e) chaos, 3 E1, 10 kHz, {} s: impact speeds",
                args.chaos_duration
            ),
            "KS distance",
        ),
        ("(f) chaos: hit rate".into(), "relative difference"),
    ]
}

/// The case and quantity of each panel, in the order of [`panel_texts`].
const PANEL_ROWS: [(&str, &str); 6] = [
    ("single_grain_hits", "hit_time_abs_error_s"),
    ("e1_onset", "relative_error"),
    ("gas", "collisions"),
    ("gas", "mean_impact_speed"),
    ("chaos", "impact_speed_ks"),
    ("chaos", "hit_rate"),
];

/// The picture's panels from the rows.
fn panels(rows: &[Row], texts: [(String, &'static str); 6]) -> Vec<AccuracyPanel> {
    PANEL_ROWS
        .iter()
        .zip(texts)
        .map(|(&(case, quantity), (title, y))| AccuracyPanel {
            title,
            y_name: y.to_string(),
            points: rows
                .iter()
                .filter(|r| r.case == case && r.quantity == quantity && r.status == "ok")
                .map(|r| AccuracyPoint {
                    method: r.method.clone(),
                    label: if r.method == "noise_floor" {
                        "E0(1+1e-13)".into()
                    } else if r.method == "reference_dd" {
                        "dd".into()
                    } else {
                        format!("{:e}", r.knob)
                    },
                    wall_time: r.wall_time,
                    error: r.error,
                    error_bar: r.error_bar.is_finite().then_some(r.error_bar),
                })
                .collect(),
            missing: rows
                .iter()
                .filter(|r| r.case == case && r.quantity == quantity && r.status != "ok")
                .map(|r| {
                    let mut why: String = r.note.chars().take(60).collect();
                    if r.note.chars().count() > 60 {
                        why.push_str("...");
                    }
                    format!("{} {:e}: {} ({why})", r.method, r.knob, r.status)
                })
                .collect(),
        })
        .collect()
}

/// Runs the study and writes its files.
pub fn run(args: AccuracyArgs) -> Result<()> {
    let methods = check(&args)?;
    super::outputs::check_folder(&args.out)?;
    let mut scene = load_scene(args.scene.as_deref(), SINGLE_GRAIN_SCENE, &[])?;
    // Long enough for the asked hits: the reference says if it is not.
    scene.run.duration = scene.run.duration.max(1.0);
    SingleGrainReference::new(&scene)?;
    let mut rows = Vec::new();
    let csv_path = args.out.join("accuracy.csv");
    let write_rows = |rows: &[Row]| -> Result<()> {
        let mut text = String::from(HEADER);
        text.push('\n');
        for r in rows {
            text.push_str(&r.csv_line());
            text.push('\n');
        }
        write_file(&csv_path, &text)
    };
    // SIGINT and SIGTERM are seen between the cases: the rows of the
    // finished cases stay in the CSV.
    let stop = super::progress::interrupt_flag();
    let check_stop = |rows: &[Row]| -> Result<()> {
        write_rows(rows)?;
        if stop.load(std::sync::atomic::Ordering::Relaxed) {
            return Err(Error::Interrupted(format!(
                "{} holds the {} rows of the finished cases",
                csv_path.display(),
                rows.len()
            )));
        }
        Ok(())
    };
    single_grain_hits(&scene, &methods, args.hits, &mut rows)?;
    check_stop(&rows)?;
    let e1 = e1_onset(&scene, &methods, &mut rows)?;
    check_stop(&rows)?;
    chaos(&args, e1, &methods, &mut rows)?;
    check_stop(&rows)?;
    gas(&args, e1, &methods, &mut rows)?;
    check_stop(&rows)?;
    let panels = panels(&rows, panel_texts(&args, &scene, e1));
    for ext in ["png", "svg"] {
        write_accuracy_plot(&args.out.join(format!("accuracy.{ext}")), &panels, 2)?;
    }
    progress(&format!("wrote {}", args.out.display()));
    Ok(())
}
