//! Grains placed at exactly their contact distance `sigma = a_i + a_j` at
//! an oblique angle in the plane: the computed distance rounds below
//! `sigma` (an overlap of round-off). A grain that then lifts off, or is
//! knocked off the plate, next to such a neighbour must not make the
//! event loop repeat collisions (or searches) at one instant, and the
//! motion must be the exact one: side by side, a grain lifting off
//! vertically slides along its neighbour without a collision.

use edgran::engine::Simulation;
use edgran::error::Error;
use edgran::model::events::{EventKind, EventRecord};
use std::f64::consts::PI;

mod common;
use common::{
    assert_time, e1, first_liftoff, folder, grains_csv, resting_sized, Events, Row, A, G, HEAVY,
    RHO, ZETA3,
};

/// What a bounded run did.
struct Outcome {
    events: Vec<EventRecord>,
    /// The run reached its end within the bound of calendar entries.
    finished: bool,
    /// Calendar entries processed.
    pops: u64,
    /// The error that stopped it, if any.
    error: Option<Error>,
}

/// Runs the grains of `rows` in a 2 x 2 mm cell with the extra sections,
/// audited, for at most `max_pops` calendar entries.
fn run_bounded(name: &str, rows: &[Row], extra: &str, max_pops: u64) -> Outcome {
    let dir = folder("roundoff", name);
    std::fs::write(dir.join("grains.csv"), grains_csv(rows)).unwrap();
    let text = format!(
        "[cell]\ngap = 1.5e-3\nsize = [2e-3, 2e-3]\n\
         [grains]\nradius = {A:?}\ndensity = {RHO:?}\ninit = \"file\"\nfile = \"grains.csv\"\n\
         {extra}"
    );
    let scene = edgran::scene::from_toml_str(&text, name, &dir, &[]).unwrap();
    let mut sim = Simulation::new(&scene).unwrap();
    sim.set_audit(true);
    let mut events = Events::default();
    let mut finished = false;
    let mut error = None;
    while sim.counters().calendar_pops < max_pops {
        match sim.step(&mut events) {
            Ok(true) => {}
            Ok(false) => {
                finished = true;
                break;
            }
            Err(e) => {
                error = Some(e);
                break;
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    Outcome {
        events: events.0,
        finished,
        pops: sim.counters().calendar_pops,
        error,
    }
}

/// Runs as [`run_bounded`] and asserts that the run reached its end, with
/// no error, time running forward. Returns the events.
fn run_to_end(name: &str, rows: &[Row], extra: &str) -> Vec<EventRecord> {
    let out = run_bounded(name, rows, extra, 10_000);
    assert!(out.error.is_none(), "{name}: {:?}", out.error);
    assert!(out.finished, "{name}: {} calendar entries", out.pops);
    assert_ordered(&out.events);
    out.events
}

/// The largest number of collisions (pairs) at one instant.
fn most_collisions_at_one_instant(events: &[EventRecord]) -> usize {
    let mut times: Vec<f64> = events
        .iter()
        .filter(|e| e.kind == EventKind::Collision)
        .map(|e| e.time)
        .collect();
    times.sort_by(f64::total_cmp);
    times
        .chunk_by(|a, b| a == b)
        .map(|c| c.len() / 2)
        .max()
        .unwrap_or(0)
}

/// Time never runs backward in the stream.
fn assert_ordered(events: &[EventRecord]) {
    assert!(events.windows(2).all(|w| w[0].time <= w[1].time));
    assert!(events
        .iter()
        .all(|e| e.time.is_finite() && e.velocity.iter().all(|c| c.is_finite())));
}

/// The point at distance `d` from `(x, y)` at `deg` degrees in the plane.
fn at_angle(x: f64, y: f64, d: f64, deg: f64) -> (f64, f64) {
    let th = deg * PI / 180.0;
    (x + d * th.cos(), y + d * th.sin())
}

/// The distance of two planar points as the engine computes it, relative
/// to `d`.
fn distance_ratio(p: (f64, f64), q: (f64, f64), d: f64) -> f64 {
    nalgebra::Vector3::new(q.0 - p.0, q.1 - p.1, 0.0).norm() / d
}

const ANGLES: [f64; 6] = [30.0, 45.0, 60.0, 73.0, 17.0, 121.0];
const CENTRE: (f64, f64) = (1e-3, 1e-3);

#[test]
fn placements_at_contact_round_below_sigma() {
    // The premise of the tests below: at some of these angles the
    // distance of grains placed at 2a comes out below 2a.
    let below = ANGLES
        .iter()
        .filter(|&&deg| {
            let q = at_angle(CENTRE.0, CENTRE.1, 2.0 * A, deg);
            distance_ratio(CENTRE, q, 2.0 * A) < 1.0
        })
        .count();
    assert!(below >= 2, "{below} of {} angles round below", ANGLES.len());
}

/// A field 1.2 E1 at 40 Hz, no screening, and the contact section.
fn field_scene(contact: &str) -> String {
    format!(
        "[field]\namplitude = {:?}\nfrequency = 40.0\n\
         [contact]\nplate_restitution = 0.5\ngrain_restitution = 0.8\nsettle_speed = 5e-3\n\
         {contact}[run]\nduration = 0.03\n",
        1.2 * e1()
    )
}

/// The lift-off time of a copper grain of radius A from rest at t = 0 in
/// the field of `field_scene`: |E| = E1 first at asin(E1 / E0) / w.
fn t_lift() -> f64 {
    (1.0 / 1.2f64).asin() / (2.0 * PI * 40.0)
}

#[test]
fn lift_off_beside_a_touching_neighbour_slides_along_it() {
    // A copper grain beside a heavy resting grain at contact (or
    // overlapping it by less than the placement's tolerance 1e-9): it
    // lifts at t_L and flies straight up. The relative motion is vertical
    // and the planar distance stays put, so the two only slide along their
    // contact: no collision, ever. Before the fix the search for this pair
    // gave up without advancing, at the lift-off instant, for ever.
    for overlap in [0.0, 3e-10] {
        for deg in ANGLES {
            let d = 2.0 * A * (1.0 - overlap);
            let (x, y) = at_angle(CENTRE.0, CENTRE.1, d, deg);
            let rows = [
                resting_sized(CENTRE.0, CENTRE.1, RHO, A),
                resting_sized(x, y, HEAVY, A),
            ];
            let name = format!("lift{deg}-{overlap}");
            let events = run_to_end(&name, &rows, &field_scene(""));
            assert_time(first_liftoff(&events, 0), t_lift());
            // It comes back down (the field is too weak at 40 Hz to carry
            // it to the top plate).
            assert!(events
                .iter()
                .any(|e| matches!(e.kind, EventKind::Bottom | EventKind::Settle)));
            let hits = events.iter().filter(|e| e.kind == EventKind::Collision);
            assert_eq!(hits.count(), 0, "{name}");
        }
    }
}

#[test]
fn lift_off_under_a_bigger_neighbour_hops_apart_or_takes_the_floor() {
    // Grains of radii a and 2a touching on the plate: their centres are
    // a apart in height, so the contact normal is oblique. When the big
    // one lifts (the small one is heavy), the small one lies below its
    // contact, and they separate: no collision. When the small one lifts
    // under the big heavy one, it is pressed into it with no speed to get
    // away: hard spheres would collide for ever at the lift-off instant.
    // Without contact.min_separation_speed the small grain hops off along
    // the normal at the speed that lifts it, against the acceleration A
    // pressing it in, to a hundredth of the mean radius, sqrt(2 A h) (the
    // run goes on; before, it stopped with an error naming the grains);
    // with s > 0 it leaves the contact at s along the normal (the big one
    // is immobile). (That push
    // sends it down onto the plate at its lift-off instant: it must not
    // settle there, for the lift-off condition holds then.)
    let d = (9.0f64 - 1.0).sqrt() * A; // planar distance of contact
    for deg in ANGLES {
        let (x, y) = at_angle(CENTRE.0, CENTRE.1, d, deg);
        // The big grain lifts: radius 2a copper needs E1 sqrt(2) > E0
        // = 1.2 E1, so it would not; a lighter big grain lifts like a
        // copper grain of radius a (E1^2 ~ rho a): density RHO / 2.
        let big_lifts = [
            resting_sized(CENTRE.0, CENTRE.1, RHO / 2.0, 2.0 * A),
            resting_sized(x, y, HEAVY, A),
        ];
        let name = format!("big{deg}");
        let events = run_to_end(&name, &big_lifts, &field_scene(""));
        let lift = first_liftoff(&events, 0);
        assert_time(lift, t_lift());
        let first_hit = events.iter().find(|e| e.kind == EventKind::Collision);
        assert!(
            first_hit.is_none_or(|h| h.time > lift),
            "{name}: {first_hit:?}"
        );

        let small_lifts = [
            resting_sized(CENTRE.0, CENTRE.1, RHO, A),
            resting_sized(x, y, HEAVY, 2.0 * A),
        ];
        let name = format!("small{deg}");
        // At lift-off the contact force balances gravity; in flight q E =
        // (kq / kF) m g: the small grain accelerates up at (kq/kF - 1) g,
        // and along the normal from the big grain (n_z = -1/3) that
        // presses the pair together at A = (kq/kF - 1) g / 3.
        let kq_over_kf = (2.0 * PI.powi(3) / 3.0) / (4.0 * PI * (ZETA3 + 1.0 / 6.0));
        let press = (kq_over_kf - 1.0) * G / 3.0;
        let hop = (2.0 * press * 0.01 * 1.5 * A).sqrt();
        let floor = format!("min_separation_speed = {:?}\n", 2e-3);
        for (extra, s) in [(String::new(), hop), (floor, 2e-3)] {
            let events = run_to_end(&name, &small_lifts, &field_scene(&extra));
            let hit = events
                .iter()
                .find(|e| e.kind == EventKind::Collision && e.grain == 0)
                .expect("pushed off at the floor");
            // At once, or (when the placement rounded the distance above 3a)
            // as soon as the field has closed that round-off gap.
            assert!(
                hit.time >= t_lift() && hit.time - t_lift() < 1e-6,
                "{name}: {hit:?}"
            );
            // n from the big grain to the small one: (-cos, -sin) d and -a
            // in height, over 3a.
            let th = deg * PI / 180.0;
            let n = [
                -d * th.cos() / (3.0 * A),
                -d * th.sin() / (3.0 * A),
                -1.0 / 3.0,
            ];
            let vn: f64 = (0..3).map(|k| hit.velocity[k] * n[k]).sum();
            // (The hop's acceleration is that of the lift-off instant, to
            // round-off of the contact.)
            assert!((vn - s).abs() <= 1e-6 * s, "{name}: {vn} vs {s}");
            assert!(most_collisions_at_one_instant(&events) <= 1);
        }
    }
}

#[test]
fn dislodged_grain_beside_a_touching_neighbour_finishes() {
    // A flier falls on resting grain 1 from the side away from grain 2,
    // which touches grain 1 at an oblique angle: the impact dislodges
    // grain 1 and drives it into grain 2 (immobile, heavy) at the same
    // instant. With e_g = 0 the three-body contact resolves by a
    // geometric sequence of binary collisions at that instant (inelastic
    // collapse, physical: the approach speeds shrink by a constant factor
    // each round); it must end once they reach round-off.
    // Before the fix the e_g = 0 runs stalled at that instant.
    for deg in ANGLES {
        for eg in [0.0, 0.5, 1.0] {
            let (x, y) = at_angle(CENTRE.0, CENTRE.1, 2.0 * A, deg);
            let th = deg * PI / 180.0;
            let off = 1.2 * A;
            let rows = [
                // Above grain 1, offset away from grain 2, falling.
                Row {
                    r: [
                        CENTRE.0 - off * th.cos(),
                        CENTRE.1 - off * th.sin(),
                        2.8 * A,
                    ],
                    v: [0.0, 0.0, -0.5],
                    rho: RHO,
                    radius: A,
                },
                resting_sized(CENTRE.0, CENTRE.1, RHO, A),
                resting_sized(x, y, HEAVY, A),
            ];
            let extra = format!(
                "[contact]\nplate_restitution = 0.5\ngrain_restitution = {eg:?}\n\
                 settle_speed = 5e-3\ndislodge = true\n[run]\nduration = 0.02\n"
            );
            let name = format!("dislodge{deg}-{eg}");
            let events = run_to_end(&name, &rows, &extra);
            let knocked = events
                .iter()
                .find(|e| e.kind == EventKind::Collision && e.grain == 1)
                .expect("grain 1 is hit");
            assert!(knocked.velocity.z > 0.0, "{name}: dislodged");
            // e_g = 0: the chain at the impact instant shrinks the approach
            // speeds geometrically; from 0.4 m/s to round-off that is far
            // fewer than 200 pairs.
            assert!(most_collisions_at_one_instant(&events) < 200, "{name}");
        }
    }
}

#[test]
fn a_lattice_at_contact_is_accepted_and_its_overlaps_are_round_off() {
    // An FCC lattice of 4 n^3 sites in a periodic cube of side L has
    // nearest neighbours c / sqrt(2) apart, c = L / n. With a = c / (2
    // sqrt 2) they touch exactly; computed, some pairs come out below 2a
    // by round-off. Such a lattice must be accepted (only overlaps above
    // the audit's 1e-9 of 2a are errors), and one with radii a relative
    // 1e-6 too large must not.
    let n = 3usize;
    let mut below = 0;
    for side in [1.0e-3, 1.1e-3, 1.3e-3, 0.7e-3] {
        let c = side / n as f64;
        let a = c / (2.0 * 2f64.sqrt());
        let scene = |radius: f64| {
            format!(
                "[cell]\ngap = {side:?}\nsize = [{side:?}, {side:?}]\nwalls = \"periodic\"\n\
                 [grains]\ncount = {}\nradius = {radius:?}\ndensity = 1000.0\ninit = \"lattice\"\n\
                 speed = 0.0\n[physics]\ngravity = 0.0\n[run]\nduration = 1e-3\n",
                4 * n * n * n
            )
        };
        let dir = std::env::temp_dir();
        let ok = edgran::scene::from_toml_str(&scene(a), "lattice", &dir, &[]).unwrap();
        let grains = ok
            .initial_grains()
            .expect("a lattice at contact is accepted");
        for (i, p) in grains.iter().enumerate() {
            for q in &grains[..i] {
                let mut d = q.position - p.position;
                for k in 0..3 {
                    d[k] -= side * (d[k] / side).round();
                }
                let ratio = d.norm() / (2.0 * a);
                assert!(ratio >= 1.0 - 1e-12, "{ratio}");
                below += usize::from(ratio < 1.0);
            }
        }
        let dense =
            edgran::scene::from_toml_str(&scene(a * (1.0 + 1e-6)), "dense", &dir, &[]).unwrap();
        let err = dense
            .initial_grains()
            .expect_err("overlapping lattice")
            .to_string();
        assert!(err.contains("grains.count"), "{err}");
    }
    assert!(below > 0, "the premise: some neighbours round below 2a");
}
