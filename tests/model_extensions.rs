//! The model extensions of docs/model-extensions.md: the dipole screening
//! kernel, dislodging resting grains by impacts, tangential restitution at
//! the plates. Expected values are derived here from the definitions.

use edgran::model::events::{EventKind, EventRecord};
use std::f64::consts::PI;
use std::path::PathBuf;

mod common;
use common::{
    assert_same_events, assert_time, e1, first_liftoff, folder as scratch, grains_csv,
    resting_sized, run_audited, Row, A, G, HEAVY, RHO,
};

fn folder(name: &str) -> PathBuf {
    scratch("ext", name)
}

fn resting(x: f64, y: f64, rho: f64) -> Row {
    resting_sized(x, y, rho, A)
}

/// Runs a 2 x 2 mm cell with the grains of `rows` and the extra sections.
fn run(name: &str, rows: &[Row], extra: &str) -> Vec<EventRecord> {
    let dir = folder(name);
    std::fs::write(dir.join("grains.csv"), grains_csv(rows)).unwrap();
    let text = format!(
        "[cell]\ngap = 1.5e-3\nsize = [2e-3, 2e-3]\n\
         [grains]\nradius = {A:?}\ndensity = {RHO:?}\ninit = \"file\"\nfile = \"grains.csv\"\n\
         {extra}"
    );
    run_audited(&text, name, &dir)
}

/// The lift-off time of grain 0 in field `E0 sin(w t)` with the given
/// neighbours (heavy, resting) and screening section.
fn liftoff_time(name: &str, neighbours: &[(f64, f64)], screening: &str, e0: f64, f: f64) -> f64 {
    let c = (1e-3, 1e-3);
    let mut rows = vec![resting(c.0, c.1, RHO)];
    rows.extend(
        neighbours
            .iter()
            .map(|&(x, y)| resting(c.0 + x, c.1 + y, HEAVY)),
    );
    let extra = format!(
        "[field]\namplitude = {e0:?}\nfrequency = {f:?}\n[screening]\nenabled = true\n{screening}\n\
         [run]\nduration = 0.02\n"
    );
    run(name, &rows, &extra)
        .iter()
        .find(|e| e.kind == EventKind::Liftoff && e.grain == 0)
        .expect("the centre lifts")
        .time
}

/// The points of a hexagonal lattice of spacing `d` (one at the origin
/// excluded) within `rmax` of the origin.
fn hex_patch(d: f64, rmax: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for i in -8i32..=8 {
        for j in -8i32..=8 {
            let x = d * (i as f64 + 0.5 * j as f64);
            let y = d * (3f64.sqrt() / 2.0) * j as f64;
            let r = (x * x + y * y).sqrt();
            if (i, j) != (0, 0) && r <= rmax {
                out.push((x, y));
            }
        }
    }
    out
}

