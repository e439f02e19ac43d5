//! The single-grain bench scene run once without output, for instruction
//! counts: `valgrind --tool=callgrind target/release/examples/profile_single_grain`.
//! Prints the number of plate events.

use edgran::engine::{Simulation, Unmonitored};
use edgran::model::events::NoOutput;
use std::path::Path;

fn main() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/letter-single-grain.toml");
    let duration = std::env::args().nth(1).unwrap_or_else(|| "200.0".into());
    let scene = edgran::scene::load(&path, &[format!("run.duration={duration}")])
        .expect("shipped scene loads");
    let mut sim = Simulation::new(&scene).expect("scene builds");
    sim.run(&mut NoOutput, &mut Unmonitored).expect("run");
    println!("{}", sim.counters().physical_events());
}
