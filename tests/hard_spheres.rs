//! Hard spheres in a plain 3-D periodic box (no plates, no field, no
//! gravity) against the exact checks of docs/model.md ("Exact checks this model
//! admits"):
//!
//! - the compressibility factor from the collision virial against
//!   Carnahan-Starling, `Z = (1 + eta + eta^2 - eta^3) / (1 - eta)^3`, at
//!   eta = 0.1, 0.2, 0.3 (random gas) and 0.4 (from an FCC lattice), and
//!   more tightly against Liu's more accurate equation of state;
//! - the collision frequency per grain against Enskog,
//!   `omega_E = 4 sqrt(pi) n sigma^2 g(sigma) sqrt(kT / m)`,
//!   `g(sigma) = (1 - eta/2) / (1 - eta)^3`;
//! - conservation of kinetic energy and momentum by elastic collisions;
//! - Haff's law of homogeneous cooling, `T(t) = T0 / (1 + t / t0)^2`,
//!   `t0 = 2 d / ((1 - e^2) omega_E(T0))`.
//!
//! Every expected value is computed here from these formulas. The grains
//! have `sigma = 2 a = 0.1 mm` and velocity components of 1 m/s; run lengths
//! are set in mean free times `1 / omega_E`.

use edgran::engine::{Simulation, Unmonitored};
use edgran::error::Result;
use edgran::model::events::{EventHandler, EventKind, EventRecord};
use edgran::scene::{self, Scene};
use std::f64::consts::PI;
use std::path::Path;

mod common;
use common::liu;

/// Grain radius, m (contact distance `sigma = 2 RADIUS`).
const RADIUS: f64 = 50e-6;
/// Material density, kg/m^3.
const DENSITY: f64 = 1000.0;
/// Standard deviation of each initial velocity component, m/s.
const SPEED: f64 = 1.0;

/// A cubic periodic box of `n` equal grains at packing fraction `eta`.
struct BoxGas {
    n: usize,
    eta: f64,
    restitution: f64,
    init: &'static str,
    seed: u64,
}

impl BoxGas {
    /// Side of the cube: `eta = n (pi/6) sigma^3 / L^3`.
    fn side(&self) -> f64 {
        let sigma = 2.0 * RADIUS;
        (self.n as f64 * PI / 6.0 * sigma.powi(3) / self.eta).cbrt()
    }

    /// Number density `n / L^3`, 1/m^3.
    fn density(&self) -> f64 {
        self.n as f64 / self.side().powi(3)
    }

    fn scene(&self) -> Scene {
        let l = self.side();
        let text = format!(
            r#"
[cell]
gap = {l:?}
size = [{l:?}, {l:?}]
walls = "periodic"

[physics]
gravity = 0.0

[grains]
count = {n}
radius = {RADIUS:?}
density = {DENSITY:?}
init = "{init}"
speed = {SPEED:?}

[contact]
grain_restitution = {e:?}

[run]
duration = 1.0
seed = {seed}
"#,
            n = self.n,
            init = self.init,
            e = self.restitution,
            seed = self.seed,
        );
        scene::from_toml_str(&text, "hard_spheres.toml", Path::new("."), &[])
            .expect("valid periodic scene")
    }

    /// Enskog collision frequency per grain at temperature `kt` (J):
    /// `omega_E = 4 sqrt(pi) n sigma^2 g(sigma) sqrt(kT / m)` (docs/model.md), with
    /// the Carnahan-Starling contact value `g(sigma)`.
    fn enskog_frequency(&self, kt: f64, mass: f64) -> f64 {
        let sigma = 2.0 * RADIUS;
        4.0 * PI.sqrt()
            * self.density()
            * sigma
            * sigma
            * contact_value(self.eta)
            * (kt / mass).sqrt()
    }
}

/// Carnahan-Starling compressibility factor (docs/model.md).
fn carnahan_starling(eta: f64) -> f64 {
    (1.0 + eta + eta * eta - eta.powi(3)) / (1.0 - eta).powi(3)
}

/// Carnahan-Starling pair correlation at contact, `g(sigma)` (docs/model.md).
/// Consistent with the virial theorem: `Z - 1 = 4 eta g(sigma)`.
fn contact_value(eta: f64) -> f64 {
    (1.0 - 0.5 * eta) / (1.0 - eta).powi(3)
}

/// Kinetic temperature `kT = m <v^2> / 3 = 2 KE / (3 N)`, J.
fn temperature(sim: &Simulation) -> f64 {
    2.0 * sim.kinetic_energy(sim.time()) / (3.0 * sim.grains().len() as f64)
}

