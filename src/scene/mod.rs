//! Scene files: the TOML description of one simulation (docs/scene.md).
//!
//! Owns turning a scene file into validated parameters and the grains at
//! `t = 0`: parsing, `--set` overrides, defaults, validation and the initial
//! grain placement. It turns user input into checked numbers; it runs no
//! physics, and it may not touch the engine or the output (they read a
//! [`Scene`]; nothing here calls them). Every key here is a contract with
//! users' scripts.
//!
//! - [`load`] / [`from_toml_str`]: TOML text, then `--set section.key=value`
//!   overrides in order, then serde (unknown keys rejected with line and
//!   column), then [`Scene::validate`].
//! - [`Scene::initial_grains`]: the grains at `t = 0` for `grains.init` =
//!   `rest`, `gas`, `lattice` (placed with `Xoshiro256PlusPlus` seeded by
//!   `run.seed`, O(N) expected) or `file` (an init CSV).
//!
//! The files, one idea each:
//!
//! - `mod.rs`: the [`Scene`] itself, its sections and the grains it yields;
//! - `config.rs`: the types of the sections (`[cell]`, `[field]`, ...), their
//!   defaults and serde names;
//! - `parse.rs`: a scene file's text to a [`Scene`], errors located by line
//!   and column;
//! - `overrides.rs`: one `--set section.key=value`, checked against the schema;
//! - `validate.rs`: the checks of every value and combination, section by
//!   section;
//! - `resolution.rs`: the resolutions of the clock and of the positions a
//!   scene must leave the engine (field frequency, clearance of the gap,
//!   smallest radius, root tolerance);
//! - `placement.rs`: random (`rest`, `gas`) and lattice placement, species;
//! - `init_file.rs`: the reader of initial-state CSV files;
//! - `grid.rs`: the cell list behind the overlap checks of placement and
//!   init files.

mod config;
mod grid;
mod init_file;
mod overrides;
mod parse;
mod placement;
mod resolution;
mod validate;

pub use config::{
    AnalysisConfig, CellConfig, ChargeExchange, ContactConfig, FieldConfig, GrainsConfig, Init,
    NumericsConfig, PhysicsConfig, RunConfig, ScheduleSegmentConfig, ScreeningConfig,
    ScreeningKernelKind, SpeciesConfig, Walls,
};
pub use parse::{from_toml_str, load};
pub use validate::MAX_ROOT_TOLERANCE;

use crate::error::{Error, Result};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// One simulation, as read from a scene file.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// The capacitor cell.
    pub cell: CellConfig,
    /// The applied field.
    #[serde(default)]
    pub field: FieldConfig,
    /// Gravity.
    #[serde(default)]
    pub physics: PhysicsConfig,
    /// The grains.
    pub grains: GrainsConfig,
    /// Contact laws at plates and between grains.
    #[serde(default)]
    pub contact: ContactConfig,
    /// Screening of the contact charge by resting neighbours.
    #[serde(default)]
    pub screening: ScreeningConfig,
    /// Duration and seed.
    pub run: RunConfig,
    /// Accuracy and algorithm knobs.
    #[serde(default)]
    pub numerics: NumericsConfig,
    /// Cluster analysis of the time series.
    #[serde(default)]
    pub analysis: AnalysisConfig,
    /// Image-force zones near the plates (docs/model-extensions.md).
    #[serde(default)]
    pub image_force: crate::model::image_zones::ImageForceConfig,
    /// The gas between the plates: drag (docs/model.md, "Drag in air").
    #[serde(default)]
    pub medium: crate::model::drag::MediumConfig,
    /// Folder of the scene file: relative paths resolve against it.
    #[serde(skip)]
    pub base_dir: PathBuf,
}

/// The sections of a scene file, in file order (the top-level keys of
/// [`Scene`]).
pub const SECTIONS: [&str; 11] = [
    "cell",
    "field",
    "physics",
    "grains",
    "contact",
    "screening",
    "run",
    "numerics",
    "analysis",
    "image_force",
    "medium",
];

/// One grain at `t = 0`.
#[derive(Debug, Clone, PartialEq)]
pub struct GrainInit {
    /// Centre, m: `x` in `[0, Lx)`, `y` in `[0, Ly)`, `z` in `[a, H - a]`
    /// between plates or `[0, H)` for periodic walls. A grain between plates
    /// with `z == radius` exactly and zero velocity rests on the bottom plate.
    pub position: Vector3<f64>,
    /// Velocity, m/s.
    pub velocity: Vector3<f64>,
    /// Radius `a`, m.
    pub radius: f64,
    /// Material density `rho`, kg/m^3.
    pub density: f64,
    /// Charge, C, from the `q` column of an init file; `None` when the scene
    /// gives none (the engine decides).
    pub charge: Option<f64>,
}

