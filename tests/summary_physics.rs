//! The physics of the run summary (`edgran run --summary`) and of the
//! sweep's gas fraction, against values derived here:
//!
//! - plate pressures from the momentum balance of an elastic gas under
//!   gravity with no field;
//! - the compressibility factor of a periodic hard-sphere gas against
//!   Liu's equation of state, within its statistical error;
//! - mean plate-impact speeds and the bottom pressure of grains bouncing
//!   elastically in separate columns, from free fall;
//! - the gas fraction of a single grain in an AC field from its closed-form
//!   flight (docs/model.md, "Exact checks this model admits").

use edgran::engine::{Simulation, Unmonitored};
use edgran::output::{RunFacts, Statistics};
use std::f64::consts::PI;
use std::path::Path;

mod common;
use common::{e1, edgran, liu, ok, Scratch, A, EPS0, G, RHO, ZETA3};

/// Writes the scene `text` into `dir`, runs it with `--summary` and
/// returns the summary.
fn summary_of(dir: &Scratch, text: &str) -> serde_json::Value {
    let (scene, summary) = (dir.path("scene.toml"), dir.path("summary.json"));
    std::fs::write(&scene, text).unwrap();
    ok(edgran(&[
        "run".as_ref(),
        scene.as_os_str(),
        "--summary".as_ref(),
        summary.as_os_str(),
    ]));
    serde_json::from_str(&std::fs::read_to_string(&summary).expect("summary")).expect("JSON")
}

#[test]
fn plate_pressures_balance_the_weight_of_an_elastic_gas() {
    // Momentum balance of the grains (the only external forces are
    // gravity and the plates; collisions between grains cancel):
    // int F_bottom - int F_top = N m g T + P_z(T) - P_z(0). The summary's
    // pressures are those integrals over A T, so
    // (p_bottom - p_top) A T = N m g T + P_z(T) - P_z(0) to round-off;
    // the change of momentum is a small correction (here about 1 % of
    // the weight), so the mean force on the bottom plate is the weight
    // of the gas plus the push of the top plate.
    let n = 40;
    let text = format!(
        "[cell]\ngap = 1.5e-3\nsize = [1e-3, 1e-3]\n\
         [grains]\ncount = {n}\nradius = {A:?}\ndensity = {RHO:?}\ninit = \"gas\"\nspeed = 0.15\n\
         [contact]\nplate_restitution = 1.0\ngrain_restitution = 1.0\n\
         [run]\nduration = 0.3\nseed = 5\n"
    );
    let scene = edgran::scene::from_toml_str(&text, "gas", Path::new("."), &[]).unwrap();
    let mut sim = Simulation::new(&scene).unwrap();
    let momentum = |sim: &Simulation| -> f64 {
        (0..n)
            .map(|i| sim.grains()[i].mass * sim.state_of(i, sim.time()).1.z)
            .sum()
    };
    let p0 = momentum(&sim);
    let mut stats = Statistics::default();
    sim.run(&mut stats, &mut Unmonitored).unwrap();
    let t = sim.time();
    assert_eq!(t, 0.3);
    let p1 = momentum(&sim);
    let summary = stats.summary(RunFacts::of_scene(&scene, n, t), sim.counters());
    assert!(summary.events["collision"] > 100, "{:?}", summary.events);
    assert!(summary.events["top"] > 10, "{:?}", summary.events);
    let area = 1e-3 * 1e-3;
    let mass = 4.0 / 3.0 * PI * A.powi(3) * RHO;
    let weight = n as f64 * mass * G;
    let delivered = (summary.bottom_pressure - summary.top_pressure) * area * t;
    let want = weight * t + p1 - p0;
    assert!(
        (delivered - want).abs() < 1e-9 * weight * t,
        "plates delivered {delivered} N s, weight and momentum change {want} N s"
    );
    assert!((p1 - p0).abs() < 0.05 * weight * t, "{p0} -> {p1}");
}

