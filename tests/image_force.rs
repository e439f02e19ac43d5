//! Image-force zones near the plates (`[image_force]`,
//! docs/model-extensions.md, section 5): slab crossings at the instants of
//! the piecewise closed form, a grain landing between `sqrt(kF / kq) E1`
//! and `E1` held down by the slab, and the option costing nothing when off.
//! Expected values are derived here from docs/model.md's flight law.

use edgran::engine::Simulation;
use edgran::model::constants::{charge_coefficient, contact_force_coefficient};
use edgran::model::events::{EventKind, EventRecord};
use std::f64::consts::PI;
use std::path::PathBuf;

mod common;
use common::{assert_time, e1, folder as scratch, run_audited, Events, A, G, RHO};

const GAP: f64 = 1.5e-3;

fn folder(name: &str) -> PathBuf {
    scratch("image", name)
}

fn mass() -> f64 {
    4.0 / 3.0 * PI * A.powi(3) * RHO
}

/// The scene text of one grain (`x,y,z,vx,vy,vz,q` row) in a 2 x 2 mm cell
/// with the given field and extra sections.
fn one_grain(name: &str, row: &str, field: &str, extra: &str) -> (String, PathBuf) {
    let dir = folder(name);
    std::fs::write(dir.join("grains.csv"), format!("x,y,z,vx,vy,vz,q\n{row}\n")).unwrap();
    let text = format!(
        "[cell]\ngap = {GAP:?}\nsize = [2e-3, 2e-3]\n[field]\n{field}\n\
         [grains]\nradius = {A:?}\ndensity = {RHO:?}\ninit = \"file\"\nfile = \"grains.csv\"\n\
         [contact]\nplate_restitution = 0.5\nsettle_speed = 1e-3\n\
         [run]\nduration = 0.2\n{extra}"
    );
    (text, dir)
}

/// Runs a scene step by step; returns its events and the instants of its
/// zone crossings (bookkeeping, not in the stream).
fn run_with_crossings(
    text: &str,
    name: &str,
    dir: &std::path::Path,
) -> (Vec<EventRecord>, Vec<f64>) {
    let scene = edgran::scene::from_toml_str(text, name, dir, &[]).unwrap();
    let mut sim = Simulation::new(&scene).unwrap();
    sim.set_audit(true);
    let mut events = Events::default();
    let mut crossings = Vec::new();
    let mut seen = 0;
    while sim.step(&mut events).unwrap() {
        let n = sim.counters().zone_crossings;
        if n > seen {
            assert_eq!(n, seen + 1, "one crossing per step");
            crossings.push(sim.time());
            seen = n;
        }
    }
    (events.0, crossings)
}

/// Time to climb `dz` from speed `v` with constant acceleration `acc`.
fn climb(v: f64, acc: f64, dz: f64) -> f64 {
    let disc = v * v + 2.0 * acc * dz;
    assert!(disc > 0.0, "the grain climbs {dz} m");
    if acc == 0.0 {
        dz / v
    } else {
        (-v + disc.sqrt()) / acc
    }
}

