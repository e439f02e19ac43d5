//! Single-grain physics against the exact checks of docs/model.md.
//!
//! Every expected value is derived here from the model's formulas (the
//! constants of docs/model.md's table, the charging law, the flight equation),
//! never taken from the engine. Each test shows its derivation in comments.

use edgran::engine::{Simulation, Unmonitored};
use edgran::error::Result;
use edgran::model::events::{EventHandler, EventKind, EventRecord};
use edgran::output::{RunFacts, Statistics};
use edgran::scene::{self, Scene};
use std::f64::consts::PI;
use std::path::Path;

mod common;
use common::{assert_repeatable_events, e1, Scratch};

// ---------------------------------------------------------------------------
// docs/model.md constants and the letter's grain and cell
// ---------------------------------------------------------------------------

/// Vacuum permittivity, F/m.
const EPS0: f64 = 8.8541878128e-12;
/// Apery's constant zeta(3).
const ZETA3: f64 = 1.2020569031595942;
/// Gravity, m/s^2.
const G: f64 = 9.81;
/// Radius of a 35 um copper grain, m.
const A: f64 = 17.5e-6;
/// Density of copper, kg/m^3.
const RHO: f64 = 8960.0;
/// Plate spacing of the letter's cell, m.
const H: f64 = 1.5e-3;
/// Lateral box side, m.
const SIDE: f64 = 7e-3;

/// Charge coefficient `kq = (2 pi^3 / 3) eps0`: `q = kq a^2 E` at contact.
fn kq() -> f64 {
    2.0 * PI.powi(3) / 3.0 * EPS0
}

/// Contact-force coefficient `kF = 4 pi eps0 (zeta3 + 1/6)`: `F = kF a^2 E^2`.
fn kf() -> f64 {
    4.0 * PI * EPS0 * (ZETA3 + 1.0 / 6.0)
}

/// Grain mass `m = 4/3 pi a^3 rho`.
fn mass() -> f64 {
    4.0 / 3.0 * PI * A.powi(3) * RHO
}

/// The distance the centre travels between the plate contacts, `L = H - 2a`.
fn travel() -> f64 {
    H - 2.0 * A
}

/// The field of docs/model.md: `E(t) = E0 sin(2 pi f t + phi)`, `E0` for DC.
fn field(e0: f64, f: f64, phi: f64, t: f64) -> f64 {
    if f == 0.0 {
        e0
    } else {
        e0 * (2.0 * PI * f * t + phi).sin()
    }
}

/// docs/model.md's rule at the bottom plate, checked on one `bottom` or `settle`
/// record: the grain settles exactly when its rebound speed `e |vz|` is
/// below the settle speed and the contact force is below `m g` (`|E| <
/// E1`); otherwise it rebounds at `e |vz|`. A settled grain rests on the
/// plate with the contact charge of that instant.
fn check_bottom_rule(ev: &EventRecord, e0: f64, f: f64, phi: f64, e: f64, settle: f64) {
    let field_now = field(e0, f, phi, ev.time).abs();
    let rebound = e * ev.normal_speed;
    // Too close to a threshold for round-off to decide: skip the rule.
    let borderline = (field_now / e1() - 1.0).abs() < 1e-9 || (rebound / settle - 1.0).abs() < 1e-9;
    let should_settle = rebound < settle && field_now < e1();
    match ev.kind {
        EventKind::Bottom => {
            assert!(
                borderline || !should_settle,
                "should have settled: {ev:?}, |E| = {} E1",
                field_now / e1()
            );
            assert_rel("rebound speed", ev.velocity.z, rebound, 1e-12);
        }
        EventKind::Settle => {
            assert!(
                borderline || should_settle,
                "should not have settled: {ev:?}, |E| = {} E1",
                field_now / e1()
            );
            assert_eq!(ev.velocity.norm(), 0.0, "{ev:?}");
            assert_eq!(ev.position.z, A, "{ev:?}");
        }
        other => panic!("{other:?} is no bottom-plate event"),
    }
    assert_rel(
        "contact charge at the bottom plate",
        ev.charge,
        kq() * A * A * field(e0, f, phi, ev.time),
        1e-9,
    );
}

// ---------------------------------------------------------------------------
// Assertions
// ---------------------------------------------------------------------------

fn assert_rel(what: &str, got: f64, want: f64, tol: f64) {
    let err = ((got - want) / want).abs();
    assert!(
        err <= tol,
        "{what}: got {got:e}, expected {want:e} (relative error {err:e} > {tol:e})"
    );
}

fn assert_abs(what: &str, got: f64, want: f64, tol: f64) {
    let err = (got - want).abs();
    assert!(
        err <= tol,
        "{what}: got {got:e}, expected {want:e} (error {err:e} > {tol:e})"
    );
}

// ---------------------------------------------------------------------------
// Scenes and runs
// ---------------------------------------------------------------------------

/// Collects the event stream.
#[derive(Default)]
struct Collector(Vec<EventRecord>);

impl EventHandler for Collector {
    fn on_event(&mut self, e: &EventRecord) -> Result<()> {
        self.0.push(*e);
        Ok(())
    }
}

/// How the grains start.
#[derive(Clone, Debug)]
enum Start {
    /// `count` grains resting on the bottom plate (`init = "rest"`).
    Rest(usize),
    /// Rows `x, y, z, vx, vy, vz` of an init file.
    File(Vec<[f64; 6]>),
}

/// A scene in the letter's cell with copper grains; the fields say what
/// differs between tests.
#[derive(Clone, Debug)]
struct Spec {
    amplitude: f64,
    frequency: f64,
    phase: f64,
    gravity: f64,
    restitution: f64,
    roughness: f64,
    settle_speed: f64,
    duration: f64,
    seed: u64,
    start: Start,
}

