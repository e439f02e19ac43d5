//! The scattered lift-off threshold (`screening.threshold_scatter`,
//! docs/model-extensions.md section 7). Expected values are derived here
//! from the logistic law and the lift-off balance.

use edgran::model::events::{EventKind, EventRecord};
use std::f64::consts::PI;

mod common;
use common::{
    assert_repeatable_events, assert_same_events, e1, folder, run_audited, A, EPS0, G, RHO, ZETA3,
};

const F: f64 = 40.0;

/// A square grid of `side * side` copper grains resting `spacing` apart in
/// a cell just large enough, under `E0 sin(2 pi f t)`, with screening on
/// and the extra keys of `[screening]` and `[run]`.
fn grid_run(
    name: &str,
    side: usize,
    spacing: f64,
    e0: f64,
    screening: &str,
    run: &str,
) -> Vec<EventRecord> {
    let at: Vec<(f64, f64)> = (0..side * side)
        .map(|k| {
            (
                spacing * (0.5 + (k % side) as f64),
                spacing * (0.5 + (k / side) as f64),
            )
        })
        .collect();
    run_at(name, &at, spacing * side as f64, e0, screening, run)
}

/// Copper grains resting at the planar positions `at` in an `l x l` cell,
/// otherwise as [`grid_run`].
fn run_at(
    name: &str,
    at: &[(f64, f64)],
    l: f64,
    e0: f64,
    screening: &str,
    run: &str,
) -> Vec<EventRecord> {
    let dir = folder("scatter", name);
    let mut csv = String::from("x,y,z,vx,vy,vz\n");
    for (x, y) in at {
        csv.push_str(&format!("{x:?},{y:?},{A:?},0,0,0\n"));
    }
    std::fs::write(dir.join("grains.csv"), csv).unwrap();
    let text = format!(
        "[cell]\ngap = 1.5e-3\nsize = [{l:?}, {l:?}]\n\
         [field]\namplitude = {e0:?}\nfrequency = {F:?}\n\
         [grains]\nradius = {A:?}\ndensity = {RHO:?}\ninit = \"file\"\nfile = \"grains.csv\"\n\
         [contact]\nplate_restitution = 0.5\ngrain_restitution = 0.8\nsettle_speed = 5e-3\n\
         min_separation_speed = 5e-3\n\
         [screening]\nenabled = true\n{screening}\n[run]\n{run}\n"
    );
    run_audited(&text, name, &dir)
}

