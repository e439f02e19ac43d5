//! The time-stepped reference integrator (`edgran::reference::timestep`) against exact
//! results and against the event-driven engine.
//!
//! Expected values come from docs/model.md's formulas, derived here; where the
//! event engine is the reference (the DC shuttle current) two methods are
//! compared, not one checked against itself.

use edgran::engine::{Simulation, Unmonitored};
use edgran::error::Result;
use edgran::model::events::{EventHandler, EventKind, EventRecord};
use edgran::output::{RunFacts, Statistics};
use edgran::reference::timestep::{TimeStepOptions, TimeStepper};
use edgran::scene::{self, Scene};
use std::f64::consts::PI;
use std::path::Path;
use std::process::Command;

mod common;
use common::{Scratch, A, EPS0, G, RHO};

/// Collects the event stream.
#[derive(Default)]
struct Collector(Vec<EventRecord>);

impl EventHandler for Collector {
    fn on_event(&mut self, e: &EventRecord) -> Result<()> {
        self.0.push(*e);
        Ok(())
    }
}

fn shipped(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data")
        .join("scenes")
        .join(name);
    scene::load(&path, &[]).expect("shipped scene loads")
}

/// The time-stepped simulation of a scene from TOML text (`[grains]`
/// without its file key) and init rows `x, y, z, vx, vy, vz`.
fn stepper_with_grains(toml: &str, rows: &[[f64; 6]], dt: f64) -> TimeStepper {
    let scratch = Scratch::new("scene");
    let mut csv = String::from("x,y,z,vx,vy,vz\n");
    for r in rows {
        csv.push_str(&format!(
            "{:?},{:?},{:?},{:?},{:?},{:?}\n",
            r[0], r[1], r[2], r[3], r[4], r[5]
        ));
    }
    std::fs::write(scratch.path("init.csv"), csv).expect("init file");
    let text = format!(
        "{toml}\n[grains]\nradius = {A:?}\ndensity = {RHO:?}\ninit = \"file\"\nfile = \"init.csv\"\n"
    );
    let scene = scene::from_toml_str(&text, "test scene", scratch.dir(), &[]).expect("scene");
    TimeStepper::new(&scene, dt).expect("stepper")
}

fn run_stepper(sim: &mut TimeStepper) -> Vec<EventRecord> {
    let mut out = Collector::default();
    sim.run(&mut out, &mut Unmonitored).expect("run");
    out.0
}

fn summary_current(stats: &Statistics, t: f64, counters: &edgran::engine::Counters) -> f64 {
    let facts = RunFacts {
        grains: 1,
        simulated_time: t,
        wall_time: 1.0,
        interrupted: false,
        area: 1.0,
        volume: 1.0,
        periodic_kinetic_energy: None,
    };
    stats.summary(facts, counters).mean_current
}

// ---------------------------------------------------------------------------
// 1. Restitution of isolated impacts
// ---------------------------------------------------------------------------

/// A grain that meets the bottom plate at speed `v0` with no gravity and no
/// field; the onset falls at fraction `phase` of a step. Returns the rebound
/// speed over `v0`.
fn plate_rebound(e: f64, v0: f64, dt: f64, phase: f64) -> f64 {
    // The grain crosses z = a at t = (10 + phase) dt.
    let z0 = A + v0 * dt * (10.0 + phase);
    let toml = format!(
        "[cell]\ngap = 1.5e-3\nsize = [7e-3, 7e-3]\n[physics]\ngravity = 0.0\n\
         [contact]\nplate_restitution = {e:?}\nsettle_speed = 1e-9\n[run]\nduration = 1.0\n"
    );
    let mut sim = stepper_with_grains(&toml, &[[3.5e-3, 3.5e-3, z0, 0.0, 0.0, -v0]], dt);
    let tc = sim.contact_duration();
    sim.set_end((10.0 + phase) * dt + 3.0 * tc);
    let events = run_stepper(&mut sim);
    assert_eq!(events.len(), 1, "{events:?}");
    assert_eq!(events[0].kind, EventKind::Bottom);
    assert_eq!(events[0].normal_speed, v0, "no force before the contact");
    let (r, v) = sim.state_of(0);
    assert!(r.z > A, "the contact has ended");
    v.z / v0
}