/// Collects collision count and virial `sum sigma J` (once per pair).
#[derive(Default)]
struct Collisions {
    count: u64,
    virial: f64,
}

impl EventHandler for Collisions {
    fn on_event(&mut self, e: &EventRecord) -> Result<()> {
        // A collision is two records, one per grain, with the same impulse.
        if e.kind == EventKind::Collision && e.partner.is_some_and(|j| e.grain < j) {
            self.count += 1;
            self.virial += e.contact_distance * e.impulse;
        }
        Ok(())
    }
}

/// Collision count and virial in consecutive time blocks of one run: block
/// `k` covers `[start + k dt, start + (k + 1) dt)`; earlier events (the
/// equilibration) are left out.
struct Blocks {
    start: f64,
    dt: f64,
    blocks: Vec<Collisions>,
}

impl EventHandler for Blocks {
    fn on_event(&mut self, e: &EventRecord) -> Result<()> {
        if e.time >= self.start {
            let k = ((e.time - self.start) / self.dt) as usize;
            let k = k.min(self.blocks.len() - 1);
            self.blocks[k].on_event(e)?;
        }
        Ok(())
    }
}

/// Mean and standard error of the mean of independent block values.
fn mean_and_error(values: &[f64]) -> (f64, f64) {
    let b = values.len() as f64;
    let mean = values.iter().sum::<f64>() / b;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (b - 1.0);
    (mean, (var / b).sqrt())
}

/// Equilibrium measurement: compressibility factor and collision frequency
/// of elastic hard spheres, block-averaged.
struct Equilibrium {
    z: (f64, f64),
    frequency: (f64, f64),
    enskog: f64,
    collisions: u64,
}

/// Equilibrates for `equilibration` mean free times (about that many
/// collisions per grain), then measures over `blocks` blocks of `per_block`
/// mean free times each (a block holds about `N per_block / 2` collisions).
fn equilibrium(gas: &BoxGas, equilibration: f64, blocks: usize, per_block: f64) -> Equilibrium {
    let mut scene = gas.scene();
    let probe = Simulation::new(&scene).expect("simulation");
    let n = gas.n as f64;
    let mass = probe.grains()[0].mass;
    // Elastic collisions conserve the kinetic energy, so kT is that of the
    // initial state (checked to round-off in
    // `elastic_collisions_conserve_energy`, and again at the end here).
    let kt = temperature(&probe);
    let enskog = gas.enskog_frequency(kt, mass);
    let tau = 1.0 / enskog;
    let dt = per_block * tau;
    scene.run.duration = equilibration * tau + blocks as f64 * dt;
    let mut sim = Simulation::new(&scene).expect("simulation");
    let mut handler = Blocks {
        start: equilibration * tau,
        dt,
        blocks: (0..blocks).map(|_| Collisions::default()).collect(),
    };
    sim.run(&mut handler, &mut Unmonitored).expect("run");
    let kt_end = temperature(&sim);
    assert!(
        (kt_end / kt - 1.0).abs() < 1e-10,
        "kinetic energy not conserved: kT {kt} -> {kt_end}"
    );
    // Virial theorem for impulsive forces: P V = N kT + sum(sigma J) / (3 dt),
    // the sum over the collisions in dt of contact distance times normal
    // impulse; Z = P V / (N kT).
    let z: Vec<f64> = handler
        .blocks
        .iter()
        .map(|c| 1.0 + c.virial / (3.0 * dt * n * kt))
        .collect();
    // Each collision is one collision for each of its two grains.
    let frequency: Vec<f64> = handler
        .blocks
        .iter()
        .map(|c| 2.0 * c.count as f64 / (n * dt))
        .collect();
    Equilibrium {
        z: mean_and_error(&z),
        frequency: mean_and_error(&frequency),
        enskog,
        collisions: handler.blocks.iter().map(|c| c.count).sum(),
    }
}