#[test]
fn dipole_kernel_chi_of_constructed_configurations() {
    // Weight of a neighbour at distance d: (sigma / d)^3 for d < range
    // sigma, sigma = 2a; chi = 1 - (1 - chi_min) min(S, n_full) / n_full,
    // and the centre lifts at |E| = E1 / sqrt(chi):
    // t = asin(E1 / (sqrt(chi) E0)) / w.
    let sigma = 2.0 * A;
    let e0 = 2.0 * e1();
    let f = 40.0;
    let w = 2.0 * PI * f;
    let chi = |s: f64| 1.0 - 0.5 * s.min(6.0) / 6.0;
    let expect = |s: f64| (e1() / (chi(s).sqrt() * e0)).asin() / w;
    let dipole = "kernel = \"dipole\"\nkernel_range = 2.9\nfull_neighbors = 6";
    // One neighbour at 1.5 sigma: S = 1/1.5^3 = 0.2963.
    let one = [(1.5 * sigma, 0.0)];
    let t = liftoff_time("dip-one", &one, dipole, e0, f);
    let want = expect(1.0 / 1.5f64.powi(3));
    assert!((t - want).abs() <= 1e-12 * want, "{t} vs {want}");
    // The step kernel (reach 0.1) does not see it: chi = 1.
    let t = liftoff_time("step-one", &one, "", e0, f);
    let want = expect(0.0);
    assert!((t - want).abs() <= 1e-12 * want, "{t} vs {want}");
    // Beyond the range it does not count: at 2.95 sigma, range 2.9.
    let t = liftoff_time("dip-far", &[(2.95 * sigma, 0.0)], dipole, e0, f);
    assert!((t - want).abs() <= 1e-12 * want, "{t} vs {want}");
    // Two neighbours in a line at 1.05 sigma and 2.1 sigma on either side:
    // S = 1/1.05^3 + 1/2.1^3.
    let line = [(1.05 * sigma, 0.0), (-2.1 * sigma, 0.0)];
    let t = liftoff_time("dip-line", &line, dipole, e0, f);
    let want = expect(1.05f64.powi(-3) + 2.1f64.powi(-3));
    assert!((t - want).abs() <= 1e-12 * want, "{t} vs {want}");
    // The edge of a larger cluster screens more than the edge of a small
    // one: a grain beside a seven-grain hexagon (spacing 1.02 sigma)
    // against one beside a single grain at the same distance. Shells of
    // the hexagon seen from the added grain, computed here by summing
    // (sigma / d)^3 over the constructed points.
    let d = 1.02 * sigma;
    let hex7: Vec<(f64, f64)> = std::iter::once((0.0, 0.0))
        .chain((0..6).map(|k| {
            let p = PI / 3.0 * k as f64;
            (d * p.cos(), d * p.sin())
        }))
        .map(|(x, y)| (x + 2.0 * d, y))
        .collect();
    let s_hex: f64 = hex7
        .iter()
        .map(|&(x, y)| (x * x + y * y).sqrt())
        .filter(|&r| r < 2.9 * sigma)
        .map(|r| (sigma / r).powi(3))
        .sum();
    // The nearest of the seven sits at d, the centre at 2d, two at
    // sqrt(3) d: S = 1/1.02^3 (1 + 2 / 3^1.5 + 1/8) + farther ones.
    assert!(s_hex > 1.02f64.powi(-3) * (1.0 + 2.0 / 3f64.powf(1.5) + 0.125));
    let t_hex = liftoff_time("dip-hex", &hex7, dipole, e0, f);
    let want = expect(s_hex);
    assert!((t_hex - want).abs() <= 1e-12 * want, "{t_hex} vs {want}");
    let t_single = liftoff_time("dip-single", &[(d, 0.0)], dipole, e0, f);
    assert!(t_hex > t_single, "edge of a 7-cluster lifts later");
    // Inside a hexagonal patch (spacing 1.02 sigma, radius 3 d) the sum
    // exceeds n_full = 6: chi = chi_min = 1/2, as for the step kernel.
    let patch = hex_patch(d, 3.0 * d);
    let t = liftoff_time("dip-patch", &patch, dipole, e0, f);
    let want = expect(6.0);
    assert!((t - want).abs() <= 1e-12 * want, "{t} vs {want}");
}

/// The events of grains resting at `rows` (centre grain first) in field
/// `E0 sin(w t)` for `duration`, with the dipole kernel (range 2.9). A
/// grain lifting off beside a larger resting one pushes into it (their
/// line of centres is tilted), so the separation floor of section 4 keeps
/// that contact from stalling the run.
fn seeded_run(name: &str, rows: &[Row], e0: f64, f: f64, duration: f64) -> Vec<EventRecord> {
    let extra = format!(
        "[field]\namplitude = {e0:?}\nfrequency = {f:?}\n[screening]\nenabled = true\n\
         kernel = \"dipole\"\nkernel_range = 2.9\n[contact]\nmin_separation_speed = 5e-3\n\
         [run]\nduration = {duration:?}\n"
    );
    run(name, rows, &extra)
}

/// Planar distance of two touching spheres of radii `a` and `b` resting
/// on the plate.
fn touching(a: f64, b: f64) -> f64 {
    ((a + b).powi(2) - (a - b).powi(2)).sqrt()
}

