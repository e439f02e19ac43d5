//! Hysteresis loops and the phase diagram: on a small screened scene the
//! loop shows E1 < E2, the measured E1 lies within one step above the
//! analytic E1 of docs/model.md, no cluster survives the model's E2; the phase
//! diagram is the same whatever the number of threads; bad arguments give
//! clear errors.

use edgran::engine::Unmonitored;
use edgran::experiments::hysteresis::{run_loop, Direction, ModelThresholds, Staircase};
use std::path::{Path, PathBuf};

mod common;
use common::{assert_repeatable, edgran, Scratch};

fn input(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/inputs/good")
        .join(name)
}

#[test]
fn loop_of_a_screened_scene_has_e1_below_e2() {
    let scene = edgran::scene::load(&input("hysteresis_small.toml"), &[]).unwrap();
    let model = ModelThresholds::of_scene(&scene);
    // The scene's copper grains: E1 of docs/model.md, E2 = E1 / sqrt(chi_min).
    let e1 = common::e1();
    assert!((model.e1 / e1 - 1.0).abs() < 1e-12);
    assert!((model.e2 / (e1 / 0.5f64.sqrt()) - 1.0).abs() < 1e-12);
    // Steps of 0.1 E1 that do not land on E1 or E2.
    let stairs = Staircase {
        from: 0.85,
        to: 1.65,
        unit: e1,
        steps: 9,
        dwell: 0.2,
        frequency: 40.0,
        samples: 5,
    };
    let lp = run_loop(&scene, &stairs, &mut |_| Ok(()), &mut Unmonitored).unwrap();
    assert!(!lp.interrupted);
    assert_eq!(lp.steps.len(), 18);
    let t = lp.thresholds;
    // The amplitudes of the way up, and the first of them at or above a
    // field.
    let up: Vec<f64> = lp
        .steps
        .iter()
        .filter(|s| s.direction == Direction::Up)
        .map(|s| s.amplitude)
        .collect();
    let first_at_or_above = |field: f64| -> f64 {
        *up.iter()
            .find(|&&a| a >= field)
            .expect("the staircase reaches the field")
    };
    // An isolated grain (the scene has some) lifts in the first half
    // period at E0 >= E1, and no grain lifts below E1: the measured E1 is
    // exactly the first step at or above the analytic E1.
    let measured_e1 = t.e1.expect("grains lift off");
    assert_eq!(measured_e1, first_at_or_above(e1), "analytic E1 {e1}");
    // A grain with n resting neighbours needs E1 / sqrt(chi(n)); with one,
    // chi(1) = 1 - (1 - chi_min) / n_full = 5/6 here. Below that no grain
    // of a cluster can leave, so the clusters at rest at the start (there
    // are some) survive every such step: E2 is at least the first step at
    // or above E1 / sqrt(chi(1)). Every grain, however screened, lifts
    // once E0 >= E1 / sqrt(chi_min): E2 is at most the first step at or
    // above the model's E2.
    let sim = edgran::engine::Simulation::new(&scene).unwrap();
    let state = edgran::output::State::from_simulation(&sim);
    let at_rest = edgran::analysis::state_clusters(&state, scene.cluster_reach());
    assert!(
        edgran::analysis::summarize(&at_rest, 2).clusters > 0,
        "clusters at the start"
    );
    let chi1: f64 = 1.0 - 0.5 / 3.0;
    let measured_e2 = t.e2.expect("the clusters dissolve");
    assert!(
        measured_e2 >= first_at_or_above(e1 / chi1.sqrt()),
        "E2 = {measured_e2} below the threshold of a grain with one neighbour, {}",
        e1 / chi1.sqrt()
    );
    assert!(
        measured_e2 <= first_at_or_above(model.e2),
        "E2 = {measured_e2} above the first step at or above the model's E2 {}",
        model.e2
    );
    // Below E1 nothing moves: the first steps are all solid.
    let first = &lp.steps[0];
    assert_eq!(first.gas_fraction, 0.0);
    assert_eq!(first.liftoffs, 0);
}