#[test]
fn the_summary_compressibility_factor_is_that_of_hard_spheres() {
    // 500 elastic spheres at eta = 0.2 in a periodic box, about 1000
    // collisions per grain. The summary's Z = 1 + sum(sigma J) / (3 T N kT)
    // sums M collisions whose normal approach speed u has the
    // flux-weighted distribution u exp(-u^2 / (2 s^2)) (J = m u for equal
    // masses): relative variance 4/pi - 1 per collision, plus 1 for the
    // Poisson count, so the standard error of Z - 1 is
    // (Z - 1) sqrt(4 / (pi M)). Within 4 of those of Liu's Z
    // (Carnahan-Starling is 0.13 % lower at this density).
    let eta = 0.2;
    let (n, radius): (usize, f64) = (500, 50e-6);
    let side = (n as f64 * 4.0 / 3.0 * PI * radius.powi(3) / eta).cbrt();
    let dir = Scratch::new("compressibility");
    let json = summary_of(
        &dir,
        &format!(
            "[cell]\ngap = {side:?}\nsize = [{side:?}, {side:?}]\nwalls = \"periodic\"\n\
             [physics]\ngravity = 0.0\n\
             [grains]\ncount = {n}\nradius = {radius:?}\ndensity = 1000.0\ninit = \"gas\"\nspeed = 1.0\n\
             [run]\nduration = 0.02\nseed = 2\n"
        ),
    );
    let z = json["compressibility"]
        .as_f64()
        .expect("periodic: Z printed");
    let collisions = json["events"]["collision"].as_f64().unwrap() / 2.0;
    assert!(collisions > 1e5, "{collisions} collisions");
    let want = liu(eta);
    let sigma = (want - 1.0) * (4.0 / (PI * collisions)).sqrt();
    eprintln!("Z = {z}, Liu {want}, standard error {sigma}, {collisions} collisions");
    assert!(
        (z - want).abs() < 4.0 * sigma,
        "Z = {z}, Liu {want} +- {sigma} (1 sigma, {collisions} collisions)"
    );
}

#[test]
fn plate_impact_speeds_of_elastic_drops_are_those_of_free_fall() {
    // Three grains at rest at heights h above their contact, in columns
    // far apart, no field, elastic plate: grain i hits the plate at
    // u_i = sqrt(2 g h_i) at t_i = sqrt(2 h_i / g) and every 2 t_i after,
    // n_i = floor((T - t_i) / (2 t_i)) + 1 times in T. The summary's mean
    // impact speed is sum n_i u_i / sum n_i, its bottom pressure
    // sum n_i 2 m u_i / (A T), its top pressure 0.
    let heights = [0.2e-3, 0.5e-3, 1.0e-3];
    let duration = 0.25;
    let dir = Scratch::new("drops");
    let mut csv = String::from("x,y,z,vx,vy,vz\n");
    for (k, h) in heights.iter().enumerate() {
        let x = 0.25e-3 + 0.5e-3 * k as f64;
        csv.push_str(&format!("{x:?},1e-3,{:?},0,0,0\n", A + h));
    }
    std::fs::write(dir.path("drops.csv"), csv).unwrap();
    let json = summary_of(
        &dir,
        &format!(
            "[cell]\ngap = 1.5e-3\nsize = [1.5e-3, 2e-3]\n\
             [grains]\nradius = {A:?}\ndensity = {RHO:?}\ninit = \"file\"\nfile = \"drops.csv\"\n\
             [contact]\nplate_restitution = 1.0\n\
             [run]\nduration = {duration:?}\n"
        ),
    );
    let mass = 4.0 / 3.0 * PI * A.powi(3) * RHO;
    let (mut hits, mut speed_sum) = (0.0, 0.0);
    for h in heights {
        let (t, u) = ((2.0 * h / G).sqrt(), (2.0 * G * h).sqrt());
        let k = (duration - t) / (2.0 * t);
        assert!((k - k.round()).abs() > 1e-6, "an impact at the end");
        let count = k.floor() + 1.0;
        hits += count;
        speed_sum += count * u;
    }
    assert_eq!(json["events"]["bottom"].as_f64(), Some(hits));
    let mean = json["mean_plate_impact_speed"].as_f64().unwrap();
    let want = speed_sum / hits;
    assert!((mean / want - 1.0).abs() < 1e-9, "{mean} vs {want}");
    let pressure = json["bottom_pressure"].as_f64().unwrap();
    let want = 2.0 * mass * speed_sum / (1.5e-3 * 2e-3 * duration);
    assert!((pressure / want - 1.0).abs() < 1e-9, "{pressure} vs {want}");
    assert_eq!(json["top_pressure"].as_f64(), Some(0.0));
}