#[test]
fn dipole_weight_grows_with_the_neighbours_radius() {
    // A resting sphere j of radius a_j carries q ~ a_j^2 E; with its image
    // it is a dipole of moment ~ a_j^3 E whose field at lateral distance
    // d opposes E by ~ (a_j / d)^3. Normalised to 1 for an equal
    // neighbour at contact: w = (2 a_j / d)^3, d no less than the planar
    // distance of touching spheres; S = sum w, chi = 1 - (1 - chi_min)
    // min(S, 6) / 6, and a grain of threshold E_1i lifts at
    // asin(E_1i / (sqrt(chi) E0)) / w_f.
    let e0 = 2.0 * e1();
    let f = 40.0;
    let wf = 2.0 * PI * f;
    let chi = |s: f64| 1.0 - 0.5 * s.min(6.0) / 6.0;
    let expect = |e_th: f64, s: f64| (e_th / (chi(s).sqrt() * e0)).asin() / wf;
    let weight = |a_j: f64, d: f64| (2.0 * a_j / d).powi(3);
    let c = 1e-3;
    let seed = 2.0 * A;
    let close = |t: f64, want: f64| assert!((t - want).abs() <= 1e-12 * want, "{t} vs {want}");
    // A heavy seed of radius 2a at 1.2 (a + 2a): S = (4a / 3.6a)^3.
    let d = 1.2 * (A + seed);
    let rows = [resting(c, c, RHO), resting_sized(c + d, c, HEAVY, seed)];
    let t = first_liftoff(&seeded_run("seed-far", &rows, e0, f, 0.02), 0);
    close(t, expect(e1(), weight(seed, d)));
    // Touching it (d = 2 sqrt(2) a): S = 2^(3/2) = 2.83, against 1 for an
    // equal neighbour at contact.
    let d = touching(A, seed);
    assert!((weight(seed, d) - 2f64.powf(1.5)).abs() < 1e-12);
    let rows = [resting(c, c, RHO), resting_sized(c + d, c, HEAVY, seed)];
    let t_seed = first_liftoff(&seeded_run("seed-contact", &rows, e0, f, 0.02), 0);
    close(t_seed, expect(e1(), 2f64.powf(1.5)));
    let rows = [resting(c, c, RHO), resting(c + 2.0 * A, c, HEAVY)];
    let t_equal = first_liftoff(&seeded_run("equal-contact", &rows, e0, f, 0.02), 0);
    close(t_equal, expect(e1(), 1.0));
    assert!(t_seed > t_equal, "a seed screens more than an equal grain");
    // Three seeds at 1.05 (a + 2a), 120 degrees apart: S = 3 (4 / 3.15)^3
    // = 6.14 is capped at n_full = 6, chi = chi_min.
    let d = 1.05 * (A + seed);
    assert!(3.0 * weight(seed, d) > 6.0);
    let mut rows = vec![resting(c, c, RHO)];
    rows.extend((0..3).map(|k| {
        let p = 2.0 * PI / 3.0 * k as f64;
        resting_sized(c + d * p.cos(), c + d * p.sin(), HEAVY, seed)
    }));
    let t = first_liftoff(&seeded_run("three-seeds", &rows, e0, f, 0.02), 0);
    close(t, expect(e1(), 6.0));
    // The other way round: a copper seed (E1 ~ sqrt(a): threshold
    // sqrt(2) E1) touching a heavy grain of radius a, which counts
    // (2a / 2 sqrt(2) a)^3 = 0.35 for it.
    let d = touching(A, seed);
    let rows = [resting_sized(c, c, RHO, seed), resting(c + d, c, HEAVY)];
    let t = first_liftoff(&seeded_run("small-beside-seed", &rows, e0, f, 0.02), 0);
    close(t, expect(2f64.sqrt() * e1(), weight(A, d)));
}