/// Checks Z against Carnahan-Starling (0.5%) and the collision frequency
/// against Enskog (1%), with error bars small enough that a miss shows.
///
/// Carnahan-Starling is itself low by 0.1-0.3% at eta = 0.2-0.4, which
/// leaves an engine error of that size room to hide. So Z is also held to
/// 0.2% of Liu's equation of state, and the collision frequency to 0.2% of
/// Enskog's with Liu's contact value `g = (Z_Liu - 1) / (4 eta)` (the exact
/// relation between the virial and the contact value).
fn check_equilibrium(gas: &BoxGas, per_block: f64) {
    let m = equilibrium(gas, 20.0, 20, per_block);
    let eta = gas.eta;
    let z_cs = carnahan_starling(eta);
    let z_liu = liu(eta);
    let w_liu = m.enskog * (z_liu - 1.0) / (4.0 * eta * contact_value(eta));
    let (z, z_err) = m.z;
    let (w, w_err) = m.frequency;
    let percent = |x: f64, reference: f64| 100.0 * (x / reference - 1.0);
    println!(
        "eta = {eta}: N = {}, {} collisions: Z = {z:.5} +- {z_err:.5} vs Carnahan-Starling \
         {z_cs:.5} ({:+.3}%), Liu {z_liu:.5} ({:+.3}%); collisions per grain per s \
         {w:.6e} +- {w_err:.1e} vs Enskog {:.6e} ({:+.3}%), with Liu's g(sigma) ({:+.3}%)",
        gas.n,
        m.collisions,
        percent(z, z_cs),
        percent(z, z_liu),
        m.enskog,
        percent(w, m.enskog),
        percent(w, w_liu),
    );
    assert!(
        z_err < 0.001 * z_cs,
        "eta = {eta}: error bar of Z {z_err} too large to test 0.2% (Z = {z})"
    );
    assert!(
        (z - z_cs).abs() < 0.005 * z_cs,
        "eta = {eta}: Z = {z} +- {z_err}, Carnahan-Starling {z_cs}"
    );
    assert!(
        (z - z_liu).abs() < 0.002 * z_liu,
        "eta = {eta}: Z = {z} +- {z_err}, Liu {z_liu}"
    );
    assert!(
        w_err < 0.001 * m.enskog,
        "eta = {eta}: error bar of the collision frequency {w_err} too large to test 0.2% ({w})"
    );
    assert!(
        (w - m.enskog).abs() < 0.01 * m.enskog,
        "eta = {eta}: collision frequency {w} +- {w_err} per grain per s, Enskog {}",
        m.enskog
    );
    assert!(
        (w - w_liu).abs() < 0.002 * w_liu,
        "eta = {eta}: collision frequency {w} +- {w_err} per grain per s, \
         Enskog with Liu's g(sigma) {w_liu}"
    );
}

#[test]
fn carnahan_starling_and_enskog_eta_01() {
    let gas = BoxGas {
        n: 2000,
        eta: 0.1,
        restitution: 1.0,
        init: "gas",
        seed: 11,
    };
    check_equilibrium(&gas, 100.0);
}

#[test]
fn carnahan_starling_and_enskog_eta_02() {
    let gas = BoxGas {
        n: 2000,
        eta: 0.2,
        restitution: 1.0,
        init: "gas",
        seed: 12,
    };
    check_equilibrium(&gas, 100.0);
}

#[test]
fn carnahan_starling_and_enskog_eta_03() {
    let gas = BoxGas {
        n: 2000,
        eta: 0.3,
        restitution: 1.0,
        init: "gas",
        seed: 13,
    };
    check_equilibrium(&gas, 100.0);
}

/// Dense, from an FCC crystal (4 x 8^3 grains) that melts during the
/// equilibration (the hard-sphere fluid is stable below eta = 0.494).
#[test]
fn carnahan_starling_and_enskog_eta_04_from_a_lattice() {
    let gas = BoxGas {
        n: 2048,
        eta: 0.4,
        restitution: 1.0,
        init: "lattice",
        seed: 14,
    };
    // Longer blocks than at lower eta: the block-to-block scatter of the
    // collision frequency is larger in the dense gas, and its error bar
    // must come out under 0.1% to test 0.2%.
    check_equilibrium(&gas, 140.0);
}

/// Total momentum, kg m/s.
fn momentum(sim: &Simulation) -> [f64; 3] {
    let t = sim.time();
    let mut p = [0.0; 3];
    for (i, g) in sim.grains().iter().enumerate() {
        let (_, v) = sim.state_of(i, t);
        for k in 0..3 {
            p[k] += g.mass * v[k];
        }
    }
    p
}