impl Default for Spec {
    /// The letter's single grain: 40 Hz, E0 = 1.5 E1.
    fn default() -> Self {
        Spec {
            amplitude: 1.5 * e1(),
            frequency: 40.0,
            phase: 0.0,
            gravity: G,
            restitution: 0.9,
            roughness: 0.0,
            settle_speed: 1e-3,
            duration: 1.0,
            seed: 1,
            start: Start::Rest(1),
        }
    }
}

impl Spec {
    /// The scene file text (floats in round-trip form).
    fn toml(&self) -> String {
        let grains = match &self.start {
            Start::Rest(n) => format!("count = {n}\ninit = \"rest\"\n"),
            Start::File(_) => "init = \"file\"\nfile = \"init.csv\"\n".to_string(),
        };
        format!(
            "[cell]\ngap = {H:?}\nsize = [{SIDE:?}, {SIDE:?}]\n\
             [field]\namplitude = {:?}\nfrequency = {:?}\nphase = {:?}\n\
             [physics]\ngravity = {:?}\n\
             [grains]\nradius = {A:?}\ndensity = {RHO:?}\n{grains}\
             [contact]\nplate_restitution = {:?}\nplate_roughness = {:?}\nsettle_speed = {:?}\n\
             [run]\nduration = {:?}\nseed = {}\n",
            self.amplitude,
            self.frequency,
            self.phase,
            self.gravity,
            self.restitution,
            self.roughness,
            self.settle_speed,
            self.duration,
            self.seed,
        )
    }

    /// A simulation of this scene at `t = 0`.
    fn simulation(&self) -> Simulation {
        let dir = Scratch::new("scene");
        if let Start::File(rows) = &self.start {
            let mut csv = String::from("x,y,z,vx,vy,vz\n");
            for r in rows {
                csv.push_str(&format!(
                    "{:?},{:?},{:?},{:?},{:?},{:?}\n",
                    r[0], r[1], r[2], r[3], r[4], r[5]
                ));
            }
            std::fs::write(dir.path("init.csv"), csv).expect("init file");
        }
        let scene =
            scene::from_toml_str(&self.toml(), "test scene", dir.dir(), &[]).expect("scene");
        Simulation::new(&scene).expect("simulation")
    }

    /// All events of the run.
    fn events(&self) -> Vec<EventRecord> {
        run_to_end(self.simulation())
    }

    /// The first `n` events (fewer if the run ends first).
    fn first_events(&self, n: usize) -> Vec<EventRecord> {
        let mut sim = self.simulation();
        let mut out = Collector::default();
        while out.0.len() < n && sim.step(&mut out).expect("step") {}
        out.0.truncate(n);
        out.0
    }
}

fn run_to_end(mut sim: Simulation) -> Vec<EventRecord> {
    let mut out = Collector::default();
    sim.run(&mut out, &mut Unmonitored).expect("run");
    out.0
}

/// A shipped scene.
fn shipped(name: &str, overrides: &[&str]) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data")
        .join("scenes")
        .join(name);
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    scene::load(&path, &overrides).expect("shipped scene loads")
}

/// A grain at the centre of the box.
fn centre(z: f64, vz: f64) -> [f64; 6] {
    [SIDE / 2.0, SIDE / 2.0, z, 0.0, 0.0, vz]
}

fn kinds(events: &[EventRecord]) -> Vec<&'static str> {
    events.iter().map(|e| e.kind.name()).collect()
}

// ---------------------------------------------------------------------------
// 1. Lift-off threshold and instant
// ---------------------------------------------------------------------------

#[test]
fn liftoff_field_and_instant() {
    // E1 = sqrt(rho g a / (3 eps0 (zeta3 + 1/6))); 1 kV/cm = 1e5 V/m.
    let e1_kv_per_cm = e1() / 1e5;
    assert!(
        (e1_kv_per_cm - 2.0569).abs() < 0.5e-4,
        "E1 = {e1_kv_per_cm} kV/cm, docs/model.md says 2.0569"
    );
    // The same threshold from the force balance kF a^2 E1^2 = m g.
    assert_rel(
        "E1 from kF a^2 E^2 = m g",
        (mass() * G / (kf() * A * A)).sqrt(),
        e1(),
        1e-14,
    );

    let e0 = 1.5 * e1();
    let f = 40.0;
    let w = 2.0 * PI * f;
    let s = e1() / e0;
    // (phase, first instant t >= 0 with |sin(w t + phi)| >= s = E1/E0).
    let cases = [
        // phi = 0: t_L = asin(E1/E0) / (2 pi f).
        (0.0, s.asin() / w),
        // 0 < phi < asin s: the same lobe, reached earlier.
        (0.3, (s.asin() - 0.3) / w),
        // sin(2.5) = 0.598 < 2/3, past the positive window: wait for the
        // negative lobe, w t + phi = pi + asin s.
        (2.5, (PI + s.asin() - 2.5) / w),
        // phi = -0.5: |sin| falls to 0 at phase 0, then reaches s at phase
        // asin s: w t = asin s + 0.5.
        (-0.5, (s.asin() + 0.5) / w),
        // |sin(2.0)| = 0.909 >= 2/3: lifts at once.
        (2.0, 0.0),
    ];
    for (phi, want) in cases {
        let spec = Spec {
            amplitude: e0,
            frequency: f,
            phase: phi,
            ..Spec::default()
        };
        let events = spec.first_events(1);
        assert_eq!(kinds(&events), ["liftoff"], "phi = {phi}");
        let lift = events[0];
        if want == 0.0 {
            assert_eq!(lift.time, 0.0, "phi = {phi}: lifts at once");
        } else {
            assert_rel(
                &format!("lift-off time, phi = {phi}"),
                lift.time,
                want,
                1e-12,
            );
        }
        assert_eq!(
            common::next_liftoff(0.0, e0, f, phi, e1()),
            want,
            "phi = {phi}"
        );
        // At lift-off: z = a, v = 0, q = kq a^2 E(t_L) (= +-kq a^2 E1 when
        // the threshold is crossed, not at once).
        assert_eq!(lift.position.z, A);
        assert_eq!(lift.velocity.norm(), 0.0);
        let q = kq() * A * A * field(e0, f, phi, want);
        assert_rel(
            &format!("lift-off charge, phi = {phi}"),
            lift.charge,
            q,
            1e-12,
        );
        if want > 0.0 {
            assert_rel(
                &format!("|q| at threshold, phi = {phi}"),
                lift.charge.abs(),
                kq() * A * A * e1(),
                1e-12,
            );
        }
    }
}