#[test]
fn a_grain_beside_a_seed_stays_at_1_1_e1_and_one_beside_an_equal_grain_leaves() {
    // All copper, E0 = 1.1 E1. Beside an equal grain at contact S = 1,
    // the threshold E1 / sqrt(chi(1)) = 1.044 E1 < 1.1 E1: both lift at
    // asin(E1 / (sqrt(chi) E0)) / w. Touching a seed of radius 2a, S =
    // 2^(3/2) > 6 (1 - (E1 / 1.1 E1)^2) / 0.5 = 2.08: the threshold
    // exceeds 1.1 E1, and the seed's own threshold, sqrt(2) E1 over
    // sqrt(chi) of the grain's weight 2^(-3/2), exceeds it too. Over four
    // periods nothing lifts.
    let e0 = 1.1 * e1();
    let f = 40.0;
    let chi = |s: f64| 1.0 - 0.5 * s / 6.0;
    let threshold = e1() / chi(2f64.powf(1.5)).sqrt();
    assert!(
        threshold > e0 && threshold < 1.15 * e1(),
        "{}",
        threshold / e1()
    );
    let c = 1e-3;
    let rows = [resting(c, c, RHO), resting(c + 2.0 * A, c, RHO)];
    let events = seeded_run("pair-1.1", &rows, e0, f, 0.1);
    let want = (e1() / (chi(1.0).sqrt() * e0)).asin() / (2.0 * PI * f);
    for grain in 0..2 {
        let t = first_liftoff(&events, grain);
        assert!((t - want).abs() <= 1e-12 * want, "{t} vs {want}");
    }
    let d = touching(A, 2.0 * A);
    let rows = [resting(c, c, RHO), resting_sized(c + d, c, RHO, 2.0 * A)];
    let events = seeded_run("seed-1.1", &rows, e0, f, 0.1);
    assert!(
        events.iter().all(|e| e.kind != EventKind::Liftoff),
        "nothing lifts beside a seed at 1.1 E1"
    );
}

/// A flier dropped from rest at height `h` above contact onto a resting
/// grain directly below (no field): it hits at `sqrt(2 g h)`.
fn head_on(name: &str, h: f64, extra: &str) -> Vec<EventRecord> {
    head_on_bonded(name, h, &[], extra)
}

/// A flier dropped from rest at height `h` above contact onto a resting
/// grain directly below, which has resting neighbours at the planar
/// offsets `bonds` (no field).
fn head_on_bonded(name: &str, h: f64, bonds: &[(f64, f64)], extra: &str) -> Vec<EventRecord> {
    let c = 1e-3;
    let mut rows = vec![resting(c, c, RHO)];
    rows.extend(bonds.iter().map(|&(x, y)| resting(c + x, c + y, RHO)));
    rows.push(Row {
        r: [c, c, 3.0 * A + h],
        v: [0.0; 3],
        rho: RHO,
        radius: A,
    });
    run(name, &rows, extra)
}

