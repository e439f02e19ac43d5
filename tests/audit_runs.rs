//! Long audited runs: at least 10^6 physical events each (collisions counted
//! once per pair, plus lift-offs and plate hits) with `set_audit(true)`, which
//! makes the engine check after every event that no two grains overlap by
//! more than 1e-9 of their contact distance and no grain has left the gap.
//! The audit raises the error; these tests assert that the run completes and
//! makes its events.
//!
//! The scenes (in `tests/scenes/`, also runnable with
//! `edgran run SCENE --audit`) cover elastic and inelastic grains, a dense
//! (packing fraction 0.45) and dilute gases, an AC field, gravity alone, and
//! a 1:5 mixture of radii (written here as an init file) in a DC field.

use edgran::engine::{Counters, Simulation};
use edgran::model::events::{EventKind, NoOutput};
use edgran::scene::{self, Scene};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Physical events each run makes.
const EVENTS: u64 = 1_000_000;

fn scene_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("scenes")
        .join(name)
}

fn load(name: &str) -> Scene {
    scene::load(&scene_path(name), &[]).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Runs `scene` with the audit on until it has made `EVENTS` physical
/// events; panics with the audit's message if it fails. Returns the
/// simulation at the end.
fn audited(name: &str, scene: &Scene) -> Simulation {
    let started = Instant::now();
    let mut sim = Simulation::new(scene).unwrap_or_else(|e| panic!("{name}: {e}"));
    sim.set_audit(true);
    while sim.counters().physical_events() < EVENTS {
        match sim.step(&mut NoOutput) {
            Ok(true) => {}
            Ok(false) => panic!(
                "{name}: the run ended at t = {:e} s after only {} of {EVENTS} events ({})",
                sim.time(),
                sim.counters().physical_events(),
                describe(sim.counters())
            ),
            Err(e) => panic!(
                "{name}: {e} (after {} events: {})",
                sim.counters().physical_events(),
                describe(sim.counters())
            ),
        }
    }
    println!(
        "{name}: {} grains, {} events in {:.3e} s simulated, {:.1} s wall: {}",
        sim.grains().len(),
        sim.counters().physical_events(),
        sim.time(),
        started.elapsed().as_secs_f64(),
        describe(sim.counters())
    );
    sim
}

/// Event counts by kind.
fn describe(c: &Counters) -> String {
    EventKind::ALL
        .iter()
        .map(|k| format!("{} {}", k.name(), c.events[k.index()]))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A folder of this process under the system's temporary folder, removed
/// when dropped (also when the test panics).
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temporary folder");
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.0).ok();
    }
}

fn count(sim: &Simulation, kind: EventKind) -> u64 {
    sim.counters().events[kind.index()]
}

// The slowest runs come first in name order, so that the two test threads
// share the work evenly.

/// The letter's cell in an AC field: lift-off, plate hits with charging,
/// inelastic collisions with charge exchange, rough plates.
#[test]
fn a_ac_field_letter_cell() {
    let sim = audited("audit_ac_letter.toml", &load("audit_ac_letter.toml"));
    assert!(count(&sim, EventKind::Liftoff) > 0);
    assert!(count(&sim, EventKind::Top) > 0);
    assert!(count(&sim, EventKind::Collision) > 0);
}

