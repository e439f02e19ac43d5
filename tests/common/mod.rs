//! Helpers shared by the test crates: running the `edgran` binary
//! (scratch folders, output, exit codes; `tests/cli.rs`, `tests/sweep.rs`)
//! and the screening tests' constants, E1, an event collector and audited
//! runs and init files (`tests/screening.rs`, `tests/model_extensions.rs`,
//! `tests/round_off_contacts.rs`), and the determinism check that every
//! test of "same scene and seed, same output" goes through.
#![allow(dead_code)] // each test crate uses its own subset

use edgran::error::Result;
use edgran::model::events::{EventHandler, EventRecord};
use std::path::PathBuf;
use std::process::{Command, Output};

/// A fresh folder per use, removed when dropped.
pub struct Scratch(PathBuf);

impl Scratch {
    /// An empty folder named after the test crate, `test`, the process and
    /// a counter (so one name can be used by several tests at once).
    pub fn new(test: &str) -> Self {
        static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let dir = std::env::temp_dir().join(format!(
            "edgran-{}-{test}-{}-{}",
            env!("CARGO_CRATE_NAME"),
            std::process::id(),
            NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("scratch folder");
        Scratch(dir)
    }

    /// The folder.
    pub fn dir(&self) -> &std::path::Path {
        &self.0
    }

    /// `name` inside the folder.
    pub fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Runs `edgran` with `args`.
pub fn edgran<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_edgran"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// The standard error of a finished run, as text.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Asserts success and returns stdout.
pub fn ok(out: Output) -> Vec<u8> {
    assert!(
        out.status.success(),
        "exit {:?}, stderr:\n{}",
        out.status.code(),
        stderr(&out)
    );
    out.stdout
}

/// Asserts exit code 1 with a one-line `error: ...` naming every `needle`.
pub fn fails_with(out: Output, needles: &[&str]) {
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "stderr:\n{err}");
    assert!(err.starts_with("error: "), "stderr:\n{err}");
    for needle in needles {
        assert!(err.contains(needle), "`{needle}` not in stderr:\n{err}");
    }
}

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

/// The lift-off field of an isolated grain of density `rho` and radius `a`
/// under gravity `g` (docs/model.md, "Lift-off"): `kF a^2 E1^2 = m g`, i.e.
/// `E1 = sqrt(rho g a / (3 eps0 (zeta3 + 1/6)))`.
pub fn e1_of(rho: f64, a: f64, g: f64) -> f64 {
    (rho * g * a / (3.0 * EPS0 * (ZETA3 + 1.0 / 6.0))).sqrt()
}

/// E1 of the 35 um copper grains (`RHO`, `A`, `G`): 2.0569 kV/cm.
pub fn e1() -> f64 {
    e1_of(RHO, A, G)
}

/// Hongqin Liu's correction of Carnahan-Starling (SklogWiki, "Liu hard
/// sphere equation of state": almost two orders of magnitude more accurate),
/// `Z = (1 + eta + eta^2 - 8/13 eta^3 - eta^4 + eta^5 / 2) / (1 - eta)^3`.
/// Up to eta = 0.4 it agrees with Kolafa's equation of state,
/// `(1 + eta + eta^2 - 2/3 (eta^3 + eta^4)) / (1 - eta)^3`, to 1e-4.
pub fn liu(eta: f64) -> f64 {
    let num = 1.0 + eta + eta.powi(2) - 8.0 / 13.0 * eta.powi(3) - eta.powi(4) + 0.5 * eta.powi(5);
    num / (1.0 - eta).powi(3)
}

/// Same scene and seed, the same output: `run(k)` for the repetitions
/// `k = 0` and `k = 1` (which may differ in what must not matter, such as
/// a file name or a thread count) must give equal outputs. Returns the
/// first.
pub fn assert_repeatable<T: PartialEq>(what: &str, mut run: impl FnMut(usize) -> T) -> T {
    let first = run(0);
    let second = run(1);
    assert!(first == second, "{what}: two runs that must agree differ");
    first
}

/// [`assert_repeatable`] for event streams, compared record by record with
/// every field to the bit ([`record_bits`]). Returns the first stream.
pub fn assert_repeatable_events(
    what: &str,
    mut run: impl FnMut(usize) -> Vec<EventRecord>,
) -> Vec<EventRecord> {
    let mut first = Vec::new();
    assert_repeatable(what, |k| {
        let events = run(k);
        let bits: Vec<[u64; 16]> = events.iter().map(record_bits).collect();
        if k == 0 {
            first = events;
        }
        bits
    });
    first
}

/// The fields of a record, floats as their bit patterns.
pub fn record_bits(e: &EventRecord) -> [u64; 16] {
    [
        e.time.to_bits(),
        e.kind.index() as u64,
        e.grain as u64,
        e.partner.map_or(u64::MAX, |j| j as u64),
        e.position.x.to_bits(),
        e.position.y.to_bits(),
        e.position.z.to_bits(),
        e.velocity.x.to_bits(),
        e.velocity.y.to_bits(),
        e.velocity.z.to_bits(),
        e.charge.to_bits(),
        e.normal_speed.to_bits(),
        e.impulse.to_bits(),
        e.charge_delivered.to_bits(),
        e.mass.to_bits(),
        e.contact_distance.to_bits(),
    ]
}

/// Runs `edgran` with `args` followed by `--events PATH`, asserts success
/// and returns the bytes of the event stream.
pub fn events_file<S: AsRef<std::ffi::OsStr>>(args: &[S], path: &std::path::Path) -> Vec<u8> {
    let mut all: Vec<&std::ffi::OsStr> = args.iter().map(|a| a.as_ref()).collect();
    all.push("--events".as_ref());
    all.push(path.as_os_str());
    ok(edgran(&all));
    std::fs::read(path).expect("the event stream is written")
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
        .find(|e| e.kind == edgran::model::events::EventKind::Liftoff && e.grain == grain)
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

/// A grain of an init file: position, velocity, density, radius.
#[derive(Clone, Copy)]
pub struct Row {
    pub r: [f64; 3],
    pub v: [f64; 3],
    pub rho: f64,
    pub radius: f64,
}

/// A grain of radius `radius` resting on the bottom plate.
pub fn resting_sized(x: f64, y: f64, rho: f64, radius: f64) -> Row {
    Row {
        r: [x, y, radius],
        v: [0.0; 3],
        rho,
        radius,
    }
}

/// The init file (CSV, columns x, y, z, vx, vy, vz, density, radius) of
/// the grains `rows`.
pub fn grains_csv(rows: &[Row]) -> String {
    let mut csv = String::from("x,y,z,vx,vy,vz,density,radius\n");
    for row in rows {
        let [x, y, z] = row.r;
        let [vx, vy, vz] = row.v;
        csv.push_str(&format!(
            "{x:?},{y:?},{z:?},{vx:?},{vy:?},{vz:?},{:?},{:?}\n",
            row.rho, row.radius
        ));
    }
    csv
}

/// The two event streams agree to the bit.
pub fn assert_same_events(a: &[EventRecord], b: &[EventRecord]) {
    assert_eq!(a.len(), b.len());
    for (a, b) in a.iter().zip(b) {
        assert_eq!(a.kind, b.kind);
        assert_eq!(a.grain, b.grain);
        assert_eq!(a.time.to_bits(), b.time.to_bits());
        assert_eq!(a.position, b.position);
        assert_eq!(a.velocity, b.velocity);
        assert_eq!(a.charge.to_bits(), b.charge.to_bits());
    }
}

/// The first `t >= now` with `|E(t)| >= e_th` for an AC field: `|sin theta|
/// >= s = e_th / E0` holds on `theta mod pi` in `[asin s, pi - asin s]`, so
/// from a phase below that window wait for `asin s`, from one above it for
/// `pi + asin s`.
pub fn next_liftoff(now: f64, e0: f64, f: f64, phi: f64, e_th: f64) -> f64 {
    let w = 2.0 * std::f64::consts::PI * f;
    let theta = w * now + phi;
    let s = e_th / e0;
    if theta.sin().abs() >= s {
        return now;
    }
    let rise = s.asin();
    let theta = theta.rem_euclid(std::f64::consts::PI);
    let target = if theta < rise {
        rise
    } else {
        std::f64::consts::PI + rise
    };
    now + (target - theta) / w
}