#[test]
fn impact_dislodges_a_resting_grain_above_the_threshold_speed() {
    // Head-on impact of equal masses at speed u with restitution e_g: the
    // target takes -(1 + e_g) u / 2 into the plate, which returns
    // e_w (1 + e_g) u / 2. It leaves when that reaches the settle speed:
    // u* = 2 v_s / (e_w (1 + e_g)).
    let (ew, eg, vs) = (0.5, 0.8, 5e-3);
    let u_star = 2.0 * vs / (ew * (1.0 + eg));
    let extra = |dislodge: bool| {
        format!(
            "[contact]\nplate_restitution = {ew:?}\ngrain_restitution = {eg:?}\n\
             settle_speed = {vs:?}\ndislodge = {dislodge}\n[run]\nduration = 0.005\n"
        )
    };
    for (factor, leaves) in [(1.05, true), (0.95, false)] {
        let u = factor * u_star;
        let h = u * u / (2.0 * G);
        let events = head_on(&format!("dislodge{factor}"), h, &extra(true));
        let hit = events
            .iter()
            .find(|e| e.kind == EventKind::Collision && e.grain == 0)
            .expect("the flier hits the resting grain");
        let impact = events
            .iter()
            .find(|e| e.kind == EventKind::Collision && e.grain == 1)
            .unwrap();
        assert!((impact.normal_speed - u).abs() <= 1e-6 * u);
        if leaves {
            let want = ew * (1.0 + eg) * u / 2.0;
            assert!(
                (hit.velocity.z - want).abs() <= 1e-6 * want,
                "target leaves at {} m/s, expected {want}",
                hit.velocity.z
            );
            // The flier keeps (1 - e_g) u / 2 downward.
            let keep = -(1.0 - eg) * u / 2.0;
            assert!((impact.velocity.z - keep).abs() <= 1e-6 * u);
        } else {
            assert_eq!(hit.velocity.z, 0.0, "the target stays at rest");
            // Fixed-sphere reflection: the flier leaves at e_g u upward.
            assert!((impact.velocity.z - eg * u).abs() <= 1e-6 * u);
        }
    }
    // Cohesion: with dislodge_speed = 2 v_s the threshold doubles, so
    // 1.05 u* no longer dislodges while 2.1 u* does.
    let cohesive = |dislodge_speed: f64| {
        format!(
            "[contact]\nplate_restitution = {ew:?}\ngrain_restitution = {eg:?}\n\
             settle_speed = {vs:?}\ndislodge = true\ndislodge_speed = {dislodge_speed:?}\n\
             [run]\nduration = 0.005\n"
        )
    };
    for (factor, leaves) in [(1.05, false), (2.1, true)] {
        let u = factor * u_star;
        let events = head_on(
            &format!("cohesion{factor}"),
            u * u / (2.0 * G),
            &cohesive(2.0 * vs),
        );
        let hit = events
            .iter()
            .find(|e| e.kind == EventKind::Collision && e.grain == 0)
            .unwrap();
        assert_eq!(hit.velocity.z > 0.0, leaves, "u = {factor} u*");
    }
    // Without the option the target never moves, whatever the speed.
    let u = 3.0 * u_star;
    let events = head_on("immobile", u * u / (2.0 * G), &extra(false));
    assert!(events
        .iter()
        .filter(|e| e.grain == 0)
        .all(|e| e.kind == EventKind::Collision && e.velocity.z == 0.0));
}

#[test]
fn a_dislodged_grain_loses_its_place_in_the_neighbour_counts() {
    // A copper grain beside a resting copper grain (n = 1, chi = 11/12)
    // in a field 1.02 E1: alone it would lift at E1 (0.98 of the peak),
    // screened it needs E1 sqrt(12/11) = 1.044 E1 > E0 and stays. Knock
    // the neighbour away by a fast head-on impact before the first peak:
    // the grain then lifts at |E| = E1 exactly.
    // (A head-on impact would not do: the flier, slowed but still falling,
    // pins the target, which re-settles in place.)
    let e0 = 1.02 * e1();
    let f = 40.0;
    let x0 = 1e-3;
    let rows = [
        resting(x0, x0, RHO),
        resting(x0 + 2.1 * A, x0, RHO),
        // Falling onto it at 45 degrees from the -y side, just before
        // contact: the impulse pushes it along +y, away from grain 0.
        Row {
            r: [x0 + 2.1 * A, x0 - 1.41 * A, A + 1.42 * A],
            v: [0.0, 0.0, -0.3],
            rho: RHO,
            radius: A,
        },
    ];
    let extra = format!(
        "[field]\namplitude = {e0:?}\nfrequency = {f:?}\n[screening]\nenabled = true\n\
         [contact]\nplate_restitution = 0.5\ngrain_restitution = 0.8\nsettle_speed = 5e-3\n\
         dislodge = true\n[run]\nduration = 0.006\n"
    );
    let events = run("neighbour-leaves", &rows, &extra);
    let knocked = events
        .iter()
        .find(|e| e.kind == EventKind::Collision && e.grain == 1)
        .expect("the neighbour is hit");
    assert!(knocked.velocity.z > 0.0, "and dislodged");
    let want = (e1() / e0).asin() / (2.0 * PI * f);
    assert!(knocked.time < want);
    assert_time(first_liftoff(&events, 0), want);
}