// ---------------------------------------------------------------------------
// 2. DC shuttle
// ---------------------------------------------------------------------------

/// Closed-form flight time over a distance `l` from launch speed `u` with a
/// constant acceleration `acc` along the motion:
/// `l = u T + acc T^2 / 2`, `v = sqrt(u^2 + 2 acc l)`, `T = (v - u) / acc =
/// 2 l / (u + v)` (the last form free of cancellation).
fn flight(u: f64, acc: f64, l: f64) -> (f64, f64) {
    let v = (u * u + 2.0 * acc * l).sqrt();
    (2.0 * l / (u + v), v)
}

#[test]
fn dc_shuttle_period_two_orbit_and_current() {
    let scene = shipped("dc-shuttle.toml", &[]);
    assert_eq!(scene.grains.radius, A);
    assert_eq!(scene.cell.gap, H);
    let e0 = scene.field.amplitude;
    let e = scene.contact.plate_restitution;
    let duration = scene.run.duration;
    assert_eq!(scene.field.frequency, 0.0, "a DC scene");

    // Charges: +kq a^2 E0 after the bottom plate, -kq a^2 E0 after the top.
    let q = kq() * A * A * e0;
    // Electric acceleration |q| E0 / m; the grain moves up with A_el - g and
    // down with A_el + g (field and gravity both push it down after the top).
    let a_el = q * e0 / mass();
    let up = a_el - G;
    let down = a_el + G;
    assert!(up > 0.0, "E0 = 2 E1 lifts: kq/kF * 4 g > g");
    let l = travel();

    // Period-2 fixed point of the rebound speeds: u at the bottom, w at the
    // top. Arrival speeds sqrt(u^2 + 2 up L) and sqrt(w^2 + 2 down L), each
    // rebound multiplies by e:
    //   w^2 = e^2 (u^2 + 2 up L),  u^2 = e^2 (w^2 + 2 down L)
    // so u^2 (1 - e^4) = 2 e^2 L (down + e^2 up) and symmetrically
    //   u^2 = 2 e^2 L (down + e^2 up) / (1 - e^4),
    //   w^2 = 2 e^2 L (up + e^2 down) / (1 - e^4).
    let e2 = e * e;
    let u_star = (2.0 * e2 * l * (down + e2 * up) / (1.0 - e2 * e2)).sqrt();
    let w_star = (2.0 * e2 * l * (up + e2 * down) / (1.0 - e2 * e2)).sqrt();
    let (t_up, v_top) = flight(u_star, up, l);
    let (t_down, v_bottom) = flight(w_star, down, l);
    // Consistency of the fixed point: the rebounds reproduce u*, w*.
    assert_rel("e v_top = w*", e * v_top, w_star, 1e-14);
    assert_rel("e v_bottom = u*", e * v_bottom, u_star, 1e-14);
    let period = t_up + t_down;

    let events = run_to_end(Simulation::new(&scene).expect("simulation"));
    assert_eq!(events[0].kind, EventKind::Liftoff);
    assert_eq!(
        events[0].time, 0.0,
        "in a DC field above E1 the grain lifts at once"
    );
    assert!(
        events.iter().all(|ev| ev.kind != EventKind::Settle),
        "|E| = E0 > E1 always: never settles"
    );

    // The whole sequence, transient included, from the same map iterated
    // here from rest: liftoff, then top, bottom, top, bottom, ...
    let mut t = 0.0;
    let mut u = 0.0;
    let mut analytic_tops = 0u64;
    for (k, ev) in events.iter().enumerate().skip(1) {
        let going_up = k % 2 == 1;
        let (dt, arrival) = if going_up {
            flight(u, up, l)
        } else {
            flight(u, down, l)
        };
        t += dt;
        u = e * arrival;
        let (kind, charge) = if going_up {
            (EventKind::Top, -q)
        } else {
            (EventKind::Bottom, q)
        };
        assert_eq!(ev.kind, kind, "event {k} at t = {}", ev.time);
        assert_rel(&format!("time of event {k}"), ev.time, t, 1e-9);
        assert_rel(
            &format!("impact speed of event {k}"),
            ev.normal_speed,
            arrival,
            1e-9,
        );
        assert_rel(&format!("charge after event {k}"), ev.charge, charge, 1e-12);
        assert_rel(
            &format!("rebound of event {k}"),
            ev.velocity.z.abs(),
            u,
            1e-9,
        );
        if going_up {
            analytic_tops += 1;
            // Delivers +q, takes -q: 2 kq a^2 E0 into the top plate.
            assert_rel(
                "charge delivered at the top",
                ev.charge_delivered,
                2.0 * q,
                1e-12,
            );
        }
    }
    // The analytic sequence continues past the end of the run, not inside.
    let next_up = events.last().map(|e| e.kind) != Some(EventKind::Top);
    let (dt, _) = flight(u, if next_up { up } else { down }, l);
    assert!(
        t + dt > duration,
        "the run stopped before the next analytic hit at {}",
        t + dt
    );
    assert!(events.len() > 200, "{} events", events.len());

    // Steady state: the last full cycle against the closed-form fixed point.
    let tops: Vec<&EventRecord> = events.iter().filter(|e| e.kind == EventKind::Top).collect();
    // (the last top hit with a bottom hit after it)
    let last_top = (1..events.len() - 1)
        .rev()
        .find(|&k| events[k].kind == EventKind::Top)
        .expect("top hits");
    let (bottom_before, top, bottom_after) =
        (events[last_top - 1], events[last_top], events[last_top + 1]);
    assert_eq!(bottom_before.kind, EventKind::Bottom);
    assert_eq!(bottom_after.kind, EventKind::Bottom);
    assert_rel(
        "steady up flight",
        top.time - bottom_before.time,
        t_up,
        1e-9,
    );
    assert_rel(
        "steady down flight",
        bottom_after.time - top.time,
        t_down,
        1e-9,
    );
    assert_rel("steady top impact speed", top.normal_speed, v_top, 1e-9);
    assert_rel(
        "steady bottom impact speed",
        bottom_after.normal_speed,
        v_bottom,
        1e-9,
    );
    assert_rel(
        "steady bottom rebound",
        bottom_after.velocity.z,
        u_star,
        1e-9,
    );
    assert_rel("steady top rebound", -top.velocity.z, w_star, 1e-9);

    // Current: 2 kq a^2 E0 per period. Over whole steady cycles (the second
    // half of the run) from the events:
    let current = 2.0 * q / period;
    let half = tops.len() / 2;
    let (first, last) = (tops[half], tops[tops.len() - 1]);
    let delivered: f64 = tops[half + 1..].iter().map(|e| e.charge_delivered).sum();
    assert_rel(
        "steady current from events",
        delivered / (last.time - first.time),
        current,
        1e-9,
    );

    // A negative DC field is the mirror image: the same times and speeds,
    // every charge reversed (q E0 and so the forces are unchanged).
    let mut mirrored = scene.clone();
    mirrored.field.amplitude = -e0;
    let mirror = run_to_end(Simulation::new(&mirrored).expect("simulation"));
    assert_eq!(mirror.len(), events.len());
    for (a, b) in events.iter().zip(&mirror) {
        assert_eq!(
            (a.kind, a.time, a.position, a.velocity, a.normal_speed),
            (b.kind, b.time, b.position, b.velocity, b.normal_speed)
        );
        assert_eq!(a.charge, -b.charge);
    }

    // The summary's mean current: charge into the top plate / duration.
    let mut sim = Simulation::new(&scene).expect("simulation");
    let mut stats = Statistics::default();
    sim.run(&mut stats, &mut Unmonitored).expect("run");
    let facts = RunFacts {
        grains: 1,
        simulated_time: sim.time(),
        wall_time: 1.0,
        interrupted: false,
        area: SIDE * SIDE,
        volume: SIDE * SIDE * H,
        periodic_kinetic_energy: None,
    };
    let summary = stats.summary(facts, sim.counters());
    assert_eq!(summary.simulated_time, duration);
    assert_eq!(summary.events["top"], analytic_tops);
    // Exactly: the analytic number of top hits in the run times 2 q.
    assert_rel(
        "summary mean current (analytic count of top hits)",
        summary.mean_current,
        analytic_tops as f64 * 2.0 * q / duration,
        1e-12,
    );
    // Against the steady current: the count differs from duration / period
    // by the start-up (the first flight from rest is slower) and the
    // partial last cycle, a few periods at most.
    assert_rel(
        "summary mean current vs steady state",
        summary.mean_current,
        current,
        4.0 * period / duration,
    );
}

