//! The TC model against inelastic collapse (`contact.tc`, docs/model.md,
//! "Grain-grain collisions"): a collision is elastic when either grain
//! collided less than `tc` before, and has the restitution `e_g`
//! otherwise. Expected collision times and speeds are derived here from
//! the hard-sphere rules and free flight.

use edgran::engine::{Simulation, Unmonitored};
use edgran::model::events::{EventKind, EventRecord};
use std::path::Path;

mod common;
use common::{folder, Events, A, HEAVY, RHO};

/// A grain of the init file: position, velocity, density.
type Grain = ([f64; 3], [f64; 3], f64);

/// A 2 x 2 mm cell with `grains`, no field, gravity `g`, grain restitution
/// `e`, the TC model with `tc`, run for `duration`.
fn simulation(name: &str, grains: &[Grain], g: f64, e: f64, tc: f64, duration: f64) -> Simulation {
    let dir = folder("tc", name);
    let mut csv = String::from("x,y,z,vx,vy,vz,density\n");
    for ([x, y, z], [vx, vy, vz], rho) in grains {
        csv.push_str(&format!("{x:?},{y:?},{z:?},{vx:?},{vy:?},{vz:?},{rho:?}\n"));
    }
    std::fs::write(dir.join("grains.csv"), csv).unwrap();
    let text = format!(
        "[cell]\ngap = 1.5e-3\nsize = [2e-3, 2e-3]\n\
         [physics]\ngravity = {g:?}\n\
         [grains]\nradius = {A:?}\ndensity = {RHO:?}\ninit = \"file\"\nfile = \"grains.csv\"\n\
         [contact]\ngrain_restitution = {e:?}\ntc = {tc:?}\n\
         [run]\nduration = {duration:?}\n"
    );
    let scene = edgran::scene::from_toml_str(&text, name, Path::new(&dir), &[]).unwrap();
    let mut sim = Simulation::new(&scene).unwrap();
    sim.set_audit(true);
    sim
}

/// The collision records of grain `i`.
fn collisions_of(events: &[EventRecord], i: usize) -> Vec<EventRecord> {
    events
        .iter()
        .filter(|e| e.kind == EventKind::Collision && e.grain == i)
        .copied()
        .collect()
}

#[test]
fn a_collision_within_tc_of_the_previous_one_is_elastic_and_one_just_outside_is_not() {
    // Three grains on a line (mid-gap, no gravity): A moves at v onto B
    // at rest, B then runs into C at rest. Equal masses, restitution e:
    // after A-B, v_B = v (1 + e) / 2; B meets C after s / v_B (s the
    // surface gap). If that is less than tc the B-C collision is elastic
    // (B stops, C takes v_B), else C takes v_B (1 + e) / 2 and B keeps
    // v_B (1 - e) / 2.
    let (v, e, s1, s2) = (0.1, 0.5, 20e-6, 30e-6);
    let (y, z) = (1e-3, 0.75e-3);
    let xa = 0.3e-3;
    let xb = xa + 2.0 * A + s1;
    let xc = xb + 2.0 * A + s2;
    let grains = [
        ([xa, y, z], [v, 0.0, 0.0], RHO),
        ([xb, y, z], [0.0; 3], RHO),
        ([xc, y, z], [0.0; 3], RHO),
    ];
    let t1 = s1 / v;
    let vb = v * (1.0 + e) / 2.0;
    let dt = s2 / vb;
    let t2 = t1 + dt;
    for (case, tc, elastic) in [("inside", 1.01 * dt, true), ("outside", 0.99 * dt, false)] {
        // Stop before A catches up with B again.
        let mut sim = simulation(case, &grains, 0.0, e, tc, t2 + 0.1 * dt);
        let mut events = Events::default();
        sim.run(&mut events, &mut Unmonitored).unwrap();
        let c = collisions_of(&events.0, 2);
        assert_eq!(c.len(), 1, "{case}: C collides once: {:?}", events.0);
        assert!(
            (c[0].time - t2).abs() < 1e-12 * t2,
            "{case}: {} vs {t2}",
            c[0].time
        );
        let (vb_after, vc_after) = if elastic {
            (0.0, vb)
        } else {
            (vb * (1.0 - e) / 2.0, vb * (1.0 + e) / 2.0)
        };
        let b = collisions_of(&events.0, 1);
        assert_eq!(b.len(), 2, "{case}: B collides with A, then with C");
        let close = |x: f64, want: f64| (x - want).abs() < 1e-12 * v;
        assert!(close(c[0].velocity.x, vc_after), "{case}: C {:?}", c[0]);
        assert!(close(b[1].velocity.x, vb_after), "{case}: B {:?}", b[1]);
        // The first collision, of grains that never collided, has e.
        assert!(close(b[0].velocity.x, vb), "{case}: A-B {:?}", b[0]);
    }
}