/// Two grains meeting head on along x at relative speed `2 v0` (no gravity,
/// no field, mid-gap). Returns the relative separation speed over the
/// approach speed.
fn pair_rebound(e: f64, v0: f64, dt: f64, phase: f64) -> f64 {
    // Centre distance: contact at 2 a, closed at 2 v0 by t = (10 + phase) dt.
    let d = 2.0 * A + 2.0 * v0 * dt * (10.0 + phase);
    let (x1, x2) = (3.5e-3 - d / 2.0, 3.5e-3 + d / 2.0);
    let toml = format!(
        "[cell]\ngap = 1.5e-3\nsize = [7e-3, 7e-3]\n[physics]\ngravity = 0.0\n\
         [contact]\ngrain_restitution = {e:?}\n[run]\nduration = 1.0\n"
    );
    let z = 0.75e-3;
    let mut sim = stepper_with_grains(
        &toml,
        &[
            [x1, 3.5e-3, z, v0, 0.0, 0.0],
            [x2, 3.5e-3, z, -v0, 0.0, 0.0],
        ],
        dt,
    );
    let tc = sim.contact_duration();
    sim.set_end((10.0 + phase) * dt + 3.0 * tc);
    let events = run_stepper(&mut sim);
    assert_eq!(events.len(), 2, "{events:?}");
    assert!(events.iter().all(|e| e.kind == EventKind::Collision));
    assert_eq!((events[0].grain, events[0].partner), (0, Some(1)));
    assert_eq!((events[1].grain, events[1].partner), (1, Some(0)));
    assert!((events[0].normal_speed / (2.0 * v0) - 1.0).abs() < 1e-12);
    let (v1, v2) = (sim.state_of(0).1, sim.state_of(1).1);
    (v2.x - v1.x) / (2.0 * v0)
}

#[test]
fn isolated_impacts_rebound_with_the_restitution() {
    let dt = 1e-6;
    let mut worst: f64 = 0.0;
    for e in [1.0, 0.9, 0.8, 0.5] {
        for phase in [0.0, 0.13, 0.5, 0.77, 0.999] {
            for v0 in [0.05, 0.5] {
                let ew = plate_rebound(e, v0, dt, phase);
                let eg = pair_rebound(e, v0, dt, phase);
                println!("e = {e}: phase {phase} v0 {v0}: plate {ew:.6}, pair {eg:.6}");
                worst = worst.max((ew - e).abs()).max((eg - e).abs());
                assert!((ew - e).abs() < 1e-3, "plate: e = {e}, got {ew}");
                assert!((eg - e).abs() < 1e-3, "pair: e = {e}, got {eg}");
            }
        }
    }
    println!("worst restitution error {worst:.2e}");
}

// ---------------------------------------------------------------------------
// 2. Drop test: bounce times against the exact parabolas
// ---------------------------------------------------------------------------

#[test]
fn drop_test_bounce_times_converge_linearly() {
    let scene = shipped("drop.toml");
    let e = scene.contact.plate_restitution;
    // Released from rest at height h above the contact: first impact at
    // t0 = sqrt(2 h / g) with speed v0 = g t0; each rebound at e^k v0 flies
    // 2 e^k v0 / g.
    let h = 1.0175e-3 - A;
    let t0 = (2.0 * h / G).sqrt();
    let v0 = G * t0;
    let mut exact = vec![t0];
    for k in 1..4 {
        let last = *exact.last().unwrap();
        exact.push(last + 2.0 * e.powi(k) * v0 / G);
    }
    let mut errors = Vec::new();
    for dt in [1e-5, 1e-6] {
        let mut sim = TimeStepper::new(&scene, dt).expect("stepper");
        sim.set_end(exact[3] + 0.01);
        let bottoms: Vec<EventRecord> = run_stepper(&mut sim)
            .into_iter()
            .filter(|e| e.kind == EventKind::Bottom)
            .collect();
        let err: Vec<f64> = exact
            .iter()
            .zip(&bottoms)
            .map(|(x, b)| (b.time - x).abs())
            .collect();
        let tc = sim.contact_duration();
        println!("dt {dt:e}: bounce time errors {err:?} (t_c = {tc:e})");
        // Onsets are quantized to the step; each earlier soft contact delays
        // the next by about t_c.
        assert!(err[0] <= dt * (1.0 + 1e-9), "first impact within a step");
        for (k, &ek) in err.iter().enumerate() {
            assert!(ek <= k as f64 * 1.1 * tc + dt, "bounce {k}: {ek}");
        }
        assert!(
            (bottoms[0].normal_speed / v0 - 1.0).abs() < 1e-3,
            "impact speed {} vs {v0}",
            bottoms[0].normal_speed
        );
        errors.push(err);
    }
    for (k, (coarse, fine)) in errors[0].iter().zip(&errors[1]).enumerate().skip(1) {
        let ratio = coarse / fine;
        println!("bounce {k}: error ratio dt -> dt/10: {ratio:.2}");
        assert!(ratio > 7.0, "bounce {k}: error shrank only {ratio}x");
    }
}