// ---------------------------------------------------------------------------
// 3. First AC flight and the grazing frequency
// ---------------------------------------------------------------------------

/// The first flight in units of the field phase. After lift-off at tau1
/// (sin tau1 = E1/E0) with q = kq a^2 E1, the electric acceleration is
/// q E0 sin(tau) / m = (kq a^2 E1 E0 / m) sin tau, and since a^2 / m =
/// g / (kF E1^2) this is g kappa sin tau with kappa = (kq/kF) E0/E1. So
/// d^2 z / d tau^2 = (g / w^2) (kappa sin tau - 1), z = z' = 0 at tau1:
///   Z'(tau) = kappa (cos tau1 - cos tau) - (tau - tau1)
///   Z(tau)  = kappa [(tau - tau1) cos tau1 - (sin tau - sin tau1)] - (tau - tau1)^2 / 2
/// and the height above the bottom contact is (g / w^2) Z(tau).
struct FirstFlight {
    kappa: f64,
    tau1: f64,
}

impl FirstFlight {
    fn new(e0: f64) -> Self {
        FirstFlight {
            kappa: kq() / kf() * e0 / e1(),
            tau1: (e1() / e0).asin(),
        }
    }

    fn z(&self, tau: f64) -> f64 {
        let s = tau - self.tau1;
        self.kappa * (s * self.tau1.cos() - (tau.sin() - self.tau1.sin())) - 0.5 * s * s
    }

    fn dz(&self, tau: f64) -> f64 {
        self.kappa * (self.tau1.cos() - tau.cos()) - (tau - self.tau1)
    }

    /// Scans `f` from `lo` in steps `step` for its first sign change from
    /// positive to non-positive and bisects it to round-off.
    fn first_fall(f: impl Fn(f64) -> f64, lo: f64, step: f64, max: f64) -> f64 {
        let mut a = lo;
        assert!(f(a) > 0.0);
        let mut b = a + step;
        while f(b) > 0.0 {
            a = b;
            b += step;
            assert!(b < max, "no sign change before {max}");
        }
        Self::bisect(f, a, b)
    }

