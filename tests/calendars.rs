//! The indexed-heap calendar (`numerics.calendar = "heap"`), the tournament
//! tree (`"tournament"`), the calendar
//! queue (`"calendar-queue"`) and the reference calendar (`"reference"`,
//! the `priority-queue` crate) order grains alike (ties broken by the
//! smaller grain index), so a run must give exactly the same event sequence
//! with each: every record equal field by field, floats bit for bit, and
//! the same bookkeeping counters.
//!
//! Property test over random small scenes: 2 to 60 grains, a periodic box or
//! plates, no field, an AC or a DC field, random restitutions, roughness,
//! TC model, charge exchange and seeds. Up to 5000 events per case: the
//! calendar queue leaves its start as a plain heap after its first
//! measurement window (1024 pops) and runs on buckets from then on.

use edgran::engine::{Counters, Simulation};
use edgran::error::Result;
use edgran::model::events::{EventHandler, EventRecord};
use edgran::scene;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use std::f64::consts::PI;
use std::path::Path;

mod common;

/// Physical events a case runs for (at most).
const MAX_EVENTS: u64 = 5000;

/// The field of a scene.
#[derive(Debug, Clone, Copy)]
enum Drive {
    Off,
    /// `E0 / E1` and frequency, Hz.
    Ac(f64, f64),
    /// `E0 / E1`.
    Dc(f64),
}

/// A random small scene.
#[derive(Debug, Clone)]
struct Case {
    n: usize,
    periodic: bool,
    drive: Drive,
    radius: f64,
    /// Packing fraction (periodic) or plate coverage (plates, `init = "rest"`).
    fill: f64,
    /// Between plates: start as a gas (else at rest on the bottom plate).
    gas: bool,
    grain_restitution: f64,
    plate_restitution: f64,
    roughness: f64,
    tc: f64,
    conductor: bool,
    seed: u64,
}

/// Copper.
const DENSITY: f64 = 8960.0;
/// Gap between the plates, m.
const GAP: f64 = 1.5e-3;

impl Case {
    /// Without a field, grains at rest never move: they start as a gas.
    fn starts_as_gas(&self) -> bool {
        self.periodic || self.gas || matches!(self.drive, Drive::Off)
    }

    /// Scene text with the given calendar.
    fn toml(&self, calendar: &str) -> String {
        let a = self.radius;
        let (walls, gap, side, gravity) = if self.periodic {
            // eta = n (4/3) pi a^3 / L^3 in a cube.
            let l = (self.n as f64 * 4.0 / 3.0 * PI * a.powi(3) / self.fill).cbrt();
            ("periodic", l, l, 0.0)
        } else {
            // Coverage n pi a^2 / L^2 of the bottom plate.
            let l = (self.n as f64 * PI * a * a / self.fill).sqrt().max(4.0 * a);
            ("plates", GAP, l, 9.81)
        };
        let e1 = common::e1_of(DENSITY, a, 9.81);
        let (amplitude, frequency) = match self.drive {
            Drive::Off => (0.0, 0.0),
            Drive::Ac(k, f) => (k * e1, f),
            Drive::Dc(k) => (k * e1, 0.0),
        };
        let init = if self.starts_as_gas() { "gas" } else { "rest" };
        let speed = if self.periodic { 1.0 } else { 0.3 };
        let duration = if self.periodic { 1e-2 } else { 1.0 };
        format!(
            r#"
[cell]
gap = {gap:?}
size = [{side:?}, {side:?}]
walls = "{walls}"

[field]
amplitude = {amplitude:?}
frequency = {frequency:?}
phase = 0.3

[physics]
gravity = {gravity:?}

[grains]
count = {n}
radius = {a:?}
density = {DENSITY:?}
init = "{init}"
speed = {speed:?}

[contact]
plate_restitution = {ew:?}
plate_roughness = {r:?}
grain_restitution = {eg:?}
settle_speed = 1e-3
tc = {tc:?}
charge_exchange = "{exchange}"

[run]
duration = {duration:?}
seed = {seed}

[numerics]
calendar = "{calendar}"
"#,
            n = self.n,
            ew = self.plate_restitution,
            r = self.roughness,
            eg = self.grain_restitution,
            tc = self.tc,
            exchange = if self.conductor { "conductor" } else { "none" },
            seed = self.seed,
        )
    }
}