/// Elastic collisions conserve kinetic energy and momentum exactly; over
/// 10^6 collisions only round-off (about 1e-16 per collision, a random
/// walk) may accumulate.
#[test]
fn elastic_collisions_conserve_energy() {
    let gas = BoxGas {
        n: 1000,
        eta: 0.3,
        restitution: 1.0,
        init: "gas",
        seed: 21,
    };
    let mut scene = gas.scene();
    let probe = Simulation::new(&scene).expect("simulation");
    let ke0 = probe.kinetic_energy(0.0);
    let p0 = momentum(&probe);
    let mass = probe.grains()[0].mass;
    let omega = gas.enskog_frequency(temperature(&probe), mass);
    // N omega t / 2 collisions in t; aim 5% beyond 10^6.
    let target = 1_000_000u64;
    scene.run.duration = 1.05 * 2.0 * target as f64 / (gas.n as f64 * omega);
    let mut sim = Simulation::new(&scene).expect("simulation");
    sim.run(&mut edgran::model::events::NoOutput, &mut Unmonitored)
        .expect("run");
    let collisions = sim.counters().events[EventKind::Collision.index()];
    let ke = sim.kinetic_energy(sim.time());
    let p = momentum(&sim);
    // Momentum scale: one grain's thermal momentum times sqrt(N).
    let p_scale = mass * SPEED * (gas.n as f64).sqrt();
    let dp = (0..3).map(|k| (p[k] - p0[k]).abs()).fold(0.0, f64::max) / p_scale;
    println!(
        "{collisions} collisions: kinetic energy {ke0:e} -> {ke:e} J (relative change {:e}), \
         momentum change {dp:e} of sqrt(N) m v",
        ke / ke0 - 1.0
    );
    assert!(collisions >= target, "only {collisions} collisions");
    assert!(
        (ke / ke0 - 1.0).abs() < 1e-10,
        "kinetic energy {ke0:e} -> {ke:e} J"
    );
    assert!(dp < 1e-10, "momentum {p0:?} -> {p:?} kg m/s");
}

/// Haff's law (docs/model.md). Derivation of the cooling rate, for smooth
/// inelastic spheres of mass m with normal restitution e:
///
/// - a collision with normal relative speed w loses
///   `(1 - e^2) (mu / 2) w^2 = (1 - e^2) m w^2 / 4` of kinetic energy
///   (reduced mass `mu = m / 2`);
/// - in a Maxwellian gas the collision rate is proportional to w, so the
///   collisions sample w with density `w exp(-w^2 / (2 s^2))`,
///   `s^2 = 2 kT / m` (the variance of one component of the relative
///   velocity): `<w^2>_coll = 2 s^2 = 4 kT / m`, and a collision loses
///   `(1 - e^2) kT` on average;
/// - there are `N omega / 2` collisions per unit time (omega per grain, two
///   grains per collision), and `KE = (d / 2) N kT` with `d = 3`:
///   `(d / 2) N dT/dt = -(1 - e^2) T N omega / 2`, so
///   `dT/dt = -(1 - e^2) omega T / d`;
/// - `omega = omega_0 sqrt(T / T0)` (Enskog, `omega ~ sqrt(T)`), so
///   `d(T^(-1/2))/dt = (1 - e^2) omega_0 / (2 d sqrt(T0))`, i.e.
///   `T(t) = T0 / (1 + t / t0)^2` with `t0 = 2 d / ((1 - e^2) omega_0)`:
///   the `t0` of docs/model.md.
///
/// The homogeneous cooling state is not exactly Maxwellian (Sonine
/// coefficient `a2 ~ -0.015` at e = 0.9, which slows cooling by about 0.3%),
/// well within the 2% tolerance. Dilute (eta = 0.05) so that the gas stays
/// homogeneous over the first t0 (the box is about 13 mean free paths).
/// One run of 2000 grains fluctuates by about 1% at t0 (energy losses are
/// random), so T is averaged over twelve seeds.
///
/// Every collision is also checked exactly: the impulse is
/// `(1 + e) mu w` and the kinetic energy lost equals the sum of
/// `(1 - e^2) mu w^2 / 2` over the collisions.
#[test]
fn haff_law_of_homogeneous_cooling() {
    let d = 3.0;
    let e = 0.9;
    let seeds = [31, 32, 33, 34, 35, 36, 37, 38, 39, 40, 41, 42];
    let fractions = [0.25, 0.5, 0.75, 1.0];
    let mut ratios = vec![Vec::new(); fractions.len()];
    for seed in seeds {
        let gas = BoxGas {
            n: 2000,
            eta: 0.05,
            restitution: e,
            init: "gas",
            seed,
        };
        let mut scene = gas.scene();
        let probe = Simulation::new(&scene).expect("simulation");
        let ke_start = probe.kinetic_energy(0.0);
        let t_start = temperature(&probe);
        let mass = probe.grains()[0].mass;
        let omega = gas.enskog_frequency(t_start, mass);
        let t0 = 2.0 * d / ((1.0 - e * e) * omega);
        scene.run.duration = t0;
        let mut sim = Simulation::new(&scene).expect("simulation");
        let mut losses = InelasticLosses {
            restitution: e,
            reduced_mass: 0.5 * mass,
            lost: 0.0,
        };
        for (k, fraction) in fractions.iter().enumerate() {
            // Run on to the next check time, and stop there exactly.
            let t = fraction * t0;
            sim.set_end(t);
            sim.run(&mut losses, &mut Unmonitored).expect("run");
            assert_eq!(sim.time(), t);
            let ke = sim.kinetic_energy(t);
            assert!(
                ((ke_start - ke) / losses.lost - 1.0).abs() < 1e-9,
                "seed {seed}, t = {fraction} t0: kinetic energy lost {:e} J, \
                 collisions report {:e} J",
                ke_start - ke,
                losses.lost
            );
            let measured = temperature(&sim);
            let haff = t_start / (1.0 + t / t0).powi(2);
            println!(
                "seed {seed}, t = {fraction} t0: T / T0 = {:.5}, Haff {:.5} ({:+.3}%), \
                 {} collisions",
                measured / t_start,
                haff / t_start,
                100.0 * (measured / haff - 1.0),
                sim.counters().events[EventKind::Collision.index()]
            );
            ratios[k].push(measured / haff);
        }
    }
    for (fraction, r) in fractions.iter().zip(&ratios) {
        let (mean, error) = mean_and_error(r);
        println!(
            "t = {fraction} t0: T / T_Haff = {mean:.5} +- {error:.5} over {} seeds",
            r.len()
        );
        assert!(
            (mean - 1.0).abs() < 0.02,
            "t = {fraction} t0: T / T_Haff = {mean} +- {error} (runs {r:?})"
        );
    }
}

