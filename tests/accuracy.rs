//! The accuracy study (issue 6, point 3): the double-double reference
//! against the exact checks of docs/model.md, the event engine against the
//! reference, the lift-off onset bisection against the analytic E1, and
//! the command line's files and errors.

use edgran::analysis::accuracy::{
    liftoff_onset, perturbation_growth, plate_hit_errors, plate_hits, reference_plate_hits, Method,
};
use edgran::model::constants::{charge_coefficient, contact_force_coefficient};

mod common;
use edgran::model::events::EventKind;
use edgran::reference::SingleGrainReference;
use edgran::scene::{self, Scene};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::Command;

fn scene_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data")
        .join("scenes")
        .join(name)
}

fn letter(overrides: &[&str]) -> Scene {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    scene::load(&scene_path("letter-single-grain.toml"), &o).expect("scene")
}

/// docs/model.md: `E1 = sqrt(rho g a / (3 eps0 (zeta3 + 1/6)))` of the
/// scene's grains.
fn model_e1(s: &Scene) -> f64 {
    common::e1_of(s.grains.density, s.grains.radius, s.physics.gravity)
}

#[test]
fn reference_liftoff_and_first_flight_match_model_closed_forms() {
    let s = letter(&[]);
    let (e0, f) = (s.field.amplitude, s.field.frequency);
    let w = 2.0 * PI * f;
    let g = s.physics.gravity;
    let e1 = model_e1(&s);
    let mut reference = SingleGrainReference::new(&s).expect("reference");
    let events = reference.events(1, 1.0);
    // Lift-off from rest at t = 0, phi = 0: t_L = asin(E1 / E0) / (2 pi f).
    assert_eq!(events[0].kind, EventKind::Liftoff);
    let t_l = (e1 / e0).asin() / w;
    let got = events[0].time.to_f64();
    assert!((got / t_l - 1.0).abs() < 1e-14, "t_L {got:e} vs {t_l:e}");
    // First AC flight: height (g / w^2) Z(tau) with
    // Z = kappa [(tau - tau1) cos tau1 - (sin tau - sin tau1)] - (tau - tau1)^2 / 2.
    // At 40 Hz it never reaches the top (f > f_c): it lands where Z = 0.
    let kappa = charge_coefficient() / contact_force_coefficient() * e0 / e1;
    let tau1 = (e1 / e0).asin();
    let z = |tau: f64| {
        kappa * ((tau - tau1) * tau1.cos() - (tau.sin() - tau1.sin())) - 0.5 * (tau - tau1).powi(2)
    };
    let dz = |tau: f64| kappa * (tau1.cos() - tau.cos()) - (tau - tau1);
    assert_eq!(events[1].kind, EventKind::Bottom);
    let t_hit = events[1].time.to_f64();
    // Newton on Z from the reference's landing phase.
    let mut tau = w * t_hit;
    for _ in 0..4 {
        tau -= z(tau) / dz(tau);
    }
    assert!(
        (tau / w - t_hit).abs() < 1e-14 * t_hit,
        "landing {t_hit:e} vs Z root {:e}",
        tau / w
    );
    // Impact speed (g / w) |Z'(tau)|.
    let speed = g / w * dz(tau).abs();
    assert!((events[1].normal_speed / speed - 1.0).abs() < 1e-12);
}

#[test]
fn event_engine_agrees_with_reference_on_first_hits() {
    let s = letter(&[]);
    let want = reference_plate_hits(&s, 60).expect("reference");
    assert_eq!(want.len(), 60);
    let got = plate_hits(
        &s,
        Method::Event {
            root_tolerance: 0.0,
        },
        60,
    )
    .expect("engine");
    let e = plate_hit_errors(&got, &want);
    assert_eq!(e.compared, 60);
    assert_eq!(e.kind_mismatches, 0);
    let last = want.last().unwrap().time;
    assert!(e.max < 1e-12 * last, "max error {:e} s", e.max);
    // A loose tolerance is visibly worse, and bounded by it.
    let loose = plate_hits(
        &s,
        Method::Event {
            root_tolerance: 1e-6,
        },
        60,
    )
    .expect("engine");
    let l = plate_hit_errors(&loose, &want);
    assert!(l.max > 10.0 * e.max && l.max < 1e-4 * last, "{:e}", l.max);
}

#[test]
fn onset_bisection_converges_to_analytic_e1() {
    let mut s = letter(&[]);
    s.run.duration = 0.5 / s.field.frequency;
    let e1 = model_e1(&s);
    let exact = liftoff_onset(
        &s,
        Method::Event {
            root_tolerance: 0.0,
        },
        [0.5 * e1, 1.5 * e1],
        1e-12,
    )
    .expect("onset");
    assert!(
        (exact.amplitude / e1 - 1.0).abs() < 2e-12,
        "{:e}",
        exact.amplitude
    );
    assert!(exact.steps >= 35);
    // The time stepper converges to it as dt shrinks.
    let err = |dt: f64| {
        let o = liftoff_onset(&s, Method::Timestep { dt }, [0.5 * e1, 1.5 * e1], 1e-9).unwrap();
        (o.amplitude / e1 - 1.0).abs()
    };
    let (coarse, fine) = (err(1e-5), err(1e-6));
    assert!(fine < coarse && fine < 1e-4, "{coarse:e} {fine:e}");
}