impl Scene {
    /// The reach at which the analysis (time series, snapshot pictures)
    /// connects resting grains into clusters: `analysis.reach` if given,
    /// else the kernel's own: [`crate::model::charge::DIPOLE_CLUSTER_REACH`]
    /// for the dipole kernel, `screening.reach` (the neighbours that screen
    /// each other) for the step kernel.
    pub fn cluster_reach(&self) -> f64 {
        self.analysis.reach.unwrap_or(match self.screening.kernel {
            ScreeningKernelKind::Dipole => crate::model::charge::DIPOLE_CLUSTER_REACH,
            ScreeningKernelKind::Step => self.screening.reach,
        })
    }

    /// The field over the run: `[field]` and its `[[field.schedule]]`.
    pub fn field_schedule(&self) -> crate::model::schedule::FieldSchedule {
        let base = crate::model::field::Field {
            amplitude: self.field.amplitude,
            frequency: self.field.frequency,
            phase: self.field.phase,
        };
        let segments: Vec<_> = self
            .field
            .schedule
            .iter()
            .map(|s| crate::model::schedule::FieldSegment {
                start: s.start,
                amplitude: s.amplitude,
                frequency: s.frequency,
            })
            .collect();
        crate::model::schedule::FieldSchedule::new(base, &segments)
    }

    /// The grains at `t = 0`, placed as `grains.init` says (see the module
    /// docs and docs/scene.md). Validates the scene first. Random placement
    /// uses `Xoshiro256PlusPlus::seed_from_u64(run.seed)`, so a seed gives the
    /// same grains on every machine; it takes O(N) expected time.
    pub fn initial_grains(&self) -> Result<Vec<GrainInit>> {
        self.validate()?;
        self.check_memory(crate::platform::memory::available_bytes())?;
        match self.grains.init {
            Init::Rest => self.place_rest(),
            Init::Gas => self.place_gas(),
            Init::Lattice => self.place_lattice(),
            Init::File => self.read_init_file(),
        }
    }
}

/// Bytes a grain takes at the peak of a run's setup, an upper bound: its
/// placement record and the placement grid (about 100 bytes), the
/// engine's tables (under 300 bytes, `tests/memory.rs`) and room for the
/// calendar and lists to grow.
pub const PEAK_BYTES_PER_GRAIN: u64 = 1024;

impl Scene {
    /// The grains of the scene (`grains.count` and the species) fit in
    /// `available` bytes at [`PEAK_BYTES_PER_GRAIN`] each; an init file's
    /// grains are counted when read.
    pub fn check_memory(&self, available: Option<u64>) -> Result<()> {
        let Some(available) = available else {
            return Ok(());
        };
        let count = self.grains.count.unwrap_or(0) as u64
            + self
                .grains
                .species
                .iter()
                .map(|s| s.count as u64)
                .sum::<u64>();
        let needed = count.saturating_mul(PEAK_BYTES_PER_GRAIN);
        if needed > available {
            return Err(Error::scene(
                "grains.count",
                format!(
                    "{count} grains need about {} GiB ({PEAK_BYTES_PER_GRAIN} bytes each), more \
                     than the {} GiB of memory available",
                    num(needed as f64 / (1u64 << 30) as f64),
                    num(available as f64 / (1u64 << 30) as f64)
                ),
            ));
        }
        Ok(())
    }
}

/// A number for messages: at most 10 significant digits, plain when
/// readable, scientific otherwise.
pub fn num(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    let x: f64 = format!("{x:.9e}").parse().unwrap_or(x);
    if x == 0.0 || (1e-3..1e6).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// An empty vector with room for `n` items, or an error instead of an abort.
fn reserve<T>(n: usize) -> Result<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| {
        Error::scene(
            "grains.count",
            format!("cannot allocate memory for {n} grains"),
        )
    })?;
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    const MINIMAL: &str = "[cell]\ngap = 1e-3\nsize = [1e-3, 2e-3]\n\
        [grains]\ncount = 10\nradius = 1e-5\ndensity = 1000\n[run]\nduration = 1\n";

    /// The smallest valid scene, with `overrides` applied (`base_dir` is
    /// `base`).
    pub(super) fn minimal(overrides: &[&str]) -> Result<Scene> {
        let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        from_toml_str(MINIMAL, "t.toml", Path::new("base"), &overrides)
    }

    #[test]
    fn numbers_in_messages() {
        assert_eq!(num(-1.0), "-1");
        assert_eq!(num(0.0), "0");
        assert_eq!(num(1.5), "1.5");
        assert_eq!(num(35e-6), "3.5e-5");
        assert_eq!(num(1e-3 - 35e-6), "9.65e-4");
        assert_eq!(num(0.002), "0.002");
        assert_eq!(num(2.3e7), "2.3e7");
        assert_eq!(num(f64::NAN), "NaN");
    }
}
