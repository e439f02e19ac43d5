//! Whole runs with drag (`[medium]`, docs/model.md, "Drag in air"): a
//! grain dropped in air against the solution of its equation of motion
//! worked out here, an audited many-grain run in air, the vacuum default,
//! and the scenes drag refuses.
//!
//! The flights themselves (AC and DC, against an independent
//! high-precision integration) are checked in `drag_flights.rs`.

use edgran::engine::Simulation;
use edgran::model::events::{EventKind, NoOutput};
use std::path::Path;

mod common;
use common::{edgran, fails_with, grains_csv, run_audited, Events, Row, Scratch, A, G, RHO};

/// Viscosity of air at 20 C, Pa s.
const ETA: f64 = 1.81e-5;

/// `gamma = 6 pi eta a / m = 9 eta / (2 a^2 rho)`, 1/s.
fn gamma() -> f64 {
    9.0 * ETA / (2.0 * A * A * RHO)
}

/// The root of the increasing `f` on `[lo, hi]`, by bisection to the last
/// bit.
fn root(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    assert!(f(lo) < 0.0 && f(hi) > 0.0);
    loop {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            return hi;
        }
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
}

/// A grain dropped from rest at height `h` above its contact in air,
/// restitution 0.8: with `z'' = -g - gamma z'`, a flight launched up at
/// `u` from the contact is at `z(T) = (u + g / gamma)(1 - e^{-gamma T}) /
/// gamma - g T / gamma` with velocity `(u + g / gamma) e^{-gamma T} - g /
/// gamma`; the fall from rest at `h` lands when `h = (g / gamma^2)
/// (gamma T + e^{-gamma T} - 1)`. The first landings and impact speeds of
/// the engine equal those roots (bisection of these expressions, not the
/// engine's closed form) to 1e-12, and come later and slower than in
/// vacuum.
#[test]
fn a_grain_dropped_in_air_lands_as_its_equation_of_motion_says() {
    let dir = Scratch::new("drag-drop");
    let h = 1e-3;
    let csv = grains_csv(&[Row {
        r: [3.5e-3, 3.5e-3, A + h],
        v: [0.0; 3],
        rho: RHO,
        radius: A,
    }]);
    std::fs::write(dir.path("drop.csv"), csv).unwrap();
    let text = format!(
        "[cell]\ngap = 1.5e-3\nsize = [7e-3, 7e-3]\n[field]\namplitude = 0.0\n\
         [grains]\nradius = {A:?}\ndensity = {RHO:?}\ninit = \"file\"\nfile = \"drop.csv\"\n\
         [contact]\nplate_restitution = 0.8\nsettle_speed = 1e-4\n\
         [medium]\nviscosity = {ETA:?}\n[run]\nduration = 0.5\nseed = 1\n"
    );
    let events = run_audited(&text, "drop.toml", dir.dir());
    let landings: Vec<_> = events
        .iter()
        .filter(|e| e.kind == EventKind::Bottom)
        .collect();
    assert!(landings.len() >= 4, "{} landings", landings.len());

    let gm = gamma();
    let vt = G / gm; // terminal speed
    let fall = |t: f64| vt / gm * (gm * t - 1.0 + (-gm * t).exp()) - h;
    let t1 = root(fall, 0.0, 1.0);
    let v1 = vt * (1.0 - (-gm * t1).exp());
    let (mut t, mut speed) = (t1, v1);
    for (k, e) in landings.iter().take(4).enumerate() {
        assert!(
            (e.time - t).abs() <= 1e-12 * t,
            "landing {k}: {} against {t}",
            e.time
        );
        assert!(
            (e.normal_speed - speed).abs() <= 1e-12 * speed,
            "landing {k}: speed {} against {speed}",
            e.normal_speed
        );
        // The next hop: up at u = e v, back when z returns to 0 after the
        // apex (z > 0 before).
        let u = 0.8 * speed;
        let z = |s: f64| (u + vt) * (1.0 - (-gm * s).exp()) / gm - vt * s;
        let apex = (1.0 + u / vt).ln() / gm;
        let hop = root(|s| -z(s), apex, apex + 1.0);
        speed = -((u + vt) * (-gm * hop).exp() - vt);
        t += hop;
    }
    // Vacuum: the fall takes sqrt(2 h / g) and lands at sqrt(2 g h).
    assert!(t1 > (2.0 * h / G).sqrt() && v1 < (2.0 * G * h).sqrt());
}