/// `P(xi < x)` of the standard logistic distribution.
fn logistic_cdf(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

#[test]
fn an_isolated_grain_lifts_in_a_half_period_with_the_logistic_probability() {
    // 900 isolated grains (10 radii apart: no neighbour within the step
    // kernel's reach), mean threshold E1 above the amplitude E0 = 0.97 E1:
    // without scatter none lifts. With scatter s = 0.02 E1 a grain lifts in
    // a half-period when E1 + s xi < E0, i.e. with probability
    // p = F(-(E1 - E0) / s) = F(-1.5) = 0.182, independently in every
    // half-period. Count, in each of the first four half-periods, the
    // grains that lift for the first time among those that never lifted.
    let (side, spacing) = (30, 10.0 * A);
    let e0 = 0.97 * e1();
    let scale = 0.02;
    let p = logistic_cdf(-(1.0 - 0.97) / scale);
    let half = 1.0 / (2.0 * F);
    let events = grid_run(
        "fraction",
        side,
        spacing,
        e0,
        &format!("threshold_scatter = {scale:?}"),
        &format!("duration = {:?}\nseed = 5", 4.0 * half),
    );
    let n = side * side;
    let mut first = vec![None; n];
    for e in events.iter().filter(|e| e.kind == EventKind::Liftoff) {
        if first[e.grain].is_none() {
            first[e.grain] = Some(e.time);
        }
    }
    let (mut trials, mut lifts) = (0usize, 0usize);
    let mut waiting = n;
    for k in 0..4 {
        let lifted = first
            .iter()
            .flatten()
            .filter(|&&t| (t / half).floor() as usize == k)
            .count();
        trials += waiting;
        lifts += lifted;
        waiting -= lifted;
    }
    let measured = lifts as f64 / trials as f64;
    let sigma = (p * (1.0 - p) / trials as f64).sqrt();
    assert!(
        (measured - p).abs() < 4.0 * sigma,
        "lift fraction {measured} over {trials} half-periods, logistic {p} +- {sigma}"
    );
    // Each first lift-off is the first instant of its half-period at which
    // |E| reaches the grain's threshold: on the rising quarter, and below
    // the amplitude. The flight charge keeps the force continuous: the
    // contact force chi_eff kF a^2 E^2 balances gravity there, so the
    // flight force q E is (kq / kF) m g.
    let kq = 2.0 * PI.powi(3) / 3.0 * EPS0;
    let kf = 4.0 * PI * EPS0 * (ZETA3 + 1.0 / 6.0);
    let m = 4.0 / 3.0 * PI * A.powi(3) * RHO;
    for (i, t) in first.iter().enumerate() {
        let Some(t) = *t else { continue };
        let phase = (2.0 * PI * F * t) % PI;
        assert!(phase <= PI / 2.0 + 1e-9, "grain {i} lifts at phase {phase}");
        let e = e0 * (2.0 * PI * F * t).sin();
        let rec = events
            .iter()
            .find(|r| r.kind == EventKind::Liftoff && r.grain == i)
            .unwrap();
        let ratio = rec.charge * e / (m * G);
        assert!(
            (ratio - kq / kf).abs() < 1e-9,
            "grain {i}: q E / m g = {ratio}, want kq/kF = {}",
            kq / kf
        );
    }
}

#[test]
fn zero_scatter_gives_the_same_events_as_the_omitted_key() {
    // A hundred grains at 1.05 E1 under the dipole kernel, one second:
    // threshold_scatter = 0 must change nothing, event for event.
    let screening = "kernel = \"dipole\"";
    let run = "duration = 1.0\nseed = 3";
    let e0 = 1.05 * e1();
    let omitted = grid_run("omitted", 10, 0.19e-3, e0, screening, run);
    let zero = grid_run(
        "zero",
        10,
        0.19e-3,
        e0,
        &format!("{screening}\nthreshold_scatter = 0.0"),
        run,
    );
    assert!(omitted.len() > 1000);
    assert_same_events(&omitted, &zero);
}

#[test]
fn a_scattered_run_is_reproducible_and_depends_on_the_seed() {
    let screening = "kernel = \"dipole\"\nthreshold_scatter = 0.02";
    let e0 = 1.02 * e1();
    let a = assert_repeatable_events("scattered thresholds, seed 3", |k| {
        let name = format!("seed-3-{k}");
        grid_run(
            &name,
            10,
            0.19e-3,
            e0,
            screening,
            "duration = 0.3\nseed = 3",
        )
    });
    let c = grid_run(
        "seed-c",
        10,
        0.19e-3,
        e0,
        screening,
        "duration = 0.3\nseed = 4",
    );
    assert!(a.len() > 100);
    let differs = a.len() != c.len()
        || a.iter()
            .zip(&c)
            .any(|(x, y)| x.time.to_bits() != y.time.to_bits());
    assert!(differs, "another seed draws other thresholds");
}

#[test]
fn a_grain_whose_neighbour_leaves_is_repredicted_with_its_offset_kept() {
    // Two touching copper grains, S = 1 each: mean threshold
    // E1 / sqrt(1 - 1/12) = 1.0445 E1, below E0 = 1.06 E1. With scatter
    // 0.005 E1 the grain with the lower offset lifts first, at
    // |E| = 1.0445 E1 + 0.005 E1 xi_a; its partner, left with S = 0, has
    // the threshold E1 (1 + 0.005 xi_b), which |E| already exceeds
    // (xi_b < 8.9 but for 1e-4 of draws), so it lifts at the same instant.
    // Kept with S = 1 it would lift later, at its own scattered threshold.
    let e1 = e1();
    let e0 = 1.06 * e1;
    let at = [(1e-3, 1e-3), (1e-3 + 2.0 * A, 1e-3)];
    let events = run_at(
        "pair",
        &at,
        2e-3,
        e0,
        "threshold_scatter = 0.005",
        "duration = 0.0125\nseed = 11",
    );
    let lifts: Vec<&EventRecord> = events
        .iter()
        .filter(|e| e.kind == EventKind::Liftoff)
        .take(2)
        .collect();
    assert_eq!(lifts.len(), 2, "both lift in the first half-period");
    assert_ne!(lifts[0].grain, lifts[1].grain);
    assert_eq!(lifts[0].time.to_bits(), lifts[1].time.to_bits());
    let e = e0 * (2.0 * PI * F * lifts[0].time).sin();
    let mean = e1 / (1.0f64 - 1.0 / 12.0).sqrt();
    assert!(
        e > e1 && e <= e0 * (1.0 + 1e-12),
        "lifts at |E| = {}",
        e / e1
    );
    assert!((e - mean).abs() > 1e-9 * e1, "the threshold is scattered");
    // The second leaves above its threshold: its flight force exceeds the
    // (kq / kF) m g of a grain lifting at its threshold.
    let kq = 2.0 * PI.powi(3) / 3.0 * EPS0;
    let kf = 4.0 * PI * EPS0 * (ZETA3 + 1.0 / 6.0);
    let m = 4.0 / 3.0 * PI * A.powi(3) * RHO;
    assert!((lifts[0].charge * e / (m * G) - kq / kf).abs() < 1e-9);
    assert!(lifts[1].charge * e / (m * G) > kq / kf);
}