/// DC field `E0 = 1.2 E1`: a grain resting at t = 0 lifts at once with
/// `q = kq a^2 E0` and climbs through slabs of constant acceleration
/// `f_k q E0 / m - g` (factors `kF / kq` and 0.95 below 0.5 a and 1.5 a of
/// gap, mirrored at the top plate), so every crossing instant and the top
/// hit follow from `dz = v T + acc T^2 / 2`.
#[test]
fn a_grain_lifting_from_rest_crosses_each_slab_at_the_closed_form_instant() {
    let e0 = 1.2 * e1();
    let f0 = contact_force_coefficient() / charge_coefficient();
    let f1 = 0.95;
    let (text, dir) = one_grain(
        "dc",
        &format!("1e-3,1e-3,{A:?},0,0,0,0"),
        &format!("amplitude = {e0:?}\nfrequency = 0.0"),
        &format!("[image_force]\nenabled = true\nedges = [0.5, 1.5]\nfactors = [{f0:?}, {f1}]"),
    );
    let (events, crossings) = run_with_crossings(&text, "dc", &dir);
    let b = charge_coefficient() * A * A * e0 * e0 / mass();
    // Faces above the bottom contact and the slab factors between them.
    let faces = [A, 1.5 * A, 2.5 * A, GAP - 2.5 * A, GAP - 1.5 * A, GAP - A];
    let factors = [f0, f1, 1.0, f1, f0];
    let (mut t, mut v) = (0.0, 0.0);
    let mut want = Vec::new();
    for k in 0..5 {
        let acc = factors[k] * b - G;
        let dt = climb(v, acc, faces[k + 1] - faces[k]);
        t += dt;
        v += acc * dt;
        want.push(t);
    }
    assert_eq!(events[0].kind, EventKind::Liftoff);
    assert_eq!(events[0].time, 0.0);
    assert!(crossings.len() >= 4, "crossings {crossings:?}");
    for k in 0..4 {
        assert_time(crossings[k], want[k]);
    }
    // The slab at the contact holds the force at kF a^2 E0^2: the
    // acceleration is (E0/E1)^2 g - g there, not (kq/kF)(E0/E1)^2 g - g.
    assert!(((f0 * b - G) / G - (1.44 - 1.0)).abs() < 1e-9);
    let top = events.iter().find(|e| e.kind == EventKind::Top).unwrap();
    assert_time(top.time, want[4]);
    assert!((top.normal_speed - v).abs() < 1e-9 * v);
}

