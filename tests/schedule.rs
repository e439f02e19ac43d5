//! Field schedules (`[[field.schedule]]`): a trajectory across changes is the
//! closed form of docs/model.md ("Flight") for each segment, stitched at the
//! changes with the phase run on continuously; a lift-off that only the new
//! amplitude allows happens at the analytic instant; the same scene gives the
//! same bytes.

use edgran::engine::{Simulation, Unmonitored};
use edgran::error::Result;
use edgran::model::events::{EventHandler, EventKind, EventRecord};
use edgran::model::params::Parameters;
use edgran::scene::{self, GrainInit, Scene};
use nalgebra::Vector3;
use std::f64::consts::{PI, TAU};
use std::path::Path;

mod common;

const RADIUS: f64 = 35e-6;
const DENSITY: f64 = 8960.0;
const G: f64 = 9.81;

/// E1 of docs/model.md, "Lift-off", for these grains.
fn e1() -> f64 {
    common::e1_of(DENSITY, RADIUS, G)
}

fn scene_with(field_and_schedule: &str) -> Scene {
    let text = format!(
        r#"
[cell]
gap = 10e-3
size = [2e-3, 2e-3]

{field_and_schedule}

[grains]
count = 1
radius = {RADIUS}
density = {DENSITY}

[contact]
plate_restitution = 0.9
settle_speed = 1e-3

[run]
duration = 0.05
"#
    );
    scene::from_toml_str(&text, "test scene", Path::new("."), &[]).expect("valid scene")
}

/// Collects the event stream.
#[derive(Default)]
struct Recorder(Vec<EventRecord>);

impl EventHandler for Recorder {
    fn on_event(&mut self, e: &EventRecord) -> Result<()> {
        self.0.push(*e);
        Ok(())
    }
}

/// One segment of the field: from `start`, amplitude `e0` at frequency `f`.
struct Segment {
    start: f64,
    e0: f64,
    f: f64,
}

/// Height and vertical velocity at `t` of a grain of charge-to-mass ratio
/// `q_m` that is at `(z0, v0)` at `t = 0`, the field's phase angle being
/// `phi` at `t = 0` and running on continuously through every change: the
/// closed form of docs/model.md within each segment, started from the state the
/// previous segment reaches at the change.
fn stitched(segments: &[Segment], q_m: f64, z0: f64, v0: f64, phi: f64, t: f64) -> (f64, f64) {
    let (mut z, mut v, mut theta, mut t0) = (z0, v0, phi, 0.0);
    for (k, s) in segments.iter().enumerate() {
        let end = segments
            .get(k + 1)
            .map_or(f64::INFINITY, |n| n.start)
            .min(t);
        let w = TAU * s.f;
        let b = q_m * s.e0;
        let dt = end - t0;
        // z = z0 + v0 T - g T^2/2 + (b/w^2)[-sin(theta + wT) + sin(theta) + wT cos(theta)]
        let z_end = z + v * dt - 0.5 * G * dt * dt
            + b / (w * w) * (-(theta + w * dt).sin() + theta.sin() + w * dt * theta.cos());
        let v_end = v - G * dt + b / w * (-(theta + w * dt).cos() + theta.cos());
        z = z_end;
        v = v_end;
        theta += w * dt;
        t0 = end;
        if end >= t {
            break;
        }
    }
    (z, v)
}