/// The collision times of a grain dropped from rest at height `h` above
/// its contact with a fixed sphere below it, up to `duration`: it
/// reaches the contact at `u0 = sqrt(2 g h)` after `sqrt(2 h / g)`; after
/// an impact at speed `u` it leaves at `u` if its previous collision was
/// less than `tc` before (elastic), else at `e u`, and is back after
/// `2 w / g` at the speed `w` it left with.
fn chatter_times(h: f64, g: f64, e: f64, tc: f64, duration: f64) -> Vec<f64> {
    let mut t = (2.0 * h / g).sqrt();
    let mut u = g * t;
    let mut last = f64::NEG_INFINITY;
    let mut times = Vec::new();
    while t <= duration {
        times.push(t);
        let w = if t - last < tc { u } else { e * u };
        last = t;
        t += 2.0 * w / g;
        u = w;
    }
    times
}

#[test]
fn a_grain_chattering_on_a_resting_one_stops_losing_energy_once_its_hops_are_shorter_than_tc() {
    // Without the TC model the hops shrink by e each time and an infinite
    // number of collisions happens before t0 + 2 w0 / (g (1 - e)) (a
    // Zeno point). With it, the first hop shorter than tc ends in an
    // elastic collision, and from then on the grain hops at that height
    // for ever: the run reaches its end. Hops of T0 = 4.5 ms (h = 0.1 mm,
    // e = 1/2) halve: 4.5, 2.26, 1.13, 0.56 ms; tc just below and just
    // above the third.
    let (g, e, h): (f64, f64, f64) = (9.81, 0.5, 1e-4);
    let (x, y) = (1e-3, 1e-3);
    let grains = [
        ([x, y, 3.0 * A + h], [0.0; 3], RHO),
        ([x, y, A], [0.0; 3], HEAVY),
    ];
    let duration = 0.05;
    let third = 2.0 * e.powi(3) * (2.0 * g * h).sqrt() / g;
    for (case, tc) in [("below", 0.99 * third), ("above", 1.01 * third)] {
        let want = chatter_times(h, g, e, tc, duration);
        let mut sim = simulation(case, &grains, g, e, tc, duration);
        let mut events = Events::default();
        sim.run(&mut events, &mut Unmonitored).unwrap();
        assert_eq!(sim.time(), duration, "{case}: the run reaches its end");
        let got = collisions_of(&events.0, 0);
        assert_eq!(got.len(), want.len(), "{case}: collisions");
        for (k, (c, t)) in got.iter().zip(&want).enumerate() {
            // Round-off of the flight times adds up over the hops.
            assert!(
                (c.time - t).abs() < 1e-9 * duration,
                "{case}: collision {k} at {} s, expected {t} s",
                c.time
            );
        }
    }
    // The two cases differ by one inelastic collision: below, the third
    // hop ends inelastically and the grain settles into hops of half its
    // length, twice as many in the same time.
    let below = chatter_times(h, g, e, 0.99 * third, duration).len();
    let above = chatter_times(h, g, e, 1.01 * third, duration).len();
    assert!(below > above + 10, "{below} vs {above}");
}

/// Three equal spheres on a line, free flight between collisions, the TC
/// rule at each collision: the collision times of the middle grain (the
/// first `max` of them) up to `duration` and the velocities at the end.
fn line_of_three(
    x: [f64; 3],
    v: [f64; 3],
    e: f64,
    tc: f64,
    duration: f64,
    max: usize,
) -> (Vec<f64>, [f64; 3]) {
    let (mut x, mut v, mut t) = (x, v, 0.0);
    let mut last = [f64::NEG_INFINITY; 3];
    let mut times = Vec::new();
    while times.len() < max {
        // The next contact of a neighbouring pair that approaches.
        let next = [(0, 1), (1, 2)]
            .into_iter()
            .filter(|&(i, j)| v[i] > v[j])
            .map(|(i, j)| ((x[j] - x[i] - 2.0 * A) / (v[i] - v[j]), i, j))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        let Some((dt, i, j)) = next.filter(|n| t + n.0 <= duration) else {
            break;
        };
        t += dt;
        for k in 0..3 {
            x[k] += v[k] * dt;
        }
        let r = if t - last[i] < tc || t - last[j] < tc {
            1.0
        } else {
            e
        };
        let (mean, half) = (0.5 * (v[i] + v[j]), 0.5 * (v[i] - v[j]));
        (v[i], v[j]) = (mean - r * half, mean + r * half);
        (last[i], last[j]) = (t, t);
        times.push(t);
    }
    (times, v)
}