/// AC field `E0 = 1.5 E1` at 40 Hz: a grain resting at t = 0 lifts at
/// `t_L = asin(E1 / E0) / w` with `q = kq a^2 E1`, and in the slab at the
/// contact (factor `kF / kq`) its height is docs/model.md's closed form with the
/// charge scaled by the factor; its first crossing of `z = 1.1 a` is found
/// here by bisection of that closed form.
#[test]
fn an_ac_liftoff_leaves_the_contact_slab_at_the_root_of_the_closed_form() {
    let (e0, f) = (1.5 * e1(), 40.0);
    let w = 2.0 * PI * f;
    let (text, dir) = one_grain(
        "ac",
        &format!("1e-3,1e-3,{A:?},0,0,0,0"),
        &format!("amplitude = {e0:?}\nfrequency = {f:?}"),
        "[image_force]\nenabled = true\nedges = [0.1, 4.0]\nfactors = [0.8321, 1.0]",
    );
    let (events, crossings) = run_with_crossings(&text, "ac", &dir);
    let t_l = (e1() / e0).asin() / w;
    assert_time(events[0].time, t_l);
    let b = 0.8321 * charge_coefficient() * A * A * e1() * e0 / mass();
    let rise = |t: f64| {
        let dt = t - t_l;
        b / (w * w) * (-(w * t).sin() + (w * t_l).sin() + w * dt * (w * t_l).cos())
            - 0.5 * G * dt * dt
            - 0.1 * A
    };
    // The first sign change on a fine grid, then bisection.
    let step = 1e-6;
    let mut lo = t_l + step;
    while rise(lo + step) < 0.0 {
        lo += step;
        assert!(lo < t_l + 0.02, "the grain leaves the slab within a period");
    }
    let mut hi = lo + step;
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if rise(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    assert!(
        (crossings[0] - hi).abs() <= 1e-12 * hi,
        "{} vs {hi}",
        crossings[0]
    );
}

/// DC field `E0 = 0.95 E1`, between `sqrt(kF / kq) E1 = 0.912 E1` and
/// `E1`: a grain dropped at 6 mm/s rebounds (restitution 0.5, above the
/// settle speed 1 mm/s) with `q = kq a^2 E0`.
/// - First model: its acceleration `(kq / kF)(E0 / E1)^2 g - g` is upward,
///   so it is thrown up to the top plate.
/// - One slab of height `a` with factor `kF / kq`: the acceleration there is
///   `((E0 / E1)^2 - 1) g`, downward; its apex stays inside the slab, it
///   bounces at speeds `e^k v`, and settles at the first hit whose rebound
///   is below the settle speed.
#[test]
fn a_grain_landing_below_e1_stays_down_where_the_first_model_throws_it_up() {
    let e0 = 0.95 * e1();
    let ratio = contact_force_coefficient() / charge_coefficient();
    assert!(e0 > ratio.sqrt() * e1() && e0 < e1());
    let (h, v0, e, settle) = (1e-7, 6e-3, 0.5, 1e-3);
    let row = format!("1e-3,1e-3,{:?},0,0,{:?},0", A + h, -v0);
    let field = format!("amplitude = {e0:?}\nfrequency = 0.0");
    // The fall (no charge yet): z = a + h - v0 T - g T^2 / 2.
    let t_hit = (-v0 + (v0 * v0 + 2.0 * G * h).sqrt()) / G;
    let v1 = v0 + G * t_hit;
    let (e0_e1, kq_kf) = ((e0 / e1()).powi(2), 1.0 / ratio);

    let (text, dir) = one_grain("first", &row, &field, "");
    let first = run_audited(&text, "first", &dir);
    assert_eq!(first[0].kind, EventKind::Bottom);
    assert_time(first[0].time, t_hit);
    let up = kq_kf * e0_e1 * G - G;
    assert!(up > 0.0);
    assert_eq!(first[1].kind, EventKind::Top, "{:?}", first[1]);
    assert_time(first[1].time, t_hit + climb(e * v1, up, GAP - 2.0 * A));

    let zones = format!("[image_force]\nenabled = true\nedges = [1.0]\nfactors = [{ratio:?}]");
    let (text, dir) = one_grain("zones", &row, &field, &zones);
    let held = run_audited(&text, "zones", &dir);
    let down = (e0_e1 - 1.0) * G;
    assert!((e * v1).powi(2) / (2.0 * -down) < A, "apex inside the slab");
    let mut t = t_hit;
    let mut speed = v1;
    let mut want = vec![(EventKind::Bottom, t)];
    while e * speed >= settle {
        t += 2.0 * e * speed / -down;
        speed *= e;
        let kind = if e * speed >= settle {
            EventKind::Bottom
        } else {
            EventKind::Settle
        };
        want.push((kind, t));
    }
    assert_eq!(want.last().unwrap().0, EventKind::Settle);
    assert_eq!(held.len(), want.len(), "{held:?}");
    for (got, (kind, time)) in held.iter().zip(&want) {
        assert_eq!(got.kind, *kind);
        assert_time(got.time, *time);
    }
}

/// A small gas of 200 grains for 0.3 s: a disabled section gives exactly the
/// events of a scene without it; enabled, the audited run (no overlap, every
/// flier inside its zone) crosses zones and makes different events.
#[test]
fn disabled_zones_change_nothing_and_enabled_zones_pass_the_audit() {
    let base = "[cell]\ngap = 1.5e-3\nsize = [2e-3, 2e-3]\n\
        [field]\namplitude = 3.2e5\nfrequency = 40.0\n\
        [grains]\ncount = 200\nradius = 17.5e-6\ndensity = 8960.0\ninit = \"rest\"\n\
        [contact]\nplate_restitution = 0.5\nplate_roughness = 0.1\ngrain_restitution = 0.8\n\
        settle_speed = 5e-3\ntc = 1e-5\n\
        [screening]\nenabled = true\n\
        [run]\nduration = 0.3\nseed = 3\n";
    let dir = folder("gas");
    let plain = run_audited(base, "plain", &dir);
    let off = format!("{base}[image_force]\nenabled = false\nedges = [1.0]\nfactors = [0.9]\n");
    assert_eq!(run_audited(&off, "off", &dir), plain);
    let on = format!("{base}[image_force]\nenabled = true\n");
    let (zoned, crossings) = run_with_crossings(&on, "on", &dir);
    assert!(crossings.len() > 1000, "{} crossings", crossings.len());
    assert!(zoned.iter().any(|e| e.kind == EventKind::Collision));
    assert_ne!(zoned, plain);
    // The time-stepped integrator does not implement the zones.
    let scene = edgran::scene::from_toml_str(&on, "on", &dir, &[]).unwrap();
    let err = edgran::reference::timestep::build_integrator(
        &scene,
        edgran::reference::timestep::IntegratorKind::Timestep,
        Some(1e-6),
        None,
        false,
    )
    .err()
    .expect("rejected");
    assert!(err.to_string().contains("image_force.enabled"), "{err}");
}