#[test]
fn drop_test_settles_once() {
    let scene = shipped("drop.toml");
    let dt = 1e-6;
    let mut sim = TimeStepper::new(&scene, dt).expect("stepper");
    let events = run_stepper(&mut sim);
    let settles: Vec<&EventRecord> = events
        .iter()
        .filter(|e| e.kind == EventKind::Settle)
        .collect();
    assert_eq!(settles.len(), 1, "one settle");
    assert!(events.iter().all(|e| e.kind != EventKind::Liftoff));
    assert_eq!(events.last().unwrap().kind, EventKind::Settle);
    // The event engine's settle time, plus about one t_c per bounce.
    let mut exact = Simulation::new(&scene).expect("simulation");
    let mut reference = Collector::default();
    exact.run(&mut reference, &mut Unmonitored).expect("run");
    let ref_settle = reference
        .0
        .iter()
        .find(|e| e.kind == EventKind::Settle)
        .expect("engine settles");
    let bounces = reference.0.len() - 1;
    for (a, b) in events.iter().zip(&reference.0).skip(20) {
        println!(
            "{} {:.6} {:.4e} | {} {:.6} {:.4e}",
            a.kind.name(),
            a.time,
            a.normal_speed,
            b.kind.name(),
            b.time,
            b.normal_speed
        );
    }
    println!(
        "records: {} here, {} event engine",
        events.len(),
        reference.0.len()
    );
    // At speeds near g t_c the soft contact loses more than 1 - e (gravity
    // acts during the contact), so the last bounces come a little faster.
    assert!(events.len().abs_diff(reference.0.len()) <= 3);
    let delay = settles[0].time - ref_settle.time;
    let tc = sim.contact_duration();
    println!(
        "settle at {} s (event engine {} s): delay {delay:e} s = {:.2} t_c over {bounces} bounces",
        settles[0].time,
        ref_settle.time,
        delay / tc
    );
    assert!(delay > 0.0 && delay < 1.2 * bounces as f64 * tc);
    let (r, _) = sim.state_of(0);
    assert!((r.z - A).abs() < 1e-9, "at rest on the plate");
}

// ---------------------------------------------------------------------------
// 3. DC shuttle: the mean current against the event engine
// ---------------------------------------------------------------------------

/// Mean current over whole steady cycles: charge delivered to the top plate
/// between the top hits of the second half of the run over their time span.
fn steady_current(events: &[EventRecord]) -> f64 {
    let tops: Vec<&EventRecord> = events.iter().filter(|e| e.kind == EventKind::Top).collect();
    let half = tops.len() / 2;
    let delivered: f64 = tops[half + 1..].iter().map(|e| e.charge_delivered).sum();
    delivered / (tops[tops.len() - 1].time - tops[half].time)
}