#[test]
fn flight_across_changes_is_the_stitched_closed_form() {
    // Two changes in mid-flight: an amplitude step at fixed frequency, then
    // a change of both amplitude and frequency.
    let phi = 0.4;
    let segments = [
        Segment {
            start: 0.0,
            e0: 2.0e5,
            f: 40.0,
        },
        Segment {
            start: 3.7e-3,
            e0: 3.1e5,
            f: 40.0,
        },
        Segment {
            start: 11.3e-3,
            e0: 1.2e5,
            f: 97.0,
        },
    ];
    let scene = scene_with(&format!(
        "[field]
amplitude = 2.0e5
frequency = 40
phase = {phi}

[[field.schedule]]
start = 3.7e-3
amplitude = 3.1e5

[[field.schedule]]
start = 11.3e-3
amplitude = 1.2e5
frequency = 97
"
    ));
    let mass = 4.0 / 3.0 * PI * RADIUS.powi(3) * DENSITY;
    let charge = 6e-14;
    let (z0, vz0, vx0) = (5e-3, 0.1, 0.02);
    let init = [GrainInit {
        position: Vector3::new(1e-3, 1e-3, z0),
        velocity: Vector3::new(vx0, 0.0, vz0),
        radius: RADIUS,
        density: DENSITY,
        charge: Some(charge),
    }];
    let mut sim = Simulation::from_grains(Parameters::from_scene(&scene), &init).unwrap();
    let mut events = Recorder::default();
    // Sample before, at and after each change; pausing changes nothing.
    for &t in &[1e-3, 3.7e-3, 5e-3, 11.3e-3, 11.31e-3, 15e-3, 20e-3] {
        sim.set_end(t);
        sim.run(&mut events, &mut Unmonitored).unwrap();
        let (r, v) = sim.state_of(0, t);
        let (z, vz) = stitched(&segments, charge / mass, z0, vz0, phi, t);
        assert!(
            (r.z - z).abs() < 1e-15,
            "t = {t}: z = {:?}, closed form {z:?} (off by {:e} m)",
            r.z,
            r.z - z
        );
        assert!(
            (v.z - vz).abs() < 1e-14,
            "t = {t}: vz = {:?}, closed form {vz:?}",
            v.z
        );
        let x = (1e-3 + vx0 * t).rem_euclid(2e-3);
        assert!(
            (r.x - x).abs() < 1e-15,
            "t = {t}: x = {:?}, want {x:?}",
            r.x
        );
        // The engine's field is the new segment from the change on.
        let k = segments.iter().rposition(|s| s.start <= t).unwrap();
        assert_eq!(sim.params().field.amplitude, segments[k].e0);
    }
    // A change is bookkeeping, not an event of the stream.
    assert!(
        events.0.is_empty(),
        "the flight hit something: {:?}",
        events.0
    );
}

/// The scene of a grain resting in a sub-threshold field (0.9 E1, 40 Hz)
/// whose amplitude steps to 1.5 E1 at `tc`.
fn step_scene(tc: f64) -> Scene {
    scene_with(&format!(
        "[field]
amplitude = {}
frequency = 40

[[field.schedule]]
start = {tc}
amplitude = {}
",
        0.9 * e1(),
        1.5 * e1()
    ))
}

fn resting_grain() -> [GrainInit; 1] {
    [GrainInit {
        position: Vector3::new(1e-3, 1e-3, RADIUS),
        velocity: Vector3::zeros(),
        radius: RADIUS,
        density: DENSITY,
        charge: None,
    }]
}

fn first_liftoff(scene: &Scene) -> f64 {
    let mut sim = Simulation::from_grains(Parameters::from_scene(scene), &resting_grain()).unwrap();
    let mut events = Recorder::default();
    sim.set_end(0.05);
    sim.run(&mut events, &mut Unmonitored).unwrap();
    let first = events.0.first().expect("the grain lifts off");
    assert_eq!(first.kind, EventKind::Liftoff);
    first.time
}

#[test]
fn liftoff_after_an_amplitude_step_is_at_the_analytic_instant() {
    let f = 40.0;
    // |sin(2 pi f t)| >= E1 / (1.5 E1) first holds at phase asin(2/3).
    let rise = (1.0f64 / 1.5).asin();
    // The step at phase 0.025 rad of the second period (below asin(2/3)):
    // the grain leaves at phase asin(2/3) of that period, t = (1 + rise/2pi)/f.
    let tc = (1.0 + 0.025 / TAU) / f;
    let want = (1.0 + rise / TAU) / f;
    let t = first_liftoff(&step_scene(tc));
    assert!(
        (t - want).abs() < 1e-15,
        "lift-off at {t:?} s, analytic {want:?} s"
    );
    // The step inside the window |E| >= E1 of the new amplitude (phase 1 rad
    // of the second period): the grain leaves at the step itself.
    let tc = (1.0 + 1.0 / TAU) / f;
    assert!((1.0f64).sin() >= 1.0 / 1.5);
    let t = first_liftoff(&step_scene(tc));
    assert!(
        (t - tc).abs() < 1e-15,
        "lift-off at {t:?} s, the step at {tc:?} s"
    );
}

#[test]
fn below_threshold_nothing_happens_until_the_step() {
    // Without the step the grain at 0.9 E1 never lifts.
    let scene = scene_with(&format!(
        "[field]\namplitude = {}\nfrequency = 40\n",
        0.9 * e1()
    ));
    let mut sim =
        Simulation::from_grains(Parameters::from_scene(&scene), &resting_grain()).unwrap();
    let mut events = Recorder::default();
    sim.run(&mut events, &mut Unmonitored).unwrap();
    assert!(events.0.is_empty());
}

#[test]
fn same_scene_same_bytes() {
    let dir = common::Scratch::new("same-bytes");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/inputs/good/field_schedule.toml");
    let events = common::assert_repeatable("field_schedule.toml", |k| {
        let args = ["run".as_ref(), scene.as_os_str()];
        common::events_file(&args, &dir.path(&format!("events-{k}.csv")))
    });
    assert!(events.len() > 1000, "the scene does something");
}