/// A 1:5 mixture of radii (17.5 and 87.5 um copper) in a DC field, from an
/// init file written here: both sizes lift off at once (E1 grows as sqrt(a):
/// 2.06e5 and 4.60e5 V/m, below E0 = 6.17e5 V/m), shuttle between the plates
/// and collide elastically.
#[test]
fn b_dc_field_radius_ratio_five_elastic() {
    let (small, big) = (17.5e-6, 87.5e-6);
    let (lx, ly) = (4e-3, 4e-3);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(106);
    // Random non-overlapping grains resting on the bottom plate (z = a,
    // v = 0), big ones first, minimum images in x and y.
    let mut grains: Vec<(f64, f64, f64)> = Vec::new();
    for radius in std::iter::repeat_n(big, 40).chain(std::iter::repeat_n(small, 800)) {
        loop {
            let x = rng.random_range(0.0..lx);
            let y = rng.random_range(0.0..ly);
            let free = grains.iter().all(|&(xo, yo, ro)| {
                let dx = (x - xo) - lx * ((x - xo) / lx).round();
                let dy = (y - yo) - ly * ((y - yo) / ly).round();
                dx * dx + dy * dy >= (1.0 + 1e-6) * (radius + ro).powi(2)
            });
            if free {
                grains.push((x, y, radius));
                break;
            }
        }
    }
    let mut csv = String::from("x,y,z,vx,vy,vz,radius\n");
    for (x, y, r) in &grains {
        csv.push_str(&format!("{x:?},{y:?},{r:?},0,0,0,{r:?}\n"));
    }
    let dir = TempDir::new("edgran-audit-mixture");
    std::fs::write(dir.0.join("mixture.csv"), csv).expect("init file");
    let text = format!(
        r#"
[cell]
gap = 1.5e-3
size = [{lx:?}, {ly:?}]

[field]
amplitude = 6.17e5
frequency = 0.0

[grains]
radius = {small:?}
density = 8960.0
init = "file"
file = "mixture.csv"

[contact]
plate_restitution = 0.9
plate_roughness = 0.1
grain_restitution = 1.0
settle_speed = 1e-3

[run]
duration = 100.0
seed = 106
"#
    );
    let scene = scene::from_toml_str(&text, "mixture.toml", &dir.0, &[]).expect("mixture scene");
    let sim = audited("mixture (radius ratio 5, DC)", &scene);
    let radii: Vec<f64> = sim.grains().iter().map(|g| g.radius).collect();
    assert_eq!(radii.iter().filter(|&&r| r == big).count(), 40);
    assert_eq!(radii.iter().filter(|&&r| r == small).count(), 800);
    assert_eq!(count(&sim, EventKind::Liftoff), 840);
    assert!(count(&sim, EventKind::Top) > 0);
    assert!(count(&sim, EventKind::Collision) > 0);
}

/// No field: a gas dropped between the plates bounces, collides and settles
/// (on the plate and on settled grains).
#[test]
fn c_gravity_only_gas_between_plates() {
    let sim = audited("audit_gravity_gas.toml", &load("audit_gravity_gas.toml"));
    assert!(count(&sim, EventKind::Settle) > 0);
    assert!(count(&sim, EventKind::Collision) > 0);
}

/// Dense inelastic hard spheres (packing fraction 0.45, e = 0.98, TC model)
/// cooling in a periodic box.
#[test]
fn d_dense_inelastic_periodic() {
    let scene = load("audit_dense_inelastic.toml");
    let sim = audited("audit_dense_inelastic.toml", &scene);
    assert_eq!(count(&sim, EventKind::Collision), EVENTS);
}

/// Dense elastic hard spheres (packing fraction 0.45) from an FCC lattice;
/// the kinetic energy is conserved to round-off as well.
#[test]
fn e_dense_elastic_periodic() {
    let scene = load("audit_dense_elastic.toml");
    let ke0 = Simulation::new(&scene)
        .expect("simulation")
        .kinetic_energy(0.0);
    let sim = audited("audit_dense_elastic.toml", &scene);
    let ke = sim.kinetic_energy(sim.time());
    assert_eq!(count(&sim, EventKind::Collision), EVENTS);
    assert!(
        (ke / ke0 - 1.0).abs() < 1e-10,
        "kinetic energy {ke0:e} -> {ke:e} J"
    );
    // The audit covered stale collisions answered by the runner-up of the
    // grain's last scan (no new scan): a good share of the stale pops.
    let c = sim.counters();
    assert!(
        c.runner_ups > c.stale / 2,
        "runner-ups {} of {} stale collisions",
        c.runner_ups,
        c.stale
    );
}
