//! Charge exchange at grain contacts, `contact.charge_exchange =
//! "conductor"` (docs/model.md, "Grain-grain collisions"): two touching
//! conducting spheres share their charge and polarise along the line of
//! centres,
//!
//! `q_i' = (q_i + q_j) / 2 + kq a^2 E(t) (n_ij . z)`, `n_ij` the unit vector
//! from `j` to `i`, `kq = (2 pi^3 / 3) eps0`,
//!
//! exact for equal radii. Every expected charge is computed here from that
//! formula, with the charges before the contact (the init file's, or the
//! state of the resting grain before the run) and the line of centres of
//! the collision records.

use edgran::engine::{Simulation, Unmonitored};
use edgran::model::events::{EventKind, EventRecord};
use std::f64::consts::PI;
use std::path::Path;

mod common;
use common::{e1, folder, Events, A, EPS0, RHO};

/// `kq = (2 pi^3 / 3) eps0`, F/m.
fn kq() -> f64 {
    2.0 * PI.powi(3) / 3.0 * EPS0
}

/// A grain of the init file: position, velocity, radius, charge.
struct Grain {
    r: [f64; 3],
    v: [f64; 3],
    radius: f64,
    q: f64,
}

/// Loads a 2 x 2 mm cell with `grains` (init file with a charge column),
/// DC field `e0`, gravity `g`, conductor exchange; returns the charges of
/// the grains before the run and the events of the run.
fn run(
    name: &str,
    grains: &[Grain],
    e0: f64,
    g: f64,
    duration: f64,
) -> (Vec<f64>, Vec<EventRecord>) {
    let dir = folder("exchange", name);
    let mut csv = String::from("x,y,z,vx,vy,vz,radius,q\n");
    for k in grains {
        let ([x, y, z], [vx, vy, vz]) = (k.r, k.v);
        csv.push_str(&format!(
            "{x:?},{y:?},{z:?},{vx:?},{vy:?},{vz:?},{:?},{:?}\n",
            k.radius, k.q
        ));
    }
    std::fs::write(dir.join("grains.csv"), csv).unwrap();
    let text = format!(
        "[cell]\ngap = 1.5e-3\nsize = [2e-3, 2e-3]\n\
         [field]\namplitude = {e0:?}\nfrequency = 0.0\n\
         [physics]\ngravity = {g:?}\n\
         [grains]\nradius = {A:?}\ndensity = {RHO:?}\ninit = \"file\"\nfile = \"grains.csv\"\n\
         [contact]\ncharge_exchange = \"conductor\"\n\
         [run]\nduration = {duration:?}\n"
    );
    let scene = edgran::scene::from_toml_str(&text, name, Path::new(&dir), &[]).unwrap();
    let mut sim = Simulation::new(&scene).unwrap();
    sim.set_audit(true);
    let before = sim.grains().iter().map(|g| g.charge).collect();
    let mut events = Events::default();
    sim.run(&mut events, &mut Unmonitored).unwrap();
    (before, events.0)
}

/// The two records of the first collision, grain `i` first.
fn first_collision(events: &[EventRecord], i: usize) -> (EventRecord, EventRecord) {
    let k = events
        .iter()
        .position(|e| e.kind == EventKind::Collision)
        .expect("the grains collide");
    let (a, b) = (events[k], events[k + 1]);
    assert_eq!(b.kind, EventKind::Collision);
    assert_eq!((a.partner, b.partner), (Some(b.grain), Some(a.grain)));
    if a.grain == i {
        (a, b)
    } else {
        (b, a)
    }
}

/// `n_ij . z` of the line of centres from `j` to `i`.
fn nz(i: &EventRecord, j: &EventRecord) -> f64 {
    let d = i.position - j.position;
    d.z / d.norm()
}

/// Two fliers, grain 0 below grain 1, offset sideways by `dx` so that
/// they meet with a tilted line of centres, closing at 0.2 m/s.
fn pair(r0: f64, r1: f64, dx: f64, q: [f64; 2]) -> Vec<Grain> {
    let (x, y, z) = (1e-3, 1e-3, 0.5e-3);
    vec![
        Grain {
            r: [x, y, z],
            v: [0.0, 0.0, 0.1],
            radius: r0,
            q: q[0],
        },
        Grain {
            r: [x + dx, y, z + 2.5 * (r0 + r1)],
            v: [0.0, 0.0, -0.1],
            radius: r1,
            q: q[1],
        },
    ]
}