fn drive() -> impl Strategy<Value = Drive> {
    prop_oneof![
        Just(Drive::Off),
        (0.8..3.0f64, 10.0..100.0f64).prop_map(|(k, f)| Drive::Ac(k, f)),
        (1.05..3.0f64).prop_map(Drive::Dc),
    ]
}

prop_compose! {
    fn case()(
        n in 2usize..=60,
        periodic in prop::bool::weighted(0.3),
        drive in drive(),
        radius in 15e-6..60e-6f64,
        fill in 0.02..0.3f64,
        gas in any::<bool>(),
        grain_restitution in prop_oneof![Just(1.0), 0.5..1.0f64],
        plate_restitution in prop_oneof![Just(1.0), 0.5..1.0f64],
        roughness in prop_oneof![Just(0.0), 0.05..0.3f64],
        tc in prop_oneof![Just(0.0), 1e-7..1e-5f64],
        conductor in any::<bool>(),
        seed in 0..=i64::MAX as u64,
    ) -> Case {
        Case {
            n, periodic, drive, radius, fill, gas, grain_restitution,
            plate_restitution, roughness, tc, conductor, seed,
        }
    }
}

/// Every record, as bits.
#[derive(Default)]
struct Recorder(Vec<[u64; 16]>);

impl EventHandler for Recorder {
    fn on_event(&mut self, e: &EventRecord) -> Result<()> {
        self.0.push(common::record_bits(e));
        Ok(())
    }
}

/// What a run produced: the records, the counters, the final time (bits),
/// and the error message if it failed.
type Outcome = (Vec<[u64; 16]>, Counters, u64, Option<String>);

/// Runs a case with one calendar for at most `MAX_EVENTS` physical events.
fn run(case: &Case, calendar: &str) -> Outcome {
    let text = case.toml(calendar);
    let scene = scene::from_toml_str(&text, "case.toml", Path::new("."), &[])
        .unwrap_or_else(|e| panic!("{e}\n{text}"));
    let mut sim = Simulation::new(&scene).unwrap_or_else(|e| panic!("{e}\n{text}"));
    let mut rec = Recorder::default();
    let mut error = None;
    while sim.counters().physical_events() < MAX_EVENTS {
        match sim.step(&mut rec) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => {
                error = Some(e.to_string());
                break;
            }
        }
    }
    (rec.0, *sim.counters(), sim.time().to_bits(), error)
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 80,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(20250701),
        ..ProptestConfig::default()
    })]

    #[test]
    fn every_calendar_gives_the_reference_events(case in case()) {
        let reference = run(&case, "reference");
        println!(
            "n = {:2}, {}, {:?}: {} records, {:?}, error {:?}",
            case.n,
            match (case.periodic, case.starts_as_gas()) {
                (true, _) => "periodic",
                (false, true) => "plates, gas",
                (false, false) => "plates, rest",
            },
            case.drive,
            reference.0.len(),
            reference.1.events,
            reference.3
        );
        for calendar in ["heap", "calendar-queue", "tournament"] {
            let other = run(&case, calendar);
            let first = other.0.iter().zip(&reference.0).position(|(a, b)| a != b);
            prop_assert!(
                first.is_none(),
                "{calendar}: record {} differs:\n{calendar} {:?}\nreference {:?}\n{}",
                first.unwrap_or(0),
                other.0.get(first.unwrap_or(0)),
                reference.0.get(first.unwrap_or(0)),
                case.toml(calendar)
            );
            let toml = case.toml(calendar);
            prop_assert_eq!(other.0.len(), reference.0.len(), "record counts\n{}", toml);
            prop_assert_eq!(other.1, reference.1, "counters\n{}", toml);
            prop_assert_eq!(other.2, reference.2, "final time\n{}", toml);
            prop_assert_eq!(&other.3, &reference.3, "errors\n{}", toml);
        }
    }
}