    /// The root of `f` in `[a, b]` with `f(a) > 0 >= f(b)`, to round-off.
    fn bisect(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
        assert!(f(a) > 0.0 && f(b) <= 0.0, "no bracket [{a}, {b}]");
        loop {
            let m = 0.5 * (a + b);
            if m <= a || m >= b {
                return m;
            }
            if f(m) > 0.0 {
                a = m;
            } else {
                b = m;
            }
        }
    }

    /// The apex: the first zero of Z' after tau1 (Z'' = kq/kF - 1 > 0 at
    /// tau1, so Z' starts positive; Z' <= 2 kappa - (tau - tau1) < 0 for
    /// tau > tau1 + 2 kappa, so it has one).
    fn apex(&self) -> f64 {
        let start = self.tau1 + 1e-3;
        Self::first_fall(
            |t| self.dz(t),
            start,
            1e-3,
            self.tau1 + 2.0 * self.kappa + 1.0,
        )
    }

    /// The landing phase: the first zero of Z after the apex.
    fn landing(&self) -> f64 {
        Self::first_fall(|t| self.z(t), self.apex(), 1e-3, self.tau1 + 100.0)
    }
}

#[test]
fn first_ac_flight_and_grazing_frequency() {
    let e0 = 1.5 * e1();
    let flight = FirstFlight::new(e0);
    let apex = flight.apex();
    let z_max = flight.z(apex);
    let landing = flight.landing();
    // The apex is the highest point of the whole first flight (no second
    // rise before landing): sample densely.
    let n = 100_000;
    for k in 0..=n {
        let tau = flight.tau1 + (landing - flight.tau1) * k as f64 / n as f64;
        assert!(
            flight.z(tau) <= z_max * (1.0 + 1e-14),
            "Z({tau}) = {} above the apex value {z_max}",
            flight.z(tau)
        );
    }
    // The apex reaches the top contact when (g / w^2) Z_max >= L:
    // f_c = sqrt(g Z_max / L) / (2 pi).
    let f_c = (G * z_max / travel()).sqrt() / (2.0 * PI);
    assert!(
        (f_c - 17.18).abs() < 0.005,
        "f_c = {f_c} Hz, docs/model.md: about 17.18 Hz"
    );

    let base = Spec {
        amplitude: e0,
        duration: 0.5,
        ..Spec::default()
    };

    // At f = f_c (1 -+ eps) the apex (g / w^2) Z_max = L / (1 -+ eps)^2 is
    // about 2 eps L above (below) the top contact: 3 nm for eps = 1e-6,
    // 0.3 pm for eps = 1e-10 (a thousand ulps of z).
    for eps in [1e-6, 1e-10] {
        let f = f_c * (1.0 - eps);
        let below = Spec {
            frequency: f,
            ..base.clone()
        }
        .first_events(2);
        assert_eq!(kinds(&below), ["liftoff", "top"], "at f = f_c (1 - {eps})");
        assert_rel("lift-off", below[0].time, flight.tau1 / 2.0 / PI / f, 1e-12);
        // The top hit is the first root of (g / w^2) Z = L, i.e.
        // Z = L w^2 / g = Z_max (1 - eps)^2, on the rising side of the apex
        // where Z increases (Z' > 0 between tau1 and the apex).
        let w = 2.0 * PI * f;
        let level = travel() * w * w / G;
        let tau_top = FirstFlight::bisect(|t| level - flight.z(t), flight.tau1, apex);
        assert_rel(
            &format!("grazing top hit, eps = {eps}"),
            below[1].time,
            tau_top / w,
            1e-9,
        );

        let f = f_c * (1.0 + eps);
        let above = Spec {
            frequency: f,
            ..base.clone()
        }
        .first_events(2);
        assert_eq!(
            kinds(&above),
            ["liftoff", "bottom"],
            "at f = f_c (1 + {eps})"
        );
        let w = 2.0 * PI * f;
        assert_rel(
            &format!("landing near f_c, eps = {eps}"),
            above[1].time,
            landing / w,
            1e-9,
        );
    }

    // The letter's 40 Hz: the landing at Z(tau) = 0.
    for f in [20.0, 40.0, 100.0] {
        let events = Spec {
            frequency: f,
            ..base.clone()
        }
        .first_events(2);
        let w = 2.0 * PI * f;
        assert_eq!(kinds(&events), ["liftoff", "bottom"], "f = {f} Hz");
        assert_rel(
            &format!("landing at {f} Hz"),
            events[1].time,
            landing / w,
            1e-9,
        );
        // The landing speed: (g / w) |Z'(tau_land)|.
        assert_rel(
            &format!("landing speed at {f} Hz"),
            events[1].normal_speed,
            G / w * flight.dz(landing).abs(),
            1e-9,
        );
    }
}

// ---------------------------------------------------------------------------
// 4. Drop test
// ---------------------------------------------------------------------------

/// The settle time of a grain dropped from rest at height `h` on a plate of
/// restitution `e` with settle speed `s`, and the number of rebounds.
///
/// The first fall takes sqrt(2h/g) and ends at v0 = sqrt(2 g h). At the
/// impact at speed v_k = e^k v0 the rebound is e v_k = v_{k+1}: if it is
/// below s the grain settles there, otherwise it flies 2 v_{k+1} / g and
/// hits again at v_{k+1}. With K rebounds (v_1 .. v_K >= s, v_{K+1} < s):
///   T = sqrt(2h/g) + sum_{k=1}^{K} 2 e^k v0 / g
///     = sqrt(2h/g) [1 + 2 e (1 - e^K) / (1 - e)]      (2 v0 / g = 2 sqrt(2h/g)).
fn drop_settle_time(h: f64, e: f64, s: f64) -> (f64, usize) {
    let v0 = (2.0 * G * h).sqrt();
    let mut k = 0;
    while e.powi(k as i32 + 1) * v0 >= s {
        k += 1;
    }
    // No rebound within round-off of the settle speed (the count would be
    // ambiguous).
    for j in 1..=k + 1 {
        let v = e.powi(j as i32) * v0;
        assert!(
            (v / s - 1.0).abs() > 1e-6,
            "rebound {j} = {v} too close to {s}"
        );
    }
    let t0 = (2.0 * h / G).sqrt();
    (
        t0 * (1.0 + 2.0 * e * (1.0 - e.powi(k as i32)) / (1.0 - e)),
        k,
    )
}

