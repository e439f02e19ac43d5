//! Screening away from its defaults (docs/model.md, "Screening in
//! clusters"; docs/model-extensions.md, section 1): the lift-off instant
//! of a copper grain among heavy resting neighbours is
//! `asin(E1 / (sqrt(chi) E0)) / w` with
//! `chi = 1 - (1 - chi_min) min(S, n_full) / n_full`, `S` the number of
//! neighbours within `(a_i + a_j)(1 + reach)` (step kernel) or the sum of
//! `(sigma / d)^3` over the neighbours within `kernel_range sigma` (dipole
//! kernel, equal radii). Every `S` is counted or summed here over the
//! constructed positions.

use edgran::model::events::EventKind;
use std::f64::consts::PI;
use std::path::PathBuf;

mod common;
use common::{e1, folder as scratch, grains_csv, resting_sized, run_audited, Row, A, HEAVY, RHO};

const F: f64 = 40.0;
const SIGMA: f64 = 2.0 * A;

fn folder(name: &str) -> PathBuf {
    scratch("screening-parameters", name)
}

/// The lift-off instant of a copper grain at `(1 mm, 1 mm)` with heavy
/// resting neighbours at the offsets `around`, screening keys `keys`, in
/// the field `E0 sin(w t)`.
fn liftoff(name: &str, around: &[(f64, f64)], keys: &str, e0: f64) -> f64 {
    let c = 1e-3;
    let mut rows: Vec<Row> = vec![resting_sized(c, c, RHO, A)];
    rows.extend(
        around
            .iter()
            .map(|&(x, y)| resting_sized(c + x, c + y, HEAVY, A)),
    );
    let dir = folder(name);
    std::fs::write(dir.join("grains.csv"), grains_csv(&rows)).unwrap();
    let text = format!(
        "[cell]\ngap = 1.5e-3\nsize = [2e-3, 2e-3]\n\
         [field]\namplitude = {e0:?}\nfrequency = {F:?}\n\
         [grains]\nradius = {A:?}\ndensity = {RHO:?}\ninit = \"file\"\nfile = \"grains.csv\"\n\
         [screening]\nenabled = true\n{keys}\n[run]\nduration = 0.02\n"
    );
    let events = run_audited(&text, name, &dir);
    let lift = events
        .iter()
        .find(|e| e.kind == EventKind::Liftoff && e.grain == 0)
        .expect("the grain lifts");
    assert!(
        events
            .iter()
            .all(|e| e.grain == 0 || e.kind == EventKind::Collision),
        "{name}: a heavy neighbour moved"
    );
    lift.time
}

/// `asin(E1 / (sqrt(chi(S)) E0)) / w`.
fn expected(s: f64, chi_min: f64, n_full: f64, e0: f64) -> f64 {
    let chi = 1.0 - (1.0 - chi_min) * s.min(n_full) / n_full;
    (e1() / (chi.sqrt() * e0)).asin() / (2.0 * PI * F)
}

fn assert_instant(name: &str, t: f64, want: f64) {
    assert!(
        (t - want).abs() <= 1e-12 * want,
        "{name}: lift-off at {t} s, expected {want} s"
    );
}

/// `n` points on a circle of radius `r`, 60 degrees apart from `phase`.
fn ring(r: f64, n: usize, phase: f64) -> Vec<(f64, f64)> {
    (0..n)
        .map(|k| {
            let p = phase + PI / 3.0 * k as f64;
            (r * p.cos(), r * p.sin())
        })
        .collect()
}

#[test]
fn step_kernel_chi_at_other_min_factor_full_neighbors_and_reach() {
    // chi_min = 0.3, n_full = 4, reach = 0.4: a neighbour counts within
    // 2a (1.4) = 2.8 a. Neighbours 1 % inside that count, n = 0..6 (the
    // count saturates at 4), six 1 % outside count nothing, and one
    // inside plus one outside count one.
    let (chi_min, n_full, reach) = (0.3, 4.0, 0.4);
    let keys = format!("min_factor = {chi_min:?}\nfull_neighbors = 4\nreach = {reach:?}");
    let e0 = 2.5 * e1();
    let edge = SIGMA * (1.0 + reach);
    for n in 0..=6 {
        let name = format!("step-{n}");
        let t = liftoff(&name, &ring(0.99 * edge, n, 0.0), &keys, e0);
        assert_instant(&name, t, expected(n as f64, chi_min, n_full, e0));
    }
    let t = liftoff("step-out", &ring(1.01 * edge, 6, 0.0), &keys, e0);
    assert_instant("step-out", t, expected(0.0, chi_min, n_full, e0));
    let pair = [(0.99 * edge, 0.0), (-1.01 * edge, 0.0)];
    let t = liftoff("step-in-out", &pair, &keys, e0);
    assert_instant("step-in-out", t, expected(1.0, chi_min, n_full, e0));
}

/// The sites of a hexagonal lattice of spacing `d` within `radius` of the
/// origin.
fn hexagonal(d: f64, radius: f64) -> Vec<(f64, f64)> {
    let mut sites = Vec::new();
    for j in -10i32..=10 {
        for i in -10i32..=10 {
            let x = d * (i as f64 + 0.5 * j as f64);
            let y = d * 3f64.sqrt() / 2.0 * j as f64;
            if x.hypot(y) <= radius {
                sites.push((x, y));
            }
        }
    }
    sites
}

#[test]
fn dipole_kernel_chi_is_the_lattice_sum_of_the_dipole_weights() {
    // A hexagonal patch of spacing 1.03 sigma and radius 3.5 spacings;
    // range 3.2 contact distances, n_full = 20 and chi_min = 0.2 so that
    // the sum S stays below saturation and every term shows in the
    // lift-off instant. S = sum (sigma / d)^3 over the sites within
    // 3.2 sigma of the grain, for a grain at the centre and one on the
    // rim of the patch.
    let (range, chi_min, n_full) = (3.2, 0.2, 20.0);
    let keys = format!(
        "kernel = \"dipole\"\nkernel_range = {range:?}\nfull_neighbors = 20\n\
         min_factor = {chi_min:?}"
    );
    let e0 = 2.0 * e1();
    let d = 1.03 * SIGMA;
    let patch = hexagonal(d, 3.5 * d + 1e-9);
    for (case, grain) in [("centre", (0.0, 0.0)), ("rim", (3.0 * d, 0.0))] {
        let around: Vec<(f64, f64)> = patch
            .iter()
            .map(|&(x, y)| (x - grain.0, y - grain.1))
            .filter(|&(x, y)| x.hypot(y) > 1e-3 * SIGMA)
            .collect();
        let distances: Vec<f64> = around.iter().map(|&(x, y)| x.hypot(y) / SIGMA).collect();
        assert!(
            distances.iter().all(|r| (r - range).abs() > 1e-3),
            "{case}: a site on the cutoff"
        );
        let s: f64 = distances
            .iter()
            .filter(|&&r| r < range)
            .map(|r| r.powi(-3))
            .sum();
        // The first shell alone gives 6 / 1.03^3 = 5.49 inside the patch.
        assert!(s < n_full && s > 2.0, "{case}: S = {s}");
        let name = format!("dipole-{case}");
        let t = liftoff(&name, &around, &keys, e0);
        assert_instant(&name, t, expected(s, chi_min, n_full, e0));
    }
}