#[test]
fn phase_diagram_does_not_depend_on_the_threads() {
    let dir = Scratch::new("threads");
    let scene = input("hysteresis_small.toml");
    let scene = scene.to_str().unwrap();
    let output = assert_repeatable("phase diagram on 1 and 2 threads", |k| {
        let threads = ["1", "2"][k];
        let csv = dir.path(&format!("pd-{threads}.csv")).display().to_string();
        let out = edgran(&[
            "phase-diagram",
            scene,
            "--set",
            "grains.count=40",
            "--fmin",
            "20",
            "--fmax",
            "60",
            "--points",
            "3",
            "--from",
            "0.95",
            "--to",
            "1.55",
            "--steps",
            "4",
            "--dwell",
            "0.1",
            "--samples",
            "2",
            "--e1-units",
            "--threads",
            threads,
            "-o",
            &csv,
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        // Progress: one line a finished frequency.
        let err = String::from_utf8_lossy(&out.stderr);
        for f in ["20", "40", "60"] {
            assert!(
                err.contains(&format!("phase-diagram: {f} Hz done (")),
                "{err}"
            );
        }
        assert!(err.contains("(3 of 3)"), "{err}");
        std::fs::read_to_string(&csv).unwrap()
    });
    let lines: Vec<&str> = output.lines().collect();
    assert_eq!(lines.len(), 4, "{output}");
    assert!(lines[0].starts_with("frequency,seed,e1,e2"));
    // Seeds differ between frequencies.
    let seeds: Vec<&str> = lines[1..]
        .iter()
        .map(|l| l.split(',').nth(1).unwrap())
        .collect();
    assert_ne!(seeds[0], seeds[1]);
}

#[test]
fn hysteresis_writes_its_csv_and_plots() {
    let dir = Scratch::new("files");
    let scene = input("hysteresis_small.toml");
    let (csv, png, svg) = (
        dir.path("loop.csv").display().to_string(),
        dir.path("loop.png").display().to_string(),
        dir.path("loop.svg").display().to_string(),
    );
    for plot in [&png, &svg] {
        let out = edgran(&[
            "hysteresis",
            scene.to_str().unwrap(),
            "--set",
            "grains.count=30",
            "--from",
            "1.5e5",
            "--to",
            "2.5e5",
            "--steps",
            "3",
            "--dwell",
            "0.1",
            "--samples",
            "2",
            "-o",
            &csv,
            "--plot",
            plot,
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("E1 (first lift-off, up)"));
        // Progress: one line a step, as each step ends (a batch log shows it).
        for k in 1..=6 {
            assert!(
                err.contains(&format!("hysteresis: step {k} of 6 (")),
                "{err}"
            );
        }
    }
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(rows.len(), 1 + 6);
    assert!(rows[1].starts_with("up,150000.0,"));
    assert!(rows[6].starts_with("down,150000.0,"));
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
}

/// The isolated grain's lift-off field of docs/model.md, "Lift-off":
/// `kF a^2 E1^2 = m g` with `kF = 4 pi eps0 (zeta3 + 1/6)` and
/// `m = 4/3 pi a^3 rho`, so `E1 = sqrt(rho g a / (3 eps0 (zeta3 + 1/6)))`.
fn exact_e1(radius: f64, density: f64, gravity: f64) -> f64 {
    let (eps0, zeta3) = (8.8541878128e-12, 1.2020569031595942);
    (density * gravity * radius / (3.0 * eps0 * (zeta3 + 1.0 / 6.0))).sqrt()
}

/// Runs the staircase `levels` (in units of the exact E1) on one grain of
/// `scene` and checks that the loop's E1 is the first level at or above 1:
/// a lift-off at the instant a step begins belongs to that step.
fn e1_is_the_first_step_at_or_above_the_exact_e1(
    scene: &str,
    frequency: f64,
    dwell: f64,
    (from, to, steps): (f64, f64, usize),
) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(scene);
    let scene = edgran::scene::load(&path, &["grains.count=1".into()]).unwrap();
    let e1 = exact_e1(
        scene.grains.radius,
        scene.grains.density,
        scene.physics.gravity,
    );
    let levels: Vec<f64> = (0..steps)
        .map(|k| from + (to - from) * k as f64 / (steps - 1) as f64)
        .collect();
    assert!(levels.iter().all(|l| (l - 1.0).abs() > 1e-3), "{levels:?}");
    let want = *levels.iter().find(|&&l| l >= 1.0).unwrap();
    let stairs = Staircase {
        from,
        to,
        unit: e1,
        steps,
        dwell,
        frequency,
        samples: 2,
    };
    let lp = run_loop(&scene, &stairs, &mut |_| Ok(()), &mut Unmonitored).unwrap();
    let got = lp.thresholds.e1.expect("the grain lifts off") / e1;
    assert!(
        (got - want).abs() < 1e-9,
        "{scene:?}: E1 reported at {got} E1, the first step at or above the exact E1 is {want} E1 (steps {levels:?})",
        scene = path.display()
    );
    // The step below the exact E1 records no lift-off at all.
    let below = lp
        .steps
        .iter()
        .filter(|s| s.amplitude < e1)
        .map(|s| s.liftoffs)
        .collect::<Vec<_>>();
    assert!(
        below.iter().all(|&n| n == 0),
        "lift-offs below E1: {below:?}"
    );
}

#[test]
fn e1_is_never_a_step_below_the_model_e1() {
    // DC: the grain, charged at 0.97 E1, lifts off the instant the field
    // jumps to 1.03 E1.
    e1_is_the_first_step_at_or_above_the_exact_e1(
        "data/scenes/dc-shuttle.toml",
        0.0,
        0.2,
        (0.85, 1.15, 6),
    );
    e1_is_the_first_step_at_or_above_the_exact_e1(
        "data/scenes/dc-shuttle.toml",
        0.0,
        0.2,
        (0.9, 1.3, 3),
    );
    // 40 Hz with dwells of 10.24 periods: the jump to 1.03 E1 falls where
    // |sin| = 0.98, above E1, so the grain lifts off at that instant.
    e1_is_the_first_step_at_or_above_the_exact_e1(
        "data/scenes/phase-diagram.toml",
        40.0,
        0.256,
        (0.85, 1.15, 6),
    );
}

#[test]
fn loop_csv_prints_the_decimals_given() {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/dc-shuttle.toml");
    let out = edgran(&[
        "hysteresis",
        scene.to_str().unwrap(),
        "--from",
        "0.8",
        "--to",
        "1.2",
        "--steps",
        "5",
        "--dwell",
        "0.05",
        "--samples",
        "1",
        "--e1-units",
    ]);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{err}");
    let text = String::from_utf8(out.stdout).unwrap();
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let column = |k: usize| rows.iter().map(|r| r[k]).collect::<Vec<_>>();
    // Column 2 is amplitude_e1, column 3 the start time.
    assert_eq!(
        column(2),
        ["0.8", "0.9", "1.0", "1.1", "1.2", "1.2", "1.1", "1.0", "0.9", "0.8"],
        "{text}"
    );
    assert_eq!(
        column(3),
        ["0.0", "0.05", "0.1", "0.15", "0.2", "0.25", "0.3", "0.35", "0.4", "0.45"],
        "{text}"
    );
    assert!(err.contains("10 steps of 0.1 E1, dwell 0.05 s"), "{err}");
}

/// Runs a command that must fail with exit code `code` and a message that
/// contains `want`.
fn fails(args: &[&str], code: i32, want: &str) {
    let out = edgran(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
    assert!(err.contains(want), "{args:?}: {err}");
}

/// The arguments of `edgran hysteresis SCENE --from A --to B --steps N
/// --dwell T`.
fn loop_args<'a>(
    scene: &'a str,
    from: &'a str,
    to: &'a str,
    steps: &'a str,
    dwell: &'a str,
) -> Vec<&'a str> {
    vec![
        "hysteresis",
        scene,
        "--from",
        from,
        "--to",
        to,
        "--steps",
        steps,
        "--dwell",
        dwell,
    ]
}

#[test]
fn bad_arguments_give_clear_errors() {
    let small = input("hysteresis_small.toml");
    let small = small.to_str().unwrap();
    let stairs = [
        "--from", "1e5", "--to", "3e5", "--steps", "3", "--dwell", "0.1",
    ];
    let with = |extra: &[&'static str]| -> Vec<&str> {
        let mut v = vec!["hysteresis", small];
        v.extend_from_slice(&stairs);
        v.extend_from_slice(extra);
        v
    };
    let stairs_of = |from, to, steps, dwell| loop_args(small, from, to, steps, dwell);
    fails(
        &stairs_of("3e5", "1e5", "3", "0.1"),
        1,
        "--to: must be larger than --from",
    );
    fails(
        &stairs_of("1e5", "3e5", "1", "0.1"),
        1,
        "--steps: must be at least 2",
    );
    fails(
        &stairs_of("1e5", "3e5", "3", "0"),
        1,
        "--dwell: must be a positive time",
    );
    fails(
        &with(&["--samples", "0"]),
        1,
        "--samples: must be at least 1",
    );
    fails(&with(&["--frequency=-3"]), 1, "frequency: must be >= 0 Hz");
    fails(
        &with(&["--set", "grains.init=gas"]),
        1,
        "the loop starts from the all-rest state",
    );
    fails(&with(&["--plot", "/tmp/loop.jpg"]), 1, "jpg");
    fails(&["hysteresis", small, "--from", "1e5"], 2, "--to");
    let schedule = input("field_schedule.toml");
    fails(
        &[
            "hysteresis",
            schedule.to_str().unwrap(),
            "--from",
            "1e5",
            "--to",
            "3e5",
            "--steps",
            "3",
            "--dwell",
            "0.1",
        ],
        1,
        "field.schedule: the loop makes its own schedule",
    );
    let pd = |extra: &[&'static str]| -> Vec<&str> {
        let mut v = vec!["phase-diagram", small];
        v.extend_from_slice(&stairs);
        v.extend_from_slice(&["-o", "/tmp/edgran-never-written.csv"]);
        v.extend_from_slice(extra);
        v
    };
    fails(
        &pd(&["--fmin", "50", "--fmax", "10"]),
        1,
        "--fmax: must be >= --fmin",
    );
    fails(
        &pd(&["--fmin", "0"]),
        1,
        "--fmin: must be a positive frequency",
    );
    fails(&pd(&["--points", "0"]), 1, "--points: must be at least 1");
    fails(&pd(&["--threads", "0"]), 1, "--threads: must be at least 1");
    fails(
        &pd(&["--e1-units", "--set", "physics.gravity=0"]),
        1,
        "--e1-units: needs gravity",
    );
}

/// `--from 0.8 --to 1.2` without `--e1-units` is a loop at about 1 V/m,
/// far below the scene's E1 (about 2e5 V/m for 35 um copper, from
/// [`exact_e1`]): the command says so and names `--e1-units`; a loop
/// that reaches above E1 in V/m, or one in units of E1, is not warned of.
#[test]
fn a_loop_below_e1_in_volts_per_metre_is_warned_of() {
    let small = input("hysteresis_small.toml");
    let small = small.to_str().unwrap();
    let e1 = exact_e1(17.5e-6, 8960.0, 9.81);
    let run = |from: &str, to: &str, units: bool| {
        let mut args = loop_args(small, from, to, "2", "0.01");
        args.extend(["--samples", "1"]);
        if units {
            args.push("--e1-units");
        }
        let out = edgran(&args);
        assert!(out.status.success(), "{}", common::stderr(&out));
        common::stderr(&out)
    };
    let below = run("0.8", "1.2", false);
    assert!(below.contains("warning: --to 1.2 V/m is below"), "{below}");
    assert!(below.contains("--e1-units"), "{below}");
    assert!(below.contains(&format!("E1 = {e1:.4e} V/m")), "{below}");
    let above = format!("{}", (1.2 * e1).round());
    assert!(!run("1e5", &above, false).contains("warning:"));
    assert!(!run("0.8", "1.2", true).contains("warning:"));
}
