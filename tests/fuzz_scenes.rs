//! Random scenes within the documented ranges of docs/scene.md, edge
//! values included, each run briefly under the audit: a scene is either
//! refused before the run with a `key: reason` error, or it runs without a
//! panic, a NaN or infinite value in a record, an audit violation or a
//! stall, until its end or a budget of calendar entries. The one error a
//! valid scene may meet during a run is a grain heated so fast that the
//! clock no longer resolves it (plates that return all energy while the
//! field feeds it): its runaway speed, or an overlap of round-off size
//! that the audit sees first. (A longer soak across scenes is
//! `scripts/soak.sh`, outside the suite; docs/robustness.md.)

mod common;
use edgran::engine::Simulation;
use edgran::error::{Error, Result};
use edgran::model::events::{EventHandler, EventRecord};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// `E1` of the copper grains, V/m.
const E1: f64 = 2.0569e5;

/// Calendar entries a case may take.
const BUDGET: u64 = 100_000;

/// A scene's keys, drawn.
#[derive(Debug, Clone)]
struct Case {
    count: usize,
    size: f64,
    gap: f64,
    radius: f64,
    density: f64,
    amplitude: f64,
    frequency: f64,
    gravity: f64,
    plate_e: f64,
    grain_e: f64,
    settle: f64,
    roughness: f64,
    tangential: f64,
    tc: f64,
    conductor: bool,
    screening: Option<(bool, f64)>,
    image_force: bool,
    dislodge: bool,
    gas: Option<f64>,
    floor: f64,
    seed: u64,
    viscosity: f64,
}

fn case() -> impl Strategy<Value = Case> {
    (
        (
            prop_oneof![Just(1usize), Just(2), 3usize..150],
            prop_oneof![Just(1.5e-3), Just(4e-3), 1.5e-3..4e-3],
            prop_oneof![Just(1.5e-3), Just(4e-4), Just(1.2e-4)],
            prop_oneof![Just(17.5e-6), Just(5e-6), Just(40e-6)],
            prop_oneof![Just(8960.0), Just(2500.0)],
            prop_oneof![Just(0.0), Just(E1), 0.9 * E1..3.0 * E1],
            prop_oneof![Just(0.0), Just(10.0), Just(40.0), Just(1000.0), 1.0..200.0],
            prop_oneof![4 => Just(9.81), 1 => Just(0.0)],
        ),
        (
            prop_oneof![Just(0.0), Just(0.5), Just(0.9), Just(1.0)],
            prop_oneof![Just(0.0), Just(0.5), Just(0.8), Just(1.0)],
            prop_oneof![Just(1e-3), Just(5e-3), Just(0.0)],
            prop_oneof![Just(0.0), Just(0.1), Just(0.3)],
            prop_oneof![Just(1.0), Just(0.5), Just(0.0)],
            prop_oneof![Just(0.0), Just(1e-6), Just(1e-5)],
            any::<bool>(),
            prop_oneof![
                Just(None),
                Just(Some((false, 0.0))),
                Just(Some((true, 0.0))),
                Just(Some((false, 0.05)))
            ],
        ),
        (
            prop_oneof![4 => Just(false), 1 => Just(true)],
            prop_oneof![4 => Just(false), 1 => Just(true)],
            prop_oneof![Just(None), Just(Some(0.0)), Just(Some(0.05))],
            prop_oneof![4 => Just(0.0), 1 => Just(5e-3)],
            0u64..1000,
            // Vacuum, air, and a gas a hundred times more viscous.
            prop_oneof![4 => Just(0.0), 1 => Just(1.81e-5), 1 => Just(1.81e-3)],
        ),
    )
        .prop_map(|(a, b, c)| Case {
            count: a.0,
            size: a.1,
            gap: a.2,
            radius: a.3,
            density: a.4,
            amplitude: a.5,
            frequency: a.6,
            gravity: a.7,
            plate_e: b.0,
            grain_e: b.1,
            // A settle speed is required below full plate restitution.
            settle: if b.0 < 1.0 && b.2 == 0.0 { 1e-3 } else { b.2 },
            roughness: b.3,
            tangential: b.4,
            tc: b.5,
            conductor: b.6,
            screening: b.7,
            image_force: c.0,
            dislodge: c.1,
            gas: c.2,
            floor: c.3,
            seed: c.4,
            viscosity: c.5,
        })
}