#[test]
fn drop_test_settles_after_geometric_series() {
    // The shipped drop: the init file's z minus a is the drop height.
    let csv =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/drop.csv"))
            .expect("drop.csv");
    let row: Vec<f64> = csv
        .lines()
        .nth(1)
        .expect("one grain")
        .split(',')
        .map(|x| x.trim().parse().expect("number"))
        .collect();
    let z0: f64 = row[2];

    for settle_speed in [1e-4, 1e-9] {
        let scene = shipped(
            "drop.toml",
            &[&format!("contact.settle_speed={settle_speed:?}")],
        );
        assert_eq!(scene.field.amplitude, 0.0);
        assert_eq!(scene.physics.gravity, G);
        let a = scene.grains.radius;
        let e = scene.contact.plate_restitution;
        let h = z0 - a;
        let (want, rebounds) = drop_settle_time(h, e, settle_speed);

        let events = run_to_end(Simulation::new(&scene).expect("simulation"));
        let last = events.last().expect("events");
        assert_eq!(
            last.kind,
            EventKind::Settle,
            "settle_speed = {settle_speed}"
        );
        assert_eq!(
            events.len(),
            rebounds + 1,
            "settle_speed = {settle_speed}: {rebounds} rebounds, then the settle"
        );
        assert!(events[..rebounds]
            .iter()
            .all(|e| e.kind == EventKind::Bottom));
        assert_rel(
            &format!("settle time, settle_speed = {settle_speed}"),
            last.time,
            want,
            1e-12,
        );
        assert_eq!(last.velocity.norm(), 0.0);
        assert_eq!(last.position.z, a);
        // The first impact after the free fall: sqrt(2h/g), speed sqrt(2 g h).
        assert_rel("first fall", events[0].time, (2.0 * h / G).sqrt(), 1e-14);
        assert_rel(
            "first impact speed",
            events[0].normal_speed,
            (2.0 * G * h).sqrt(),
            1e-14,
        );

        // The infinite series sqrt(2h/g) (1 + e) / (1 - e) exceeds the
        // settle time by exactly the truncated tail
        //   sum_{k > K} 2 e^k v0 / g = 2 sqrt(2h/g) e^(K+1) / (1 - e).
        let t0 = (2.0 * h / G).sqrt();
        let limit = t0 * (1.0 + e) / (1.0 - e);
        let tail = 2.0 * t0 * e.powi(rebounds as i32 + 1) / (1.0 - e);
        assert!(
            last.time < limit,
            "{} not below the limit {limit}",
            last.time
        );
        assert_rel(
            &format!("truncated tail, settle_speed = {settle_speed}"),
            limit - last.time,
            tail,
            1e-12 * limit / tail,
        );
        if settle_speed == 1e-9 {
            assert_rel("near the limit", last.time, limit, 1e-7);
        }
    }
}

// ---------------------------------------------------------------------------
// 5. A 10 kHz field
// ---------------------------------------------------------------------------

/// docs/model.md's closed-form height after an event record (the grain's state
/// just after it), at absolute time t:
///   z(t) = z0 + v0 T - g T^2 / 2
///          + (q E0 / (m w^2)) [-sin(w t + phi) + sin(w t0 + phi) + w T cos(w t0 + phi)]
fn closed_form_z(ev: &EventRecord, e0: f64, f: f64, phi: f64, t: f64) -> f64 {
    let w = 2.0 * PI * f;
    let t0 = ev.time;
    let dt = t - t0;
    let b = ev.charge * e0 / mass();
    ev.position.z + ev.velocity.z * dt - 0.5 * G * dt * dt
        + b / (w * w)
            * (-(w * t + phi).sin() + (w * t0 + phi).sin() + w * dt * (w * t0 + phi).cos())
}

#[test]
fn ten_kilohertz_field_keeps_the_grain_in_the_gap() {
    // With a settle speed of 1e-5 m/s the grain chatters without ever
    // settling (impacts at a few mm/s); with 1e-3 m/s it settles after
    // nearly every hop and lifts off again at the next |E| = E1.
    for settle_speed in [1e-5, 1e-3] {
        ten_kilohertz_run(settle_speed);
    }
}