#[test]
fn tangential_restitution_scales_the_sliding_speed_at_each_rebound() {
    // No field, a grain dropped with vx: at every plate rebound
    // vx -> e_t vx (smooth plate, no kick), vz -> -e_w vz.
    let (ew, et): (f64, f64) = (0.8, 0.6);
    let vx = 0.01;
    let rows = [Row {
        r: [1e-3, 1e-3, A + 1e-4],
        v: [vx, 0.0, 0.0],
        rho: RHO,
        radius: A,
    }];
    let extra = format!(
        "[contact]\nplate_restitution = {ew:?}\nplate_tangential_restitution = {et:?}\n\
         settle_speed = 1e-3\n[run]\nduration = 0.05\n"
    );
    let events = run("tangential", &rows, &extra);
    let bounces: Vec<_> = events
        .iter()
        .filter(|e| e.kind == EventKind::Bottom)
        .collect();
    assert!(bounces.len() >= 3);
    for (k, b) in bounces.iter().enumerate() {
        let want = vx * et.powi(k as i32 + 1);
        assert!(
            (b.velocity.x - want).abs() <= 1e-12 * vx,
            "bounce {k}: vx = {}, expected {want}",
            b.velocity.x
        );
        assert!((b.velocity.z - ew * b.normal_speed).abs() <= 1e-12 * b.normal_speed);
    }
}

#[test]
fn disabled_extensions_give_the_same_events_as_omitted_keys() {
    // The defaults written out must change nothing, event for event.
    let rows: Vec<Row> = (0..40)
        .map(|k| {
            let x = 0.2e-3 + 0.04e-3 * (k % 10) as f64 * 4.0;
            let y = 0.3e-3 + 0.3e-3 * (k / 10) as f64;
            resting(x, y, RHO)
        })
        .collect();
    let base = format!(
        "[field]\namplitude = {:?}\nfrequency = 40.0\n[screening]\nenabled = true\n",
        1.2 * e1()
    );
    let tail = "[run]\nduration = 0.1\nseed = 3\n";
    let contact =
        "plate_restitution = 0.5\nplate_roughness = 0.1\ngrain_restitution = 0.8\nsettle_speed = 5e-3\n";
    let omitted = run(
        "omitted",
        &rows,
        &format!("{base}[contact]\n{contact}{tail}"),
    );
    let explicit = run(
        "explicit",
        &rows,
        &format!(
            "{base}kernel = \"step\"\nkernel_range = 5.0\n[contact]\n{contact}\
             plate_tangential_restitution = 1.0\ndislodge = false\n{tail}"
        ),
    );
    assert!(omitted.len() > 100);
    assert_same_events(&omitted, &explicit);
}

#[test]
fn separation_speed_floor_keeps_momentum_and_separates_at_the_floor() {
    // Perfectly inelastic grains (e_g = 0) stick: without a floor they
    // leave each other at relative speed 0. With min_separation_speed = s
    // two equal free grains meeting head-on at +-u leave at -+ s/2
    // (momentum zero), and a flier dropped on a resting grain leaves it at
    // s upward (the resting grain takes nothing).
    let s = 4e-3;
    let u = 0.02;
    let z = 0.7e-3;
    let rows = [
        Row {
            r: [1e-3 - 1.1 * A, 1e-3, z],
            v: [u, 0.0, 0.0],
            rho: RHO,
            radius: A,
        },
        Row {
            r: [1e-3 + 1.1 * A, 1e-3, z],
            v: [-u, 0.0, 0.0],
            rho: RHO,
            radius: A,
        },
    ];
    let extra = format!(
        "[physics]\ngravity = 0.0\n[contact]\ngrain_restitution = 0.0\n\
         min_separation_speed = {s:?}\n[run]\nduration = 0.001\n"
    );
    let events = run("floor-free", &rows, &extra);
    let hits: Vec<_> = events
        .iter()
        .filter(|e| e.kind == EventKind::Collision)
        .collect();
    assert_eq!(hits.len(), 2, "one collision, one row per grain");
    let v0 = hits.iter().find(|e| e.grain == 0).unwrap().velocity;
    let v1 = hits.iter().find(|e| e.grain == 1).unwrap().velocity;
    assert!((v0.x + s / 2.0).abs() <= 1e-12, "{}", v0.x);
    assert!((v1.x - s / 2.0).abs() <= 1e-12, "{}", v1.x);

    let extra = format!(
        "[contact]\ngrain_restitution = 0.0\nplate_restitution = 0.5\nsettle_speed = 1e-3\n\
         min_separation_speed = {s:?}\n[run]\nduration = 0.004\n"
    );
    let events = head_on("floor-fixed", 1e-5, &extra);
    let flier = events
        .iter()
        .find(|e| e.kind == EventKind::Collision && e.grain == 1)
        .unwrap();
    assert!(
        (flier.velocity.z - s).abs() <= 1e-12,
        "{}",
        flier.velocity.z
    );
}

