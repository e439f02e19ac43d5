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
//! The crate is split by what things are (`ARCHITECTURE.md` draws the
//! data flow and who may call whom):
//!
//! - [`model`]: the physics (field and schedule, constants, charging and
//!   screening, flights, the model options, the parameters, event kinds);
//! - [`engine`]: the exact event loop, its state, the rules that apply the
//!   physics at each event, predictions, calendars and spatial structures;
//! - [`numerics`]: certified roots, fast `sin`/`cos`, SIMD lanes,
//!   double-double numbers;
//! - [`scene`]: scene files, overrides, validation, placement, init files;
//! - [`output`]: event streams, summaries, series, states, pictures, plots;
//! - [`analysis`]: clusters, coarsening fits, the accuracy report;
//! - [`experiments`]: sweeps, hysteresis loops and the phase diagram, the
//!   benchmark systems;
//! - [`reference`](mod@reference): the integrators the engine is checked against;
//! - [`platform`]: the huge-page allocator, software prefetch;
//! - [`cli`]: the command line.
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
pub mod cli;
pub mod engine;
pub mod error;
pub mod experiments;
pub mod model;
pub mod numerics;
pub mod output;
pub mod platform;
pub mod reference;
pub mod scene;

/// Large tables on huge pages (`huge_pages`): the allocator of every
/// program built on this crate.
#[global_allocator]
static ALLOCATOR: platform::huge_pages::HugePageAllocator = platform::huge_pages::HugePageAllocator;
