//! The running bound on the resting grains' screening weights
//! (`numerics.screening_bound`, on by default) only skips work whose
//! outcome it proves: with it and without it (every decision from a fresh
//! sum), a scene with the dipole kernel gives the same event stream, byte
//! for byte, and the same predictions. (What it spares, the fresh sums,
//! is measured by `cargo bench --bench letter`.)

use edgran::engine::{Simulation, Unmonitored};
use edgran::output::EventCsvWriter;
use std::path::Path;

/// The event stream and the prediction count of the condensed bench
/// scene (2740 of 3000 grains resting in clusters; dipole kernel of
/// range 8, threshold scatter, image-force zones) over `duration`.
fn stream(bound: bool, duration: f64) -> (Vec<u8>, u64) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/scenes/letter-condensed.toml");
    let overrides = [
        format!("run.duration={duration}"),
        format!("numerics.screening_bound={bound}"),
    ];
    let scene = edgran::scene::load(&path, &overrides).expect("scene");
    let mut sim = Simulation::new(&scene).expect("builds");
    let mut bytes = Vec::new();
    {
        let mut csv = EventCsvWriter::new(&mut bytes).expect("header");
        sim.run(&mut csv, &mut Unmonitored).expect("runs");
        csv.flush().expect("flushes");
    }
    (bytes, sim.counters().predictions)
}

#[test]
fn the_bound_changes_no_event_and_no_prediction() {
    // Four half-periods of the field: four zeros at which every resting
    // grain draws its threshold, and about 1 000 landings and lift-offs.
    let (with, predicted_with) = stream(true, 0.05);
    let (without, predicted_without) = stream(false, 0.05);
    let rows = with.iter().filter(|&&b| b == b'\n').count();
    assert!(rows > 1000, "only {rows} rows");
    assert!(with == without, "the streams differ");
    // The same grains are predicted: the bound decides only what the
    // fresh sum would have decided.
    assert_eq!(predicted_with, predicted_without);
}
