//! Helpers shared by the screening tests (`tests/screening.rs`,
//! `tests/model_extensions.rs`): copper-grain constants, the first
//! threshold E1, an event collector and a scratch folder.
#![allow(dead_code)] // each test crate uses its own subset

use edgran::error::Result;
use edgran::events::{EventHandler, EventRecord};
use std::path::PathBuf;

/// eps0, F/m.
pub const EPS0: f64 = 8.8541878128e-12;
/// zeta(3).
pub const ZETA3: f64 = 1.2020569031595942;
/// Radius of a 35 um copper grain, m.
pub const A: f64 = 17.5e-6;
/// Density of copper, kg/m^3.
pub const RHO: f64 = 8960.0;
/// Gravity, m/s^2.
pub const G: f64 = 9.81;
/// Heavy grains never lift in these tests: E1 grows as sqrt(rho).
pub const HEAVY: f64 = 1e7;

/// E1 = sqrt(rho g a / (3 eps0 (zeta3 + 1/6))) for copper grains.
pub fn e1() -> f64 {
    (RHO * G * A / (3.0 * EPS0 * (ZETA3 + 1.0 / 6.0))).sqrt()
}

/// Collects every event of a run.
#[derive(Default)]
pub struct Events(pub Vec<EventRecord>);

impl EventHandler for Events {
    fn on_event(&mut self, e: &EventRecord) -> Result<()> {
        self.0.push(*e);
        Ok(())
    }
}

/// A fresh scratch folder for the test `name` of the suite `suite`.
pub fn folder(suite: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("edgran-{suite}-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The time of the first lift-off of `grain` in `events`.
pub fn first_liftoff(events: &[EventRecord], grain: usize) -> f64 {
    events
        .iter()
        .find(|e| e.kind == edgran::events::EventKind::Liftoff && e.grain == grain)
        .unwrap_or_else(|| panic!("grain {grain} lifts"))
        .time
}

/// Asserts an event time equals `want` to 1e-12 relative.
pub fn assert_time(t: f64, want: f64) {
    assert!((t - want).abs() <= 1e-12 * want, "{t} vs {want}");
}

/// Loads the scene `text` (relative paths from `dir`), runs it with the
/// audit on and returns every event.
pub fn run_audited(text: &str, name: &str, dir: &std::path::Path) -> Vec<EventRecord> {
    let scene = edgran::scene::from_toml_str(text, name, dir, &[]).unwrap();
    let mut sim = edgran::engine::Simulation::new(&scene).unwrap();
    sim.set_audit(true);
    let mut events = Events::default();
    sim.run(&mut events, &mut edgran::engine::Unmonitored)
        .unwrap();
    events.0
}
