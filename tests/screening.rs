//! Screening of the contact charge by resting neighbours (docs/model.md,
//! "Screening in clusters"): thresholds and who stays in a cluster.

use edgran::engine::{Simulation, Unmonitored};
use edgran::model::events::{EventKind, EventRecord};
use std::f64::consts::PI;
use std::path::PathBuf;

mod common;
use common::{
    assert_time, e1, first_liftoff, folder as scratch, run_audited, Events, A, EPS0, HEAVY, RHO,
};

fn folder(name: &str) -> PathBuf {
    scratch("screening", name)
}

/// chi(n) = 1 - (1 - chi_min) min(n, n_full) / n_full with the defaults.
fn chi(n: u32) -> f64 {
    1.0 - 0.5 * n.min(6) as f64 / 6.0
}

/// Runs a scene with the grains of `rows` (x, y, z, vz, density) as init file.
fn run(name: &str, rows: &[(f64, f64, f64, f64, f64)], extra: &str) -> Vec<EventRecord> {
    let dir = folder(name);
    let mut csv = String::from("x,y,z,vx,vy,vz,density\n");
    for (x, y, z, vz, rho) in rows {
        csv.push_str(&format!("{x:?},{y:?},{z:?},0,0,{vz:?},{rho:?}\n"));
    }
    std::fs::write(dir.join("grains.csv"), csv).unwrap();
    let text = format!(
        "[cell]\ngap = 1.5e-3\nsize = [2e-3, 2e-3]\n\
         [grains]\nradius = {A:?}\ndensity = {RHO:?}\ninit = \"file\"\nfile = \"grains.csv\"\n\
         [screening]\nenabled = true\n\
         {extra}"
    );
    run_audited(&text, name, &dir)
}

/// The `n` points of a hexagon of radius `d` around `(x, y)`.
fn ring(x: f64, y: f64, d: f64, n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|k| {
            let phi = PI / 3.0 * k as f64;
            (x + d * phi.cos(), y + d * phi.sin())
        })
        .collect()
}

#[test]
fn liftoff_threshold_is_e1_over_sqrt_chi() {
    // A copper grain with n heavy resting neighbours (in contact range:
    // centres 2.1 a apart, within the reach 2 a (1 + 0.1)). With
    // E = E0 sin(w t), it lifts when chi kF a^2 E^2 = m g, i.e. at
    // |E| = E1 / sqrt(chi(n)): t = asin(E1 / (sqrt(chi) E0)) / w.
    let e0 = 2.0 * e1();
    let f = 40.0;
    for n in 0..=6u32 {
        let mut rows = vec![(1e-3, 1e-3, A, 0.0, RHO)];
        for (x, y) in ring(1e-3, 1e-3, 2.1 * A, n as usize) {
            rows.push((x, y, A, 0.0, HEAVY));
        }
        let extra =
            format!("[field]\namplitude = {e0:?}\nfrequency = {f:?}\n[run]\nduration = 0.02\n");
        let events = run(&format!("threshold{n}"), &rows, &extra);
        let lift = events
            .iter()
            .find(|e| e.kind == EventKind::Liftoff && e.grain == 0)
            .expect("the centre lifts");
        let want = (e1() / (chi(n).sqrt() * e0)).asin() / (2.0 * PI * f);
        assert!(
            (lift.time - want).abs() <= 1e-12 * want,
            "n = {n}: lift-off at {} s, expected {want} s",
            lift.time
        );
        // Its charge is chi kq a^2 E at that instant.
        let kq = 2.0 * PI.powi(3) / 3.0 * EPS0;
        let q = chi(n) * kq * A * A * e0 * (2.0 * PI * f * lift.time).sin();
        assert!(
            (lift.charge - q).abs() <= 1e-9 * q.abs(),
            "n = {n}: charge {} vs {q}",
            lift.charge
        );
        // No heavy grain ever moves.
        assert!(events
            .iter()
            .all(|e| e.grain == 0 || e.kind == EventKind::Collision));
    }
}

#[test]
fn grain_landing_in_a_cluster_stays_while_an_isolated_one_lifts() {
    // E0 = 1.2 E1 lies between E1 and E2 = sqrt(2) E1. A grain dropped into
    // a vacancy with six resting neighbours has chi = 1/2 and would need
    // sqrt(2) E1 to leave: it settles and stays. An isolated grain lifts at
    // |E| = E1.
    let e0 = 1.2 * e1();
    let f = 40.0;
    let centre = (0.6e-3, 0.6e-3);
    let mut rows = vec![
        // dropped from 20 um above contact, at rest
        (centre.0, centre.1, A + 20e-6, 0.0, RHO),
        // isolated
        (1.6e-3, 1.6e-3, A, 0.0, RHO),
    ];
    for (x, y) in ring(centre.0, centre.1, 2.1 * A, 6) {
        rows.push((x, y, A, 0.0, HEAVY));
    }
    let extra = format!(
        "[field]\namplitude = {e0:?}\nfrequency = {f:?}\n\
         [contact]\nplate_restitution = 0.1\nsettle_speed = 0.1\n\
         [run]\nduration = 0.2\n"
    );
    let events = run("stays", &rows, &extra);
    let mine: Vec<_> = events.iter().filter(|e| e.grain == 0).collect();
    assert!(!mine.is_empty(), "the dropped grain lands");
    let settle = mine
        .iter()
        .position(|e| e.kind == EventKind::Settle)
        .expect("the dropped grain settles");
    assert!(
        mine[settle..].iter().all(|e| e.kind != EventKind::Liftoff),
        "a grain with six resting neighbours must stay at E0 = 1.2 E1"
    );
    let want = (e1() / e0).asin() / (2.0 * PI * f);
    assert_time(first_liftoff(&events, 1), want);
}