#[test]
fn the_run_summary_counts_dislodged_grains() {
    // The head-on drop of the dislodge test above, through `edgran run`:
    // just above the threshold speed u* the target leaves (one dislodged
    // grain), just below it stays (none).
    let (ew, eg, vs) = (0.5, 0.8, 5e-3);
    let u_star = 2.0 * vs / (ew * (1.0 + eg));
    for (factor, want) in [(1.05, 1), (0.95, 0)] {
        let u = factor * u_star;
        let h = u * u / (2.0 * G);
        let dir = folder(&format!("summary{factor}"));
        std::fs::write(
            dir.join("grains.csv"),
            format!(
                "x,y,z,vx,vy,vz\n1e-3,1e-3,{A:?},0,0,0\n1e-3,1e-3,{:?},0,0,0\n",
                3.0 * A + h
            ),
        )
        .unwrap();
        std::fs::write(
            dir.join("scene.toml"),
            format!(
                "[cell]\ngap = 1.5e-3\nsize = [2e-3, 2e-3]\n\
                 [grains]\nradius = {A:?}\ndensity = {RHO:?}\ninit = \"file\"\nfile = \"grains.csv\"\n\
                 [contact]\nplate_restitution = {ew:?}\ngrain_restitution = {eg:?}\n\
                 settle_speed = {vs:?}\ndislodge = true\n[run]\nduration = 0.005\n"
            ),
        )
        .unwrap();
        let summary = dir.join("summary.json");
        let args = [
            "run".to_string(),
            dir.join("scene.toml").display().to_string(),
            "--summary".to_string(),
            summary.display().to_string(),
        ];
        common::ok(common::edgran(&args));
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
        assert_eq!(json["dislodged"], want, "u = {factor} u*");
    }
}

#[test]
fn cohesive_bonds_raise_the_dislodging_speed_by_the_bond_energy() {
    // Head-on impact at u: the plate returns the target at
    // v = e_w (1 + e_g) u / 2. Each touching resting neighbour (planar
    // distance below sigma (1 + reach)) costs the energy m u_c^2 / 2, so
    // the target leaves iff v^2 - B u_c^2 >= v_s^2, at the speed
    // sqrt(v^2 - B u_c^2): u*(B) = 2 sqrt(v_s^2 + B u_c^2) / (e_w (1 + e_g)).
    let (ew, eg, vs, uc) = (0.5, 0.8, 5e-3, 0.02);
    let sigma = 2.0 * A;
    let at = |d: f64, deg: f64| {
        let r = deg.to_radians();
        (d * r.cos(), d * r.sin())
    };
    // One bond; then three bonds (at 1.02 and 1.05 sigma: placed at
    // exactly sigma at an oblique angle, round-off would make the pair
    // overlap), with a fourth neighbour at 1.2 sigma that is out of
    // reach 0.1 and must not count, under the dipole kernel, whose range
    // (3 sigma) it lies in: bonds are contacts, not screening.
    let one = vec![at(sigma, 0.0)];
    let three = vec![
        at(1.02 * sigma, 0.0),
        at(1.05 * sigma, 120.0),
        at(1.02 * sigma, 240.0),
        at(1.2 * sigma, 180.0),
    ];
    let cases = [(1u32, &one, ""), (3, &three, "kernel = \"dipole\"\n")];
    for (bonds, offsets, kernel) in cases {
        let b = f64::from(bonds);
        let u_star = 2.0 * (vs * vs + b * uc * uc).sqrt() / (ew * (1.0 + eg));
        let extra = format!(
            "[contact]\nplate_restitution = {ew:?}\ngrain_restitution = {eg:?}\n\
             settle_speed = {vs:?}\nmin_separation_speed = {vs:?}\ndislodge = true\ndislodge_cohesion = {uc:?}\n\
             [screening]\nenabled = true\n{kernel}[run]\nduration = {:?}\n",
            1.2 * u_star / G
        );
        for (factor, leaves) in [(1.05, true), (0.95, false)] {
            let u = factor * u_star;
            let name = format!("bonds{bonds}-{factor}");
            let events = head_on_bonded(&name, u * u / (2.0 * G), offsets, &extra);
            let flier = offsets.len() + 1;
            let impact = events
                .iter()
                .find(|e| e.kind == EventKind::Collision && e.grain == flier)
                .expect("the flier hits the target");
            assert_eq!(
                impact.partner,
                Some(0),
                "{name}: the first hit is the target"
            );
            assert!((impact.normal_speed - u).abs() <= 1e-6 * u);
            let hit = events
                .iter()
                .find(|e| e.kind == EventKind::Collision && e.grain == 0)
                .unwrap();
            if leaves {
                let v = ew * (1.0 + eg) * u / 2.0;
                let want = (v * v - b * uc * uc).sqrt();
                assert!(
                    (hit.velocity.z - want).abs() <= 1e-6 * want,
                    "{name}: target leaves at {} m/s, expected {want}",
                    hit.velocity.z
                );
            } else {
                assert_eq!(hit.velocity.z, 0.0, "{name}: the bonds hold the target");
                assert!((impact.velocity.z - eg * u).abs() <= 1e-6 * u);
            }
        }
    }
}