#[test]
fn three_grains_in_inelastic_collapse_separate_again_with_tc() {
    // A grain between two others on a line, with restitution below
    // 7 - 4 sqrt(3) = 0.072, collides alternately with both at
    // geometrically shrinking intervals: inelastic collapse, infinitely
    // many collisions in finite time (McNamara and Young, Phys. Fluids A
    // 4, 496, 1992). Without TC the engine follows the collapse down to
    // round-off (the intervals shrink by the same ratio as in the exact
    // sequence, computed here) and the three end up moving together;
    // with tc = 1 us the collisions that come within tc are elastic, the
    // sequence is finite and the grains separate: collision times and
    // final velocities those of the same rules on a line, momentum kept.
    let (e, v) = (0.02, 0.1);
    let (y, z) = (1e-3, 0.75e-3);
    let x = [0.7e-3, 0.7e-3 + 2.0 * A + 10e-6, 0.7e-3 + 4.0 * A + 33e-6];
    let u = [v, 0.0, -0.9 * v];
    let grains: Vec<Grain> = (0..3)
        .map(|k| ([x[k], y, z], [u[k], 0.0, 0.0], RHO))
        .collect();
    let velocities =
        |sim: &Simulation| -> [f64; 3] { std::array::from_fn(|i| sim.state_of(i, sim.time()).1.x) };
    let duration = 0.01;

    let (exact, _) = line_of_three(x, u, e, 0.0, duration, 8);
    let mut sim = simulation("collapse-off", &grains, 0.0, e, 0.0, duration);
    let mut events = Events::default();
    sim.run(&mut events, &mut Unmonitored).unwrap();
    let got: Vec<f64> = collisions_of(&events.0, 1).iter().map(|c| c.time).collect();
    assert!(got.len() > exact.len(), "{} collisions", got.len());
    for (k, (a, b)) in got.iter().zip(&exact).enumerate() {
        assert!(
            (a - b).abs() < 1e-12 * duration,
            "collision {k}: {a} vs {b}"
        );
    }
    let shortest = got
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    assert!(shortest < 1e-13, "collapse: shortest interval {shortest} s");
    let end = velocities(&sim);
    assert!(
        (end[0] - end[2]).abs() < 1e-9 * v && (end[1] - end[2]).abs() < 1e-9 * v,
        "after the collapse the three move together: {end:?}"
    );

    let tc = 1e-6;
    let (exact, exact_end) = line_of_three(x, u, e, tc, duration, 1000);
    let mut sim = simulation("collapse-tc", &grains, 0.0, e, tc, duration);
    let mut events = Events::default();
    sim.run(&mut events, &mut Unmonitored).unwrap();
    assert_eq!(sim.time(), duration);
    let got: Vec<f64> = collisions_of(&events.0, 1).iter().map(|c| c.time).collect();
    assert_eq!(
        got.len(),
        exact.len(),
        "collisions of the middle grain: {got:?}"
    );
    for (k, (a, b)) in got.iter().zip(&exact).enumerate() {
        assert!(
            (a - b).abs() < 1e-12 * duration,
            "collision {k}: {a} vs {b}"
        );
    }
    let end = velocities(&sim);
    for k in 0..3 {
        assert!(
            (end[k] - exact_end[k]).abs() < 1e-9 * v,
            "{end:?} vs {exact_end:?}"
        );
    }
    assert!(
        exact_end[1] < exact_end[2],
        "the grains separate: {exact_end:?}"
    );
    let p0: f64 = u.iter().sum();
    let p1: f64 = end.iter().sum();
    assert!((p1 - p0).abs() < 1e-12 * v, "momentum {p0} -> {p1}");
}