#[test]
fn leaving_neighbours_lower_the_threshold_of_those_left() {
    // Two copper grains side by side (n = 1 each): chi = 11/12, both lift
    // at |E| = E1 sqrt(12/11), at the same instant; then neither has a
    // neighbour. A third heavy neighbour of one of them keeps it down
    // longer: chi(2) for it, chi(1) for the other, which lifts first; then
    // the first one's count drops to 1 and it lifts at once if |E| is
    // already above E1 sqrt(12/11).
    let e0 = 2.0 * e1();
    let f = 40.0;
    let rows = vec![
        (1e-3, 1e-3, A, 0.0, RHO),
        (1e-3 + 2.1 * A, 1e-3, A, 0.0, RHO),
        (1e-3 - 2.1 * A, 1e-3, A, 0.0, HEAVY),
    ];
    let extra = format!("[field]\namplitude = {e0:?}\nfrequency = {f:?}\n[run]\nduration = 0.01\n");
    let events = run("leaving", &rows, &extra);
    let lift = |g: usize| {
        events
            .iter()
            .find(|e| e.grain == g && e.kind == EventKind::Liftoff)
            .map(|e| e.time)
            .expect("lifts")
    };
    let w = 2.0 * PI * f;
    let t1 = (e1() / (chi(1).sqrt() * e0)).asin() / w;
    // Grain 1 has one neighbour (grain 0); grain 0 has two.
    assert!((lift(1) - t1).abs() <= 1e-12 * t1, "{} vs {t1}", lift(1));
    // Grain 0 then has one neighbour left (the heavy one), threshold
    // E1 / sqrt(chi(1)), already exceeded: it lifts at the same instant.
    assert!((lift(0) - t1).abs() <= 1e-12 * t1, "{} vs {t1}", lift(0));
}

#[test]
fn number_of_clusters_decreases_when_small_clusters_evaporate() {
    // Ten resting pairs of copper grains (n = 1 each: threshold
    // E1 sqrt(12/11) = 1.044 E1) and one seven-grain heavy patch. At
    // E0 = 1.2 E1 every pair evaporates within the first half period, the
    // patch stays: the number of clusters of at least two grains falls from
    // eleven.
    use edgran::analysis::{state_clusters, summarize};
    use edgran::output::State;
    let e0 = 1.2 * e1();
    let mut rows = Vec::new();
    for k in 0..10 {
        let x = 0.1e-3 + 0.18e-3 * k as f64;
        rows.push((x, 0.3e-3, A, 0.0, RHO));
        rows.push((x + 2.05 * A, 0.3e-3, A, 0.0, RHO));
    }
    rows.push((1e-3, 1.5e-3, A, 0.0, HEAVY));
    for (x, y) in ring(1e-3, 1.5e-3, 2.05 * A, 6) {
        rows.push((x, y, A, 0.0, HEAVY));
    }
    let dir = folder("evaporate");
    let mut csv = String::from("x,y,z,vx,vy,vz,density\n");
    for (x, y, z, vz, rho) in &rows {
        csv.push_str(&format!("{x:?},{y:?},{z:?},0,0,{vz:?},{rho:?}\n"));
    }
    std::fs::write(dir.join("grains.csv"), csv).unwrap();
    let text = format!(
        "[cell]\ngap = 1.5e-3\nsize = [2e-3, 2e-3]\n\
         [field]\namplitude = {e0:?}\nfrequency = 40.0\n\
         [grains]\nradius = {A:?}\ndensity = {RHO:?}\ninit = \"file\"\nfile = \"grains.csv\"\n\
         [contact]\nplate_restitution = 0.5\nsettle_speed = 1e-3\n\
         [screening]\nenabled = true\n[run]\nduration = 0.01\n"
    );
    let scene = edgran::scene::from_toml_str(&text, "evaporate", &dir, &[]).unwrap();
    let mut sim = Simulation::new(&scene).unwrap();
    let count = |sim: &Simulation| {
        summarize(&state_clusters(&State::from_simulation(sim), 0.1), 2).clusters
    };
    assert_eq!(count(&sim), 11);
    sim.run(&mut Events::default(), &mut Unmonitored).unwrap();
    let after = count(&sim);
    assert_eq!(
        after, 1,
        "only the heavy patch is left, found {after} clusters"
    );
}