/// Checks every collision of equal inelastic spheres and sums the kinetic
/// energy it dissipates.
struct InelasticLosses {
    restitution: f64,
    reduced_mass: f64,
    lost: f64,
}

impl EventHandler for InelasticLosses {
    fn on_event(&mut self, ev: &EventRecord) -> Result<()> {
        if ev.kind == EventKind::Collision && ev.partner.is_some_and(|j| ev.grain < j) {
            // Normal impulse J = (1 + e) mu w, w the normal approach speed.
            let e = self.restitution;
            let expected = (1.0 + e) * self.reduced_mass * ev.normal_speed;
            assert!(
                (ev.impulse / expected - 1.0).abs() < 1e-12,
                "collision at {:e} s: impulse {:e}, (1 + e) mu w = {expected:e}",
                ev.time,
                ev.impulse
            );
            // Energy lost: (1 - e^2) mu w^2 / 2.
            self.lost += (1.0 - e * e) * 0.5 * self.reduced_mass * ev.normal_speed.powi(2);
        }
        Ok(())
    }
}

/// `set_end` to a later time after a run must continue the run (the Haff test
/// steps through its check times so): two runs, to `t1` and then to `t2`,
/// make the same collisions as one run to `t2`.
#[test]
fn set_end_then_run_continues_the_run() {
    let gas = BoxGas {
        n: 500,
        eta: 0.2,
        restitution: 1.0,
        init: "gas",
        seed: 41,
    };
    let mut scene = gas.scene();
    let probe = Simulation::new(&scene).expect("simulation");
    let tau = 1.0 / gas.enskog_frequency(temperature(&probe), probe.grains()[0].mass);
    let (t1, t2) = (5.0 * tau, 10.0 * tau);
    scene.run.duration = t2;
    let mut whole = Simulation::new(&scene).expect("simulation");
    whole
        .run(&mut edgran::model::events::NoOutput, &mut Unmonitored)
        .expect("run");
    let mut parts = Simulation::new(&scene).expect("simulation");
    parts.set_end(t1);
    parts
        .run(&mut edgran::model::events::NoOutput, &mut Unmonitored)
        .expect("run");
    let first = parts.counters().events[EventKind::Collision.index()];
    parts.set_end(t2);
    parts
        .run(&mut edgran::model::events::NoOutput, &mut Unmonitored)
        .expect("run");
    let c_whole = whole.counters().events[EventKind::Collision.index()];
    let c_parts = parts.counters().events[EventKind::Collision.index()];
    println!("collisions: one run {c_whole}, two runs {c_parts} ({first} before t1)");
    assert_eq!(
        c_parts, c_whole,
        "run to t1 = {t1:e} s then set_end({t2:e}) + run: {c_parts} collisions \
         ({first} before t1); one run to t2: {c_whole}"
    );
}
