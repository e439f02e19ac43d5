//! The lone grain's loop (`src/engine/lone.rs`) against the general event
//! loop. `Simulation::run` takes the plate contacts of a grain alone
//! between the plates back to back, without the calendar; `Simulation::step`
//! takes one calendar entry at a time through the general path. The loop
//! must change nothing but the speed: the same records, bit for bit, and
//! the same counters, whatever leaves it (settles, lift-offs, field
//! changes, rough plates, the end of the run).

use edgran::engine::{Counters, Simulation, Unmonitored};
use edgran::model::events::{EventKind, NoOutput};
use edgran::scene::{self, Scene};
use std::path::Path;

mod common;
use common::{Events, Scratch};

fn shipped(name: &str, overrides: &[&str]) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data/scenes")
        .join(name);
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    scene::load(&path, &overrides).expect("shipped scene loads")
}

/// The records and counters of `scene` run by `run` and by `step`.
fn both_ways(scene: &Scene) -> ((Events, Counters), (Events, Counters)) {
    let mut fast = Simulation::new(scene).expect("scene builds");
    let mut fast_events = Events::default();
    fast.run(&mut fast_events, &mut Unmonitored).expect("run");
    let mut general = Simulation::new(scene).expect("scene builds");
    let mut general_events = Events::default();
    while general.step(&mut general_events).expect("step") {}
    (
        (fast_events, *fast.counters()),
        (general_events, *general.counters()),
    )
}

/// Same records and counters both ways; returns how many events of each
/// kind there were, so that each test can check that its scene exercises
/// what it is meant to.
fn assert_same(scene: &Scene) -> [u64; 5] {
    let ((fast, fast_counters), (general, general_counters)) = both_ways(scene);
    assert_eq!(fast.0.len(), general.0.len(), "number of records");
    for (k, (a, b)) in fast.0.iter().zip(&general.0).enumerate() {
        assert_eq!(a, b, "record {k}");
    }
    assert_eq!(fast_counters, general_counters);
    // Without records the loop runs as well, and counts the same.
    let mut silent = Simulation::new(scene).expect("scene builds");
    silent.run(&mut NoOutput, &mut Unmonitored).expect("run");
    assert_eq!(*silent.counters(), general_counters);
    general_counters.events
}

fn count(kinds: &[u64; 5], kind: EventKind) -> u64 {
    kinds[kind.index()]
}

#[test]
fn letter_cell_shuttle_is_the_same_both_ways() {
    let kinds = assert_same(&shipped("letter-single-grain.toml", &["run.duration=3.0"]));
    assert!(count(&kinds, EventKind::Top) > 300 && count(&kinds, EventKind::Bottom) > 300);
}

#[test]
fn rough_plates_draw_the_same_kicks_both_ways() {
    let kinds = assert_same(&shipped(
        "letter-single-grain.toml",
        &["run.duration=1.0", "contact.plate_roughness=0.3"],
    ));
    assert!(count(&kinds, EventKind::Top) > 100);
}

#[test]
fn chatter_settles_and_lifts_off_the_same_both_ways() {
    // Every settle leaves the loop, every lift-off comes from `step`.
    let kinds = assert_same(&shipped("near-threshold-chatter.toml", &[]));
    assert!(count(&kinds, EventKind::Settle) > 10 && count(&kinds, EventKind::Liftoff) > 10);
}

#[test]
fn dc_shuttle_and_drop_are_the_same_both_ways() {
    let kinds = assert_same(&shipped("dc-shuttle.toml", &[]));
    assert!(count(&kinds, EventKind::Top) > 100);
    let kinds = assert_same(&shipped("drop.toml", &[]));
    assert!(count(&kinds, EventKind::Settle) == 1 && count(&kinds, EventKind::Bottom) > 10);
}

#[test]
fn field_changes_interrupt_the_loop_the_same_both_ways() {
    // The letter's cell with its field stepped up, then its frequency
    // changed, twice while the grain flies.
    let scratch = Scratch::new("lone-grain-schedule");
    let path = scratch.path("schedule.toml");
    let letter = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/letter-single-grain.toml");
    let mut text = std::fs::read_to_string(letter).expect("shipped scene");
    text.push_str(
        "
[[field.schedule]]
start = 0.3
amplitude = 4.0e5

[[field.schedule]]
start = 0.6
amplitude = 3.5e5
frequency = 55.0
",
    );
    std::fs::write(&path, text).expect("scene written");
    let scene = scene::load(&path, &["run.duration=1.0".to_string()]).expect("scene loads");
    let kinds = assert_same(&scene);
    assert!(count(&kinds, EventKind::Top) > 100);
}
