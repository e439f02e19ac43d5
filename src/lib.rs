//! edgran: an exact, event-driven simulator of electrostatically driven
//! granular media (Aranson et al., PRL 84, 3306, 2000), following the model
//! of `docs/model.md`.
//!
//! Conducting grains between capacitor plates driven by `E0 sin(2 pi f t)`
//! charge at the plates, lift off, fly on analytic trajectories, deliver
//! their charge to the other plate, collide, and rest in screened clusters.
//! There is no time step: every event is the earliest root of an analytic
//! function, found by a search that cannot skip a root.
//!
//! The crate is split by stage:
//!
//! - physics: [`constants`], [`field`], [`schedule`], [`charge`], [`trajectory`],
//!   [`fastmath`], [`image_zones`];
//! - geometry and numerics: [`roots`], [`predict`], [`lanes`], [`cells`], [`neighbor_list`],
//!   [`neighbors`];
//! - the event loop: [`calendar`], [`grain`], [`params`], [`engine`],
//!   [`prefetch`];
//!   its benchmark systems and cost report: [`perf`];
//! - input and output: [`scene`], [`events`], [`output`], [`analysis`],
//!   [`cli`];
//! - experiments built on runs: [`sweep`] (parameter grids, shards),
//!   [`hysteresis`] (loops and the phase diagram);
//! - the comparison integrator: [`timestep`].
//!
//! A run in a few lines:
//!
//! ```no_run
//! use edgran::engine::{Simulation, Unmonitored};
//! use edgran::output::Statistics;
//! let scene = edgran::scene::load("data/scenes/letter-single-grain.toml".as_ref(), &[])?;
//! let mut sim = Simulation::new(&scene)?;
//! let mut stats = Statistics::default();
//! sim.run(&mut stats, &mut Unmonitored)?;
//! # Ok::<(), edgran::error::Error>(())
//! ```
#![warn(missing_docs)]

pub mod analysis;
pub mod calendar;
pub mod cells;
pub mod charge;
pub mod cli;
pub mod cohesion;
pub mod constants;
pub mod engine;
pub mod error;
pub mod events;
pub mod fastmath;
pub mod field;
pub mod grain;
pub mod huge_pages;
pub mod hysteresis;
pub mod image_zones;
pub mod lanes;
pub mod neighbor_list;
pub mod neighbors;
pub mod output;
pub mod params;
pub mod perf;
pub mod predict;
pub mod prefetch;
pub mod reference;
pub mod roots;
pub mod scatter;
pub mod scene;
pub mod schedule;
pub mod sweep;
pub mod timestep;
pub mod trajectory;

/// Large tables on huge pages (`huge_pages`): the allocator of every
/// program built on this crate.
#[global_allocator]
static ALLOCATOR: huge_pages::HugePageAllocator = huge_pages::HugePageAllocator;