/// Height of the first AC flight in units of `g / w^2` (docs/model.md):
/// `Z = kappa [(tau - tau1) cos tau1 - (sin tau - sin tau1)] - (tau - tau1)^2 / 2`.
fn flight_height(tau: f64, tau1: f64, kappa: f64) -> f64 {
    let s = tau - tau1;
    kappa * (s * tau1.cos() - (tau.sin() - tau1.sin())) - 0.5 * s * s
}

#[test]
fn the_gas_fraction_of_a_single_grain_follows_its_closed_form_flight() {
    // One copper grain at E0 = 1.1 E1, 40 Hz, plate restitution 0: it
    // lifts at tau1 = asin(E1 / E0) (tau = w t), flies Z(tau) and lands at
    // the first root tau_L of Z, where |E| < E1, so it settles; it lifts
    // again at pi + tau1 (the mirror image), and so on: it flies for
    // tau mod pi in (tau1, pi) or [0, tau_L - pi). The sweep's gas fraction
    // is the fraction of its samples k dt in [T/2, T] at which it flies.
    let e0 = 1.1 * e1();
    let f = 40.0;
    let w = 2.0 * PI * f;
    let kq_over_kf = (2.0 * PI.powi(3) / 3.0 * EPS0) / (4.0 * PI * EPS0 * (ZETA3 + 1.0 / 6.0));
    let kappa = kq_over_kf * e0 / e1();
    let tau1 = (e1() / e0).asin();
    // The first sign change of Z after tau1, then bisection.
    let mut lo = tau1 + 1e-3;
    assert!(flight_height(lo, tau1, kappa) > 0.0);
    while flight_height(lo + 1e-3, tau1, kappa) > 0.0 {
        lo += 1e-3;
    }
    let mut hi = lo + 1e-3;
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if flight_height(mid, tau1, kappa) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let tau_l = 0.5 * (lo + hi);
    assert!(
        tau_l > PI && tau_l < PI + tau1,
        "lands at tau = {tau_l}: |E| < E1, before the next lift-off"
    );
    // It stays below the top plate.
    let top = (0..1000)
        .map(|k| flight_height(tau1 + (tau_l - tau1) * k as f64 / 1000.0, tau1, kappa))
        .fold(0.0, f64::max);
    assert!(G / (w * w) * top < 1.5e-3 - 2.0 * A - 1e-4);

    let (duration, dt): (f64, f64) = (0.5, 0.0031);
    let count = (duration / dt * (1.0 + 1e-12)).floor() as usize;
    let (mut samples, mut flying) = (0, 0);
    for k in 0..=count {
        let t = (k as f64 * dt).min(duration);
        if t < 0.5 * duration {
            continue;
        }
        let s = (w * t).rem_euclid(PI);
        for edge in [tau1, tau_l - PI] {
            assert!(
                (s - edge).abs() > 1e-6,
                "sample {t} s at a lift-off or landing"
            );
        }
        samples += 1;
        if s > tau1 || s < tau_l - PI {
            flying += 1;
        }
    }
    let want = flying as f64 / samples as f64;
    assert!(want > 0.2 && want < 0.9, "{flying} of {samples}");

    let dir = Scratch::new("gas-fraction");
    let scene = dir.path("one.toml");
    std::fs::write(
        &scene,
        format!(
            "[cell]\ngap = 1.5e-3\nsize = [1e-3, 1e-3]\n\
             [field]\nfrequency = {f:?}\n\
             [grains]\ncount = 1\nradius = {A:?}\ndensity = {RHO:?}\n\
             [contact]\nplate_restitution = 0.0\nsettle_speed = 1e-3\n\
             [run]\nduration = {duration:?}\nsample_interval = {dt:?}\n"
        ),
    )
    .unwrap();
    let out = dir.path("sweep.csv");
    ok(edgran(&[
        "sweep".as_ref(),
        scene.as_os_str(),
        "--vary".as_ref(),
        format!("field.amplitude={e0:?}").as_ref(),
        "--jobs".as_ref(),
        "1".as_ref(),
        "-o".as_ref(),
        out.as_os_str(),
    ]));
    let text = std::fs::read_to_string(&out).unwrap();
    // Comment lines (`#`) describe the sweep.
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    let column = header.iter().position(|&h| h == "gas_fraction").unwrap();
    let got: f64 = row[column].parse().unwrap();
    assert!(
        (got - want).abs() < 1e-12,
        "gas fraction {got}, closed form {want} ({flying} of {samples} samples)"
    );
}