/// The letter's cell in air (`tests/scenes/audit_ac_air.toml`: 1000
/// grains, AC field, image zones, screening, inelastic collisions, rough
/// plates): 3e5 events with the audit on, which fails the run at any
/// overlap beyond 1e-9 of a contact distance or any grain out of the gap,
/// so that every prediction under drag (plate hits, zone and cell exits,
/// straight and curved pair contacts) is checked against the positions
/// the flights give.
#[test]
fn an_audited_run_in_air_completes() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/audit_ac_air.toml");
    let scene = edgran::scene::load(&path, &[]).unwrap();
    let mut sim = Simulation::new(&scene).unwrap();
    sim.set_audit(true);
    while sim.counters().physical_events() < 300_000 {
        match sim.step(&mut NoOutput) {
            Ok(true) => {}
            Ok(false) => panic!("the run ended at {} s", sim.time()),
            Err(e) => panic!("{e} at {} s", sim.time()),
        }
    }
    let c = sim.counters();
    for kind in [EventKind::Collision, EventKind::Top, EventKind::Bottom] {
        assert!(c.events[kind.index()] > 1000, "{kind:?}: {:?}", c.events);
    }
}

/// `[medium]` with zero viscosity is the vacuum: the same events to the
/// bit as a scene without the section.
#[test]
fn zero_viscosity_is_the_vacuum() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/audit_ac_letter.toml");
    let run = |set: &[String]| {
        let mut scene = edgran::scene::load(&path, set).unwrap();
        scene.run.duration = 0.05;
        let mut sim = Simulation::new(&scene).unwrap();
        let mut events = Events::default();
        sim.run(&mut events, &mut edgran::engine::Unmonitored)
            .unwrap();
        events.0
    };
    let vacuum = run(&[]);
    let zero = run(&["medium.viscosity=0".to_string()]);
    assert!(vacuum.len() > 1000);
    common::assert_same_events(&vacuum, &zero);
    let air = run(&["medium.viscosity=1.81e-5".to_string()]);
    assert!(
        air.iter()
            .zip(&vacuum)
            .any(|(a, v)| a.time.to_bits() != v.time.to_bits()),
        "drag changes the flights"
    );
}

/// What drag refuses, before simulating, naming the key: grains of
/// another size from an init file, and the vacuum-only references.
#[test]
fn drag_refuses_what_it_cannot_move_and_the_vacuum_references() {
    let dir = Scratch::new("drag-refusals");
    let rows = [
        Row {
            r: [1e-3, 1e-3, A],
            v: [0.0; 3],
            rho: RHO,
            radius: A,
        },
        Row {
            r: [2e-3, 2e-3, 2.0 * A],
            v: [0.0; 3],
            rho: RHO,
            radius: 2.0 * A,
        },
    ];
    std::fs::write(dir.path("two.csv"), grains_csv(&rows)).unwrap();
    let scene = dir.path("two.toml");
    std::fs::write(
        &scene,
        "[cell]\ngap = 1.5e-3\nsize = [4e-3, 4e-3]\n[field]\namplitude = 3e5\nfrequency = 40.0\n\
         [grains]\nradius = 17.5e-6\ndensity = 8960.0\ninit = \"file\"\nfile = \"two.csv\"\n\
         [medium]\nviscosity = 1.81e-5\n[run]\nduration = 0.1\nseed = 1\n",
    )
    .unwrap();
    let events = dir.path("events.csv");
    fails_with(
        edgran(&[
            "run".as_ref(),
            scene.as_os_str(),
            "--events".as_ref(),
            events.as_os_str(),
        ]),
        &["medium.viscosity", "grain 1", "one size and density"],
    );
    let single = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/letter-single-grain.toml");
    let in_air = dir.path("single-air.toml");
    let text = std::fs::read_to_string(single).unwrap();
    std::fs::write(&in_air, format!("{text}\n[medium]\nviscosity = 1.81e-5\n")).unwrap();
    let out = dir.path("accuracy");
    fails_with(
        edgran(&[
            "accuracy".as_ref(),
            "--scene".as_ref(),
            in_air.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ]),
        &["medium.viscosity", "drag"],
    );
}