impl Case {
    fn toml(&self) -> String {
        let mut s = format!(
            "[cell]\ngap = {:?}\nsize = [{:?}, {:?}]\n[field]\namplitude = {:?}\nfrequency = {:?}\n\
             [physics]\ngravity = {:?}\n[grains]\ncount = {}\nradius = {:?}\ndensity = {:?}\n",
            self.gap,
            self.size,
            self.size,
            self.amplitude,
            self.frequency,
            self.gravity,
            self.count,
            self.radius,
            self.density
        );
        match self.gas {
            None => s.push_str("init = \"rest\"\n"),
            Some(speed) => s.push_str(&format!("init = \"gas\"\nspeed = {speed:?}\n")),
        }
        s.push_str(&format!(
            "[contact]\nplate_restitution = {:?}\ngrain_restitution = {:?}\nsettle_speed = {:?}\n\
             plate_roughness = {:?}\nplate_tangential_restitution = {:?}\ntc = {:?}\n\
             charge_exchange = \"{}\"\nmin_separation_speed = {:?}\n",
            self.plate_e,
            self.grain_e,
            self.settle,
            self.roughness,
            self.tangential,
            self.tc,
            if self.conductor { "conductor" } else { "none" },
            self.floor
        ));
        if self.dislodge {
            s.push_str("dislodge = true\n");
        }
        if let Some((dipole, scatter)) = self.screening {
            s.push_str(&format!(
                "[screening]\nenabled = true\nkernel = \"{}\"\nthreshold_scatter = {scatter:?}\n",
                if dipole { "dipole" } else { "step" }
            ));
        }
        if self.image_force {
            s.push_str("[image_force]\nenabled = true\n");
        }
        if self.viscosity > 0.0 {
            s.push_str(&format!("[medium]\nviscosity = {:?}\n", self.viscosity));
        }
        s.push_str(&format!(
            "[run]\nduration = 0.2\nseed = {}\nsnapshots = []\n",
            self.seed
        ));
        s
    }
}

/// Fails at the first record with a value that is not finite.
struct FiniteRecords;

impl EventHandler for FiniteRecords {
    fn on_event(&mut self, e: &EventRecord) -> Result<()> {
        let values = [
            e.time,
            e.position.x,
            e.position.y,
            e.position.z,
            e.velocity.x,
            e.velocity.y,
            e.velocity.z,
            e.charge,
            e.normal_speed,
        ];
        if values.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(Error::Output(format!("non-finite record {e:?}")))
        }
    }
}

/// Runs `case` under the audit for at most [`BUDGET`] calendar entries:
/// the scene's refusal, or the run's error, if any.
fn run(case: &Case) -> std::result::Result<Option<String>, String> {
    let text = case.toml();
    let dir = std::env::temp_dir();
    let scene = match edgran::scene::from_toml_str(&text, "fuzz", &dir, &[]) {
        Ok(scene) => scene,
        Err(Error::Scene(message)) => return Err(message),
        Err(other) => panic!("not a scene error: {other}\n{text}"),
    };
    let mut sim = match Simulation::new(&scene) {
        Ok(sim) => sim,
        Err(Error::Scene(message)) => return Err(message),
        Err(other) => panic!("setup failed: {other}\n{text}"),
    };
    sim.set_audit(true);
    let mut records = FiniteRecords;
    for _ in 0..BUDGET {
        match sim.step(&mut records) {
            Ok(true) => {}
            Ok(false) => return Ok(None),
            Err(e) => return Ok(Some(e.to_string())),
        }
    }
    Ok(None)
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 256,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(20261222),
        ..ProptestConfig::default()
    })]

    #[test]
    fn random_scenes_are_refused_up_front_or_run_clean(case in case()) {
        let outcome = run(&case);
        println!("{outcome:?}");
        match outcome {
            Err(message) => {
                // Refused with the key named: `section.key...: reason`.
                let key = message.split(": ").find(|part| part.contains('.') && !part.contains(' '));
                prop_assert!(key.is_some(), "refusal without a key: {}\n{}", message, case.toml());
            }
            Ok(None) => {}
            Ok(Some(error)) => {
                // A runaway grain, or (under the audit, below the runaway
                // bound) an overlap of round-off size from the clock.
                let clock = error.contains("round-off of the clock") && error.contains("grain ");
                let round_off = error.contains("overlap (distance 0.99999999");
                prop_assert!(clock || round_off, "{}\n{}", error, case.toml());
                // Only where the plates or the grains do not dissipate.
                prop_assert!(case.plate_e == 1.0 || case.grain_e == 1.0, "{}\n{}", error, case.toml());
            }
        }
    }
}