fn ten_kilohertz_run(settle_speed: f64) {
    let (e0, f, phi) = (3.0 * e1(), 1e4, 0.0);
    let spec = Spec {
        amplitude: e0,
        frequency: f,
        phase: phi,
        restitution: 0.9,
        settle_speed,
        duration: 1.0,
        ..Spec::default()
    };
    let events = spec.first_events(400);
    assert!(events.len() >= 300, "only {} events", events.len());
    let settles = events
        .iter()
        .filter(|e| e.kind == EventKind::Settle)
        .count();
    if settle_speed > 1e-4 {
        assert!(settles > 50, "{settles} settles");
    }

    // Lift-off at asin(E1 / E0) / (2 pi f).
    assert_eq!(events[0].kind, EventKind::Liftoff);
    let w = 2.0 * PI * f;
    assert_rel(
        "lift-off at 10 kHz",
        events[0].time,
        (1.0f64 / 3.0).asin() / w,
        1e-12,
    );

    let (lo, hi) = (A, H - A);
    let tol = 1e-12;
    for pair in events.windows(2) {
        let (ev, next) = (pair[0], pair[1]);
        assert!(
            next.time > ev.time,
            "times not increasing: {ev:?} then {next:?}"
        );
        for e in [ev, next] {
            assert!(
                e.position.z >= lo && e.position.z <= hi,
                "event outside the gap: {e:?}"
            );
        }
        if matches!(next.kind, EventKind::Bottom | EventKind::Settle) {
            check_bottom_rule(&next, e0, f, phi, spec.restitution, settle_speed);
        }
        if ev.kind == EventKind::Settle {
            // Rests until the next instant with |E| >= E1.
            assert_eq!(next.kind, EventKind::Liftoff);
            assert_rel(
                "lift-off after a settle",
                next.time,
                common::next_liftoff(ev.time, e0, f, phi, e1()),
                1e-12,
            );
            continue;
        }
        // The flight from `ev` ends on the plate `next` names ...
        let plate = match next.kind {
            EventKind::Top => hi,
            EventKind::Bottom | EventKind::Settle => lo,
            other => panic!("unexpected {other:?} of a single grain"),
        };
        assert_abs(
            &format!("closed-form height at the hit at t = {}", next.time),
            closed_form_z(&ev, e0, f, phi, next.time),
            plate,
            tol,
        );
        // ... and stays inside the gap until then (a missed root would take
        // the grain through an electrode).
        let samples = 200;
        for k in 1..samples {
            let t = ev.time + (next.time - ev.time) * k as f64 / samples as f64;
            let z = closed_form_z(&ev, e0, f, phi, t);
            assert!(
                z >= lo - tol && z <= hi + tol,
                "flight from {ev:?} leaves the gap at t = {t}: z - a = {:e}",
                z - lo
            );
        }
    }
    // The first flight densely.
    let (lift, hit) = (events[0], events[1]);
    let samples = 100_000;
    for k in 1..samples {
        let t = lift.time + (hit.time - lift.time) * k as f64 / samples as f64;
        let z = closed_form_z(&lift, e0, f, phi, t);
        assert!(
            z >= lo - tol && z <= hi + tol,
            "first flight: z({t}) = {z:e}"
        );
    }
}

// ---------------------------------------------------------------------------
// 6. Grains that start on a plate
// ---------------------------------------------------------------------------

#[test]
fn grains_starting_on_a_plate() {
    let no_field = Spec {
        amplitude: 0.0,
        restitution: 1.0,
        settle_speed: 0.0,
        duration: 0.1,
        ..Spec::default()
    };
    let v = 0.1; // apex v^2 / 2g = 0.5 mm, below the top contact

    // (a) On the bottom contact moving up: flies, lands after 2 v / g.
    let events = Spec {
        start: Start::File(vec![centre(A, v)]),
        ..no_field.clone()
    }
    .first_events(1);
    assert_eq!(kinds(&events), ["bottom"]);
    assert_rel(
        "(a) time of flight 2 v / g",
        events[0].time,
        2.0 * v / G,
        1e-12,
    );

    // (a') On the bottom contact moving down: hits it at once.
    let events = Spec {
        start: Start::File(vec![centre(A, -v)]),
        ..no_field.clone()
    }
    .first_events(2);
    assert_eq!(kinds(&events), ["bottom", "bottom"]);
    assert_eq!(events[0].time, 0.0);
    assert_eq!(events[0].velocity.z, v, "elastic rebound");
    assert_rel("(a') then 2 v / g", events[1].time, 2.0 * v / G, 1e-12);

    // (b) On the top contact at rest: falls the whole travel L = H - 2a,
    // t = sqrt(2 L / g).
    let events = Spec {
        start: Start::File(vec![centre(H - A, 0.0)]),
        ..no_field.clone()
    }
    .first_events(1);
    assert_eq!(kinds(&events), ["bottom"]);
    let l = (H - A) - A;
    assert_rel(
        "(b) fall from the top",
        events[0].time,
        (2.0 * l / G).sqrt(),
        1e-12,
    );

    // (c) On the top contact moving up: hits it at once and rebounds.
    let events = Spec {
        start: Start::File(vec![centre(H - A, v)]),
        ..no_field.clone()
    }
    .first_events(2);
    assert_eq!(kinds(&events), ["top", "bottom"]);
    assert_eq!(events[0].time, 0.0);
    assert_eq!(events[0].velocity.z, -v, "elastic rebound");
    // Then down the travel with initial speed v: (1/2) g T^2 + v T = L.
    let (t_down, _) = flight(v, G, l);
    assert_rel("(c) then down the gap", events[1].time, t_down, 1e-12);

    // (d) Resting on the bottom plate without a field: nothing ever happens.
    let events = Spec {
        start: Start::File(vec![centre(A, 0.0)]),
        ..no_field.clone()
    }
    .events();
    assert!(events.is_empty(), "{events:?}");
}

// ---------------------------------------------------------------------------
// 7. Rough plates
// ---------------------------------------------------------------------------