#[test]
fn zero_cohesion_gives_the_same_events_as_the_omitted_key() {
    // A hundred grains at 1.05 E1 with dislodging impacts: writing
    // dislodge_cohesion = 0 must change nothing, event for event.
    let rows: Vec<Row> = (0..100)
        .map(|k| {
            let x = 0.1e-3 + 0.19e-3 * (k % 10) as f64;
            let y = 0.1e-3 + 0.19e-3 * (k / 10) as f64;
            resting(x, y, RHO)
        })
        .collect();
    let head = format!(
        "[field]\namplitude = {:?}\nfrequency = 40.0\n[screening]\nenabled = true\n\
         [contact]\nplate_restitution = 0.5\nplate_roughness = 0.1\ngrain_restitution = 0.8\n\
         settle_speed = 5e-3\nmin_separation_speed = 5e-3\ndislodge = true\n",
        1.05 * e1()
    );
    let tail = "[run]\nduration = 1.0\nseed = 3\n";
    let omitted = run("cohesion-omitted", &rows, &format!("{head}{tail}"));
    let zero = run(
        "cohesion-zero",
        &rows,
        &format!("{head}dislodge_cohesion = 0.0\n{tail}"),
    );
    assert!(omitted.len() > 1000);
    assert_same_events(&omitted, &zero);
    // And a head-on impact that dislodges its target (1.05 u* of
    // impact_dislodges_a_resting_grain_above_the_threshold_speed), with a
    // bonded neighbour that a cohesion of 0 must ignore.
    let u = 1.05 * 2.0 * 5e-3 / (0.5 * 1.8);
    let contact = "[contact]\nplate_restitution = 0.5\ngrain_restitution = 0.8\n\
                   settle_speed = 5e-3\nmin_separation_speed = 5e-3\ndislodge = true\n";
    let drop = |name: &str, key: &str| {
        head_on_bonded(
            name,
            u * u / (2.0 * G),
            &[(2.0 * A, 0.0)],
            &format!("{contact}{key}[screening]\nenabled = true\n[run]\nduration = 0.005\n"),
        )
    };
    let omitted = drop("cohesion-drop-omitted", "");
    let zero = drop("cohesion-drop-zero", "dislodge_cohesion = 0.0\n");
    let hit = omitted
        .iter()
        .find(|e| e.kind == EventKind::Collision && e.grain == 0)
        .expect("the target is hit");
    assert!(hit.velocity.z > 0.0, "and dislodged");
    assert_same_events(&omitted, &zero);
}