#[test]
fn perturbed_chaotic_grain_separates_exponentially() {
    // 3 E1, 10 kHz, settle speed 1e-4: irregular hops (issue 6).
    let e1 = model_e1(&letter(&[]));
    let at = |factor: f64| {
        let a = format!("field.amplitude={:?}", 3.0 * e1 * factor);
        letter(&[&a, "field.frequency=1e4", "contact.settle_speed=1e-4"])
    };
    let times = |s: &Scene| {
        reference_plate_hits(s, 30)
            .unwrap()
            .iter()
            .map(|h| h.time)
            .collect::<Vec<f64>>()
    };
    let g = perturbation_growth(&times(&at(1.0)), &times(&at(1.0 + 1e-13)));
    let fit = g.per_hit.expect("a growth fit");
    assert!(fit.rate > 0.5, "rate {} per hit", fit.rate);
    let lost = g.lost_at_hit.expect("identity lost within 30 hits");
    assert!(lost > 3 && lost < 30);
}

#[test]
fn reference_refuses_scenes_it_does_not_model() {
    let two = letter(&["grains.count=2"]);
    let err = SingleGrainReference::new(&two).expect_err("refused");
    assert!(err.to_string().contains("grains.count"), "{err}");
    let dc = letter(&["field.frequency=0.0"]);
    let err = SingleGrainReference::new(&dc).expect_err("refused");
    assert!(err.to_string().contains("field.frequency"), "{err}");
    let s = letter(&[]);
    let err = liftoff_onset(
        &s,
        Method::Event {
            root_tolerance: 0.0,
        },
        [2e5, 1e5],
        1e-9,
    )
    .expect_err("bad bracket");
    assert!(err.to_string().contains("bracket"), "{err}");
    let err = plate_hits(&s, Method::Timestep { dt: -1.0 }, 1).expect_err("bad dt");
    assert!(err.to_string().contains("--dts"), "{err}");
}

fn edgran(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_edgran"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .expect("runs")
}

#[test]
fn command_writes_csv_and_pictures_and_rejects_bad_arguments() {
    let dir = std::env::temp_dir().join(format!("edgran-accuracy-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = dir.to_str().unwrap();
    let small = [
        "accuracy",
        "--out",
        out,
        "--tolerances",
        "0,1e-6",
        "--dts",
        "1e-5",
        "--hits",
        "10",
        "--gas-grains",
        "30",
        "--gas-seeds",
        "2",
        "--gas-duration",
        "0.005",
        "--chaos-hits",
        "20",
        "--chaos-duration",
        "0.01",
    ];
    let run = edgran(&small);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let csv = std::fs::read_to_string(dir.join("accuracy.csv")).expect("csv");
    let mut lines = csv.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("method,knob_name,knob,case"));
    for case in ["single_grain_hits", "e1_onset", "gas", "chaos"] {
        assert!(csv.contains(&format!(",{case},")), "no {case} rows");
    }
    for name in [
        "accuracy.png",
        "accuracy.svg",
        "chaos_growth.csv",
        "chaos_fit.csv",
    ] {
        assert!(std::fs::metadata(dir.join(name)).expect(name).len() > 100);
    }
    let _ = std::fs::remove_dir_all(&dir);
    for (bad, key) in [
        (["--tolerances", "1e-2"], "--tolerances"),
        (["--dts", "0"], "--dts"),
        (["--hits", "0"], "--hits"),
        (["--gas-duration", "0"], "--gas-duration"),
    ] {
        let mut args = vec!["accuracy", "--out", out];
        args.extend(bad);
        let r = edgran(&args);
        assert_eq!(r.status.code(), Some(1), "{bad:?}");
        let msg = String::from_utf8_lossy(&r.stderr);
        assert!(msg.contains(key), "{bad:?}: {msg}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// From a folder outside the repository, without `--out` or `--scene`:
/// the built-in scenes are used, the files land in `./accuracy` there
/// (not in the repository's committed results), and the panel titles
/// carry the run's own numbers, each panel with its own letter.
#[test]
fn command_runs_anywhere_and_titles_its_panels() {
    let dir = std::env::temp_dir().join(format!("edgran-accuracy-cwd-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_edgran"))
        .current_dir(&dir)
        .args([
            "accuracy",
            "--tolerances",
            "0",
            "--dts",
            "1e-5",
            "--hits",
            "7",
            "--gas-grains",
            "20",
            "--gas-seeds",
            "2",
            "--gas-duration",
            "0.004",
            "--chaos-hits",
            "20",
            "--chaos-duration",
            "0.01",
        ])
        .output()
        .expect("runs");
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let svg = std::fs::read_to_string(dir.join("accuracy/accuracy.svg")).expect("svg");
    assert!(
        svg.contains("first 7 plate hits, 40 Hz, 1.50 E1"),
        "--hits and the scene in the title"
    );
    assert!(svg.contains("20 grains, 0.004 s"), "the gas in the titles");
    for letter in ["(a)", "(b)", "(c)", "(d)", "(e)", "(f)"] {
        assert_eq!(svg.matches(letter).count(), 1, "{letter} once");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