#[test]
fn plate_roughness_is_seeded_and_zero_roughness_is_vertical() {
    let rough = Spec {
        roughness: 0.2,
        duration: 2.0,
        start: Start::File(vec![centre(A, 0.0)]),
        ..Spec::default()
    };
    let run = |seed: u64| {
        Spec {
            seed,
            ..rough.clone()
        }
        .events()
    };
    let a = assert_repeatable_events("rough plates, seed 1", |_| run(1));
    let c = run(2);
    assert!(a.len() > 50, "{} events", a.len());
    assert_ne!(a, c, "another seed gives other kicks");
    assert!(
        a.iter().any(|e| e.velocity.x != 0.0 && e.velocity.y != 0.0),
        "rough rebounds kick sideways"
    );
    // The kicks are r v_n' (xi_x, xi_y) with xi_x, xi_y independent
    // standard normal: the change of the tangential velocity at a rebound
    // (it is constant in flight), divided by r v_n'. A settled grain lifts
    // off from rest. A longer run of the same grain gives enough kicks to
    // test the distribution, each moment within 4 standard errors of its
    // normal value over n kicks: mean 0 (error 1 / sqrt n), mean square 1
    // (variance of xi^2: 2), fourth moment 3 (variance of xi^4:
    // 105 - 9 = 96), no correlation of the components (variance of
    // xi_x xi_y: 1), and isotropy: each quadrant of the direction of
    // (xi_x, xi_y) holds a quarter of the kicks (binomial, variance
    // n 3/16).
    let long = Spec {
        seed: 1,
        duration: 40.0,
        ..rough.clone()
    }
    .events();
    let mut kicks: Vec<[f64; 2]> = Vec::new();
    for p in long.windows(2) {
        let (before, ev) = (p[0], p[1]);
        match ev.kind {
            EventKind::Bottom | EventKind::Top => {
                let rebound = ev.velocity.z.abs();
                let xi = |k: usize| (ev.velocity[k] - before.velocity[k]) / (0.2 * rebound);
                kicks.push([xi(0), xi(1)]);
            }
            EventKind::Liftoff => assert_eq!(ev.velocity.norm(), 0.0, "{ev:?}"),
            _ => {}
        }
    }
    let n = kicks.len() as f64;
    assert!(n >= 1000.0, "{n} kicks");
    let mean = |f: &dyn Fn(&[f64; 2]) -> f64| kicks.iter().map(f).sum::<f64>() / n;
    let within = |what: &str, got: f64, want: f64, variance: f64| {
        let error = (variance / n).sqrt();
        assert!(
            (got - want).abs() < 4.0 * error,
            "{what} of the normalized kicks {got} over {n}, expected {want} +- {error}"
        );
    };
    for k in 0..2 {
        within("mean", mean(&|x| x[k]), 0.0, 1.0);
        within("mean square", mean(&|x| x[k] * x[k]), 1.0, 2.0);
        within("fourth moment", mean(&|x| x[k].powi(4)), 3.0, 96.0);
    }
    within("correlation", mean(&|x| x[0] * x[1]), 0.0, 1.0);
    for (sx, sy) in [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)] {
        let share = mean(&|x| (x[0] * sx > 0.0 && x[1] * sy > 0.0) as u8 as f64);
        within("quadrant share", share, 0.25, 3.0 / 16.0);
    }

    // Smooth plates: grains launched vertically from rest never move
    // sideways (and so never meet).
    let smooth = Spec {
        roughness: 0.0,
        duration: 2.0,
        start: Start::Rest(20),
        ..Spec::default()
    };
    let sim = smooth.simulation();
    let initial: Vec<(f64, f64)> = (0..20)
        .map(|i| {
            let (r, _) = sim.state_of(i, 0.0);
            (r.x, r.y)
        })
        .collect();
    let events = run_to_end(sim);
    assert!(events.len() > 500, "{} events", events.len());
    for ev in &events {
        assert_ne!(ev.kind, EventKind::Collision);
        assert_eq!((ev.position.x, ev.position.y), initial[ev.grain], "{ev:?}");
        assert_eq!((ev.velocity.x, ev.velocity.y), (0.0, 0.0), "{ev:?}");
    }
}

// ---------------------------------------------------------------------------
// 8. The settle rule
// ---------------------------------------------------------------------------

#[test]
fn settle_rule_and_chatter_near_threshold() {
    let scene = shipped("near-threshold-chatter.toml", &[]);
    assert_eq!(scene.grains.radius, A);
    assert_eq!(scene.grains.density, RHO);
    let (e0, f, phi) = (
        scene.field.amplitude,
        scene.field.frequency,
        scene.field.phase,
    );
    let e = scene.contact.plate_restitution;
    let settle = scene.contact.settle_speed;
    assert!((e0 / e1() - 1.05).abs() < 1e-4, "E0 = {} E1", e0 / e1());

    let events = run_to_end(Simulation::new(&scene).expect("simulation"));
    assert_eq!(events[0].kind, EventKind::Liftoff);
    assert_rel(
        "first lift-off",
        events[0].time,
        common::next_liftoff(0.0, e0, f, phi, e1()),
        1e-12,
    );
    let mut settles = 0;
    let mut most_bounces = 0;
    let mut bounces = 0;
    for (k, ev) in events.iter().enumerate() {
        match ev.kind {
            EventKind::Liftoff => bounces = 0,
            EventKind::Bottom => {
                bounces += 1;
                check_bottom_rule(ev, e0, f, phi, e, settle);
            }
            EventKind::Settle => {
                settles += 1;
                most_bounces = most_bounces.max(bounces);
                check_bottom_rule(ev, e0, f, phi, e, settle);
                // It waits for the next instant with |E(t)| >= E1.
                let want = common::next_liftoff(ev.time, e0, f, phi, e1());
                match events.get(k + 1) {
                    Some(next) => {
                        assert_eq!(next.kind, EventKind::Liftoff, "after the settle {ev:?}");
                        assert_rel("lift-off after a settle", next.time, want, 1e-12);
                    }
                    None => assert!(want > scene.run.duration, "lift-off at {want} missing"),
                }
            }
            other => panic!("{other:?}: the grain hops a few radii, never to the top"),
        }
    }
    // Near threshold the grain lifts near a field maximum, and its hop and
    // chatter outlast the next one: about one lift-off and one settle per
    // field period.
    assert!(
        settles as f64 >= 0.9 * f * scene.run.duration,
        "{settles} settles"
    );
    assert!(
        most_bounces >= 3,
        "no chatter: at most {most_bounces} bottom events between a lift-off and a settle"
    );
}