#[test]
fn dc_shuttle_current_approaches_the_event_engine() {
    let scene = shipped("dc-shuttle.toml");
    let mut exact = Simulation::new(&scene).expect("simulation");
    let mut stats = Statistics::default();
    let mut reference = Collector::default();
    exact
        .run(&mut (&mut stats, &mut reference), &mut Unmonitored)
        .expect("run");
    let mean_ref = summary_current(&stats, exact.time(), exact.counters());
    let steady_ref = steady_current(&reference.0);
    let mut errors = Vec::new();
    for dt in [1e-5, 1e-6, 1e-7] {
        let started = std::time::Instant::now();
        let mut sim = TimeStepper::new(&scene, dt).expect("stepper");
        let mut stats = Statistics::default();
        let mut events = Collector::default();
        sim.run(&mut (&mut stats, &mut events), &mut Unmonitored)
            .expect("run");
        let wall = started.elapsed().as_secs_f64();
        let mean = summary_current(&stats, sim.time(), sim.counters());
        let steady = steady_current(&events.0);
        let (err_mean, err_steady) = (mean / mean_ref - 1.0, steady / steady_ref - 1.0);
        println!(
            "dt {dt:e}: summary current {mean:e} A ({err_mean:+.3e}), steady {steady:e} A \
             ({err_steady:+.3e}), max overlap {:.3} a, {wall:.2} s wall",
            sim.max_relative_overlap()
        );
        errors.push((err_mean.abs(), err_steady.abs()));
    }
    println!("event engine: summary {mean_ref:e} A, steady {steady_ref:e} A");
    // Each soft contact adds about t_c to a period of about 5 ms.
    assert!(
        errors[1].0 < 0.03 && errors[1].1 < 0.03,
        "within 3% at dt = 1e-6"
    );
    assert!(
        errors[2].0 < 0.005 && errors[2].1 < 0.005,
        "within 0.5% at dt = 1e-7"
    );
    assert!(errors[2].1 < errors[1].1 && errors[1].1 < errors[0].1);
}

// ---------------------------------------------------------------------------
// 4. Lift-off of the letter's single grain
// ---------------------------------------------------------------------------

#[test]
fn letter_grain_lifts_off_at_the_analytic_instant() {
    let scene = shipped("letter-single-grain.toml");
    let e0 = scene.field.amplitude;
    let f = scene.field.frequency;
    let e1 = common::e1();
    let t_lift = (e1 / e0).asin() / (2.0 * PI * f);
    for dt in [1e-5, 1e-6, 1e-7] {
        let mut sim = TimeStepper::new(&scene, dt).expect("stepper");
        sim.set_end(t_lift + 1e-3);
        let events = run_stepper(&mut sim);
        let lift = events
            .iter()
            .find(|e| e.kind == EventKind::Liftoff)
            .expect("lifts");
        let late = lift.time - t_lift;
        println!(
            "dt {dt:e}: lift-off at {} s, analytic {t_lift} s: {:+.2} dt",
            lift.time,
            late / dt
        );
        assert!(late.abs() <= 3.0 * dt, "lift-off {late:e} s off");
        // The contact charge of that instant, up to the field's change in a
        // step.
        let kq = 2.0 * PI.powi(3) / 3.0 * EPS0;
        let q = kq * A * A * e0 * (2.0 * PI * f * lift.time).sin();
        let w = 2.0 * PI * f;
        let tol = 3.0 * w * dt / (w * t_lift).tan();
        assert!(
            (lift.charge / q - 1.0).abs() < tol,
            "charge {:e} vs {q:e}",
            lift.charge
        );
    }
}

// ---------------------------------------------------------------------------
// 5. Many grains: an elastic gas in a periodic box
// ---------------------------------------------------------------------------