#[test]
fn equal_conductors_share_their_charge_and_polarise_along_the_line_of_centres() {
    // No gravity; a DC field, so E(t) = E0 at the contact. Total charge is
    // conserved and the upper grain takes + kq a^2 E0 n_z, the lower one
    // the opposite, for both signs of the field.
    for (case, e0) in [("up", 1e5), ("down", -1e5)] {
        let q = [1.0e-15, -3.0e-15];
        let (before, events) = run(case, &pair(A, A, A, q), e0, 0.0, 2e-3);
        assert_eq!(before, q, "the init file's charges");
        let (c0, c1) = first_collision(&events, 0);
        let n = nz(&c0, &c1);
        // The lower grain 0 meets the upper one along a line tilted by
        // asin(dx / 2a) = 30 degrees: n_01 . z = -cos 30.
        assert!((n + 3f64.sqrt() / 2.0).abs() < 1e-6, "n_z = {n}");
        let polar = kq() * A * A * e0 * n;
        let mean = 0.5 * (q[0] + q[1]);
        let scale = q[0].abs() + q[1].abs() + polar.abs();
        // Charges to round-off of the largest term.
        let tol = 1e-12 * scale;
        assert!((c0.charge - (mean + polar)).abs() < tol, "{case}: {c0:?}");
        assert!((c1.charge - (mean - polar)).abs() < tol, "{case}: {c1:?}");
        assert!(
            (c0.charge + c1.charge - (q[0] + q[1])).abs() < tol,
            "{case}: charge not conserved"
        );
        // The upper grain carries the charge the field pushes up.
        assert!((c1.charge - c0.charge) * e0 > 0.0, "{case}: sign");
    }
}

#[test]
fn unequal_conductors_conserve_charge_and_polarise_between_the_equal_pairs() {
    // The formula is exact for equal radii only; for radii a < b the
    // polarisation charge of the pair lies between that of two spheres of
    // radius a and that of two of radius b (the induced dipole of a
    // conductor grows with its size), with the sign of E0 n_z, and the
    // total charge is conserved whatever the split.
    let (small, big) = (A, 2.0 * A);
    let e0 = 1e5;
    let q = [2.0e-15, 0.5e-15];
    let (before, events) = run("unequal", &pair(small, big, A, q), e0, 0.0, 2e-3);
    assert_eq!(before, q);
    let (c0, c1) = first_collision(&events, 0);
    let n = nz(&c0, &c1);
    assert!(n < 0.0, "grain 0 is the lower one: n_z = {n}");
    let mean = 0.5 * (q[0] + q[1]);
    let polar = c0.charge - mean;
    let tol = 1e-12 * (q[0].abs() + q[1].abs() + kq() * big * big * e0);
    assert!(
        (c0.charge + c1.charge - (q[0] + q[1])).abs() < tol,
        "charge not conserved: {} + {} vs {}",
        c0.charge,
        c1.charge,
        q[0] + q[1]
    );
    assert!(
        (c1.charge - mean + polar).abs() < tol,
        "split about the mean"
    );
    assert!(polar * e0 * n > 0.0, "sign of the polarisation: {polar}");
    let lo = kq() * small * small * e0 * n.abs();
    let hi = kq() * big * big * e0 * n.abs();
    assert!(
        polar.abs() >= lo * (1.0 - 1e-12) && polar.abs() <= hi * (1.0 + 1e-12),
        "polarisation {polar} outside [{lo}, {hi}]"
    );
}

#[test]
fn a_resting_partner_shares_and_polarises_too() {
    // Gravity on, DC field 0.5 E1: the resting grain stays on the plate
    // (no dislodging) and a charged flier falls onto it, offset by a
    // radius: n from the resting grain to the flier has n_z = cos 30. The
    // resting grain's charge before the contact is its state before the
    // run.
    let e0 = 0.5 * e1();
    let (x, y) = (1e-3, 1e-3);
    let grains = [
        Grain {
            r: [x + A, y, 5.0 * A],
            v: [0.0; 3],
            radius: A,
            q: 3.0e-15,
        },
        Grain {
            r: [x, y, A],
            v: [0.0; 3],
            radius: A,
            q: 0.0,
        },
    ];
    let (before, events) = run("resting", &grains, e0, 9.81, 0.01);
    let (flier, rest) = first_collision(&events, 0);
    assert!(
        events
            .iter()
            .filter(|e| e.grain == 1)
            .all(|e| e.kind == EventKind::Collision),
        "the resting grain never leaves"
    );
    let n = nz(&flier, &rest);
    assert!((n - 3f64.sqrt() / 2.0).abs() < 1e-6, "n_z = {n}");
    assert_eq!(rest.velocity.norm(), 0.0, "{rest:?}");
    let mean = 0.5 * (before[0] + before[1]);
    let polar = kq() * A * A * e0 * n;
    let tol = 1e-12 * (before[0].abs() + before[1].abs() + polar.abs());
    assert!((flier.charge - (mean + polar)).abs() < tol, "{flier:?}");
    assert!((rest.charge - (mean - polar)).abs() < tol, "{rest:?}");
}