#[test]
fn periodic_elastic_gas_matches_the_event_engine_statistically() {
    // 200 grains of radius 50 um in a periodic millimetre cube (packing
    // fraction 0.105), no gravity, no field, elastic collisions.
    let text = "[cell]\ngap = 1e-3\nsize = [1e-3, 1e-3]\nwalls = \"periodic\"\n\
                [physics]\ngravity = 0.0\n\
                [grains]\ncount = 200\nradius = 50e-6\ndensity = 1000.0\ninit = \"gas\"\nspeed = 1.0\n\
                [run]\nduration = 3e-3\nseed = 7\n";
    let scene = scene::from_toml_str(text, "gas", Path::new("."), &[]).expect("scene");
    let mut exact = Simulation::new(&scene).expect("simulation");
    let ke0 = exact.kinetic_energy(0.0);
    let mut reference = Statistics::default();
    exact.run(&mut reference, &mut Unmonitored).expect("run");
    let facts = |t: f64| RunFacts {
        grains: 200,
        simulated_time: t,
        wall_time: 1.0,
        interrupted: false,
        area: 1e-6,
        volume: 1e-9,
        periodic_kinetic_energy: Some(ke0),
    };
    let want = reference.summary(facts(exact.time()), exact.counters());
    // Relative speeds reach a few m/s: t_c = 20 dt = 3 us keeps the
    // overlaps near 1% of a diameter.
    let dt = 1.5e-7;
    let started = std::time::Instant::now();
    let mut sim = TimeStepper::new(&scene, dt).expect("stepper");
    assert_eq!(sim.kinetic_energy(), ke0, "the same initial grains");
    let mut stats = Statistics::default();
    sim.run(&mut stats, &mut Unmonitored).expect("run");
    let got = stats.summary(facts(sim.time()), sim.counters());
    let ke1 = sim.kinetic_energy() + sim.contact_energy();
    println!(
        "collisions {} vs {} (event engine); rate {:.4e} vs {:.4e} /grain/s; mean impact speed {:.4} vs {:.4} m/s; \
         Z {:.4} vs {:.4}; energy drift {:+.2e}; max overlap {:.4} a; {} list rebuilds; {:.2} s wall",
        got.events["collision"] / 2,
        want.events["collision"] / 2,
        got.collisions_per_grain_per_second,
        want.collisions_per_grain_per_second,
        got.mean_grain_impact_speed,
        want.mean_grain_impact_speed,
        got.compressibility.unwrap(),
        want.compressibility.unwrap(),
        ke1 / ke0 - 1.0,
        sim.max_relative_overlap(),
        sim.neighbor_rebuilds(),
        started.elapsed().as_secs_f64()
    );
    let rate = got.collisions_per_grain_per_second / want.collisions_per_grain_per_second;
    assert!((rate - 1.0).abs() < 0.05, "collision rate ratio {rate}");
    let speed = got.mean_grain_impact_speed / want.mean_grain_impact_speed;
    assert!((speed - 1.0).abs() < 0.05, "impact speed ratio {speed}");
    assert!((ke1 / ke0 - 1.0).abs() < 1e-3, "elastic: energy kept");
}

// ---------------------------------------------------------------------------
// 6. What it refuses, and the command line
// ---------------------------------------------------------------------------

#[test]
fn unsupported_scenes_and_bad_steps_are_errors() {
    let mut scene = shipped("letter-single-grain.toml");
    for dt in [0.0, -1e-6, f64::NAN] {
        assert!(TimeStepper::new(&scene, dt).is_err());
    }
    let options = TimeStepOptions {
        dt: 1e-6,
        contact_steps: 2.0,
    };
    assert!(TimeStepper::with_options(&scene, options).is_err());
    scene.contact.charge_exchange = edgran::scene::ChargeExchange::Conductor;
    let err = TimeStepper::new(&scene, 1e-6).err().expect("refused");
    assert!(err.to_string().contains("contact.charge_exchange"), "{err}");
    scene.contact.charge_exchange = edgran::scene::ChargeExchange::None;
    scene.screening.enabled = true;
    let err = TimeStepper::new(&scene, 1e-6).err().expect("refused");
    assert!(err.to_string().contains("screening.enabled"), "{err}");
}

#[test]
fn command_line_selects_the_integrator() {
    let letter = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data")
        .join("scenes")
        .join("letter-single-grain.toml");
    let letter = letter.to_str().expect("path");
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_edgran"))
            .args(args)
            .output()
            .expect("the binary runs")
    };
    let out = run(&["run", letter, "--integrator", "timestep"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--dt"));
    let out = run(&["run", letter, "--dt", "1e-6"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--dt"));
    let out = run(&[
        "run",
        letter,
        "--integrator",
        "timestep",
        "--dt",
        "1e-5",
        "--duration",
        "0.1",
        "--events",
        "-",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.lines().count() > 5, "{stdout}");
    assert!(stdout.contains(",liftoff,"), "{stdout}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("simulated 0.1"), "{stderr}");
}
