//! Scene files: the TOML description of one simulation (README, docs/scene.md).
//!
//! Owns parsing, `--set` overrides, defaults, validation and the initial
//! grain placement. It turns user input into checked numbers; it runs no
//! physics. Every key here is a contract with users' scripts.
//!
//! - [`load`] / [`from_toml_str`]: TOML text, then `--set section.key=value`
//!   overrides in order, then serde (unknown keys rejected with line and
//!   column), then [`Scene::validate`].
//! - [`Scene::initial_grains`]: the grains at `t = 0` for `grains.init` =
//!   `rest`, `gas`, `lattice` (placed with `Xoshiro256PlusPlus` seeded by
//!   `run.seed`, O(N) expected) or `file` (an init CSV).

use crate::error::{Error, Result};
use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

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
    /// Folder of the scene file: relative paths resolve against it.
    #[serde(skip)]
    pub base_dir: PathBuf,
}

/// What bounds the cell in `z`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum Walls {
    /// Electrodes at `z = 0` and `z = gap`.
    #[default]
    Plates,
    /// A periodic `z` of length `gap` (validation scenes).
    Periodic,
}

/// `[cell]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CellConfig {
    /// Plate spacing `H`, m.
    pub gap: f64,
    /// Lateral periodic box `[Lx, Ly]`, m.
    pub size: [f64; 2],
    /// `"plates"` (default) or `"periodic"`.
    #[serde(default)]
    pub walls: Walls,
}

/// `[field]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct FieldConfig {
    /// Amplitude `E0`, V/m (default 0: no field).
    #[serde(default)]
    pub amplitude: f64,
    /// Frequency `f`, Hz (default 0: DC).
    #[serde(default)]
    pub frequency: f64,
    /// Phase `phi`, rad (default 0).
    #[serde(default)]
    pub phase: f64,
    /// Changes of amplitude and frequency, `[[field.schedule]]` (default
    /// none: the field above for the whole run).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub schedule: Vec<ScheduleSegmentConfig>,
}

/// One segment of a field schedule, `[[field.schedule]]`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ScheduleSegmentConfig {
    /// Start time of the segment, s.
    pub start: f64,
    /// Amplitude `E0` from `start` on, V/m.
    pub amplitude: f64,
    /// Frequency from `start` on, Hz (default: the previous segment's).
    #[serde(default)]
    pub frequency: Option<f64>,
}

/// `[physics]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PhysicsConfig {
    /// Gravitational acceleration, m/s^2 (default 9.81; 0 allowed).
    #[serde(default = "default_gravity")]
    pub gravity: f64,
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        PhysicsConfig {
            gravity: default_gravity(),
        }
    }
}

fn default_gravity() -> f64 {
    crate::model::constants::STANDARD_GRAVITY
}

/// How grains are placed at `t = 0`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum Init {
    /// Random non-overlapping positions resting on the bottom plate.
    #[default]
    Rest,
    /// Read from the CSV file `grains.file`.
    File,
    /// Random non-overlapping positions filling the volume, random
    /// velocities (validation gases).
    Gas,
    /// A face-centred cubic lattice filling the volume, random velocities
    /// (dense validation gases).
    Lattice,
}

/// `[grains]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GrainsConfig {
    /// Number of grains (ignored for `init = "file"`, where the file decides;
    /// must then be absent or match).
    #[serde(default)]
    pub count: Option<usize>,
    /// Radius `a`, m.
    pub radius: f64,
    /// Material density `rho`, kg/m^3.
    pub density: f64,
    /// `"rest"` (default), `"file"`, `"gas"` or `"lattice"`.
    #[serde(default)]
    pub init: Init,
    /// Initial-state CSV for `init = "file"`.
    #[serde(default)]
    pub file: Option<String>,
    /// For `gas` and `lattice`: standard deviation of each velocity
    /// component, m/s (default 0).
    #[serde(default)]
    pub speed: f64,
    /// Additional species, placed with the main one by `rest` and `gas`
    /// (`[[grains.species]]`, each with count, radius, density).
    #[serde(default)]
    pub species: Vec<SpeciesConfig>,
}

/// Charge exchange between touching grains.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum ChargeExchange {
    /// Charges are kept (the letter's simplification).
    #[default]
    None,
    /// Equal conducting spheres share charge and polarize along the line of
    /// centres.
    Conductor,
}

/// `[contact]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ContactConfig {
    /// Normal restitution at the plates `e_w` (default 1).
    #[serde(default = "one")]
    pub plate_restitution: f64,
    /// Tangential kick factor at plate rebounds (default 0: smooth plates).
    #[serde(default)]
    pub plate_roughness: f64,
    /// Normal restitution between grains `e_g` (default 1).
    #[serde(default = "one")]
    pub grain_restitution: f64,
    /// Rebound speed below which a grain settles on the bottom plate, m/s
    /// (default 0).
    #[serde(default)]
    pub settle_speed: f64,
    /// TC-model time, s: collisions within `tc` of a grain's previous one are
    /// elastic (default 0: off).
    #[serde(default)]
    pub tc: f64,
    /// `"none"` (default) or `"conductor"`.
    #[serde(default)]
    pub charge_exchange: ChargeExchange,
    /// Tangential restitution at the plates `e_t`: the tangential velocity
    /// is multiplied by `e_t` at every plate rebound, before the roughness
    /// kick (default 1: smooth plates keep it; docs/model-extensions.md).
    #[serde(default = "one")]
    pub plate_tangential_restitution: f64,
    /// Resting grains that an impact can dislodge (default false: resting
    /// grains are immobile; docs/model-extensions.md).
    #[serde(default)]
    pub dislodge: bool,
    /// With `dislodge`: the least speed at which a dislodged grain leaves
    /// the plate, m/s; slower rebounds leave it in place, as cohesion
    /// would (default 0: the settle speed is the only threshold).
    #[serde(default)]
    pub dislodge_speed: f64,
    /// With `dislodge`: the bond speed `u_c`, m/s, whose kinetic energy
    /// breaks one cohesive contact with a touching resting neighbour; a
    /// grain with `B` such neighbours leaves only if its rebound speed is
    /// at least `sqrt(max(settle_speed, dislodge_speed)^2 + B u_c^2)`,
    /// and leaves with `B u_c^2` taken off its squared speed (default 0:
    /// off; docs/model-extensions.md section 6).
    #[serde(default)]
    pub dislodge_cohesion: f64,
    /// Least speed at which two grains separate after a collision, m/s
    /// (default 0: off). A regularisation of sustained contacts, which a
    /// hard-sphere event model cannot rest (docs/model-extensions.md).
    #[serde(default)]
    pub min_separation_speed: f64,
}

impl Default for ContactConfig {
    fn default() -> Self {
        ContactConfig {
            plate_restitution: 1.0,
            plate_roughness: 0.0,
            grain_restitution: 1.0,
            settle_speed: 0.0,
            tc: 0.0,
            charge_exchange: ChargeExchange::None,
            plate_tangential_restitution: 1.0,
            dislodge: false,
            dislodge_speed: 0.0,
            dislodge_cohesion: 0.0,
            min_separation_speed: 0.0,
        }
    }
}

fn one() -> f64 {
    1.0
}

/// `[screening]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ScreeningConfig {
    /// Screening on or off (default off).
    #[serde(default)]
    pub enabled: bool,
    /// `chi_min`, the factor for a full cluster (default 0.5).
    #[serde(default = "default_min_factor")]
    pub min_factor: f64,
    /// `n_full`, neighbours at which screening is full (default 6).
    #[serde(default = "default_full_neighbors")]
    pub full_neighbors: u32,
    /// Neighbour reach as a fraction of the contact distance (default 0.1).
    #[serde(default = "default_reach")]
    pub reach: f64,
    /// How a resting neighbour's screening depends on its distance:
    /// `"step"` (default, docs/model.md) or `"dipole"` (docs/model-extensions.md).
    #[serde(default)]
    pub kernel: ScreeningKernelKind,
    /// Cutoff of the dipole kernel, in contact distances `a_i + a_j`
    /// (default 3).
    #[serde(default = "default_kernel_range")]
    pub kernel_range: f64,
    /// Width `s / E1` of the logistic scatter of a resting grain's lift-off
    /// threshold, drawn anew at every zero of the field (default 0: off;
    /// docs/model-extensions.md section 7).
    #[serde(default)]
    pub threshold_scatter: f64,
}

/// The distance dependence of screening by one resting neighbour.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum ScreeningKernelKind {
    /// Weight 1 within the neighbour reach, 0 beyond (docs/model.md).
    #[default]
    Step,
    /// Weight `(2 a_j / max(d, d_c))^3` (`(sigma / d)^3` for equal radii)
    /// out to `kernel_range` contact distances, `d_c = 2 sqrt(a_i a_j)` the
    /// planar distance of two touching resting spheres (the clamp only
    /// absorbs round-off): the field of a charged grain of radius `a_j` and
    /// its image is a vertical dipole of moment `~ a_j^3 E`.
    Dipole,
}

impl Default for ScreeningConfig {
    fn default() -> Self {
        ScreeningConfig {
            enabled: false,
            min_factor: default_min_factor(),
            full_neighbors: default_full_neighbors(),
            reach: default_reach(),
            kernel: ScreeningKernelKind::Step,
            kernel_range: default_kernel_range(),
            threshold_scatter: 0.0,
        }
    }
}

fn default_min_factor() -> f64 {
    0.5
}
fn default_full_neighbors() -> u32 {
    6
}
fn default_reach() -> f64 {
    0.1
}
fn default_kernel_range() -> f64 {
    3.0
}

/// `[run]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// Simulated time, s.
    pub duration: f64,
    /// Seed of the run's random generator (default 0).
    #[serde(default)]
    pub seed: u64,
    /// Interval between rows of the time series (`--series`), s (default:
    /// a hundredth of the duration).
    #[serde(default)]
    pub sample_interval: Option<f64>,
    /// Times at which snapshots are written (`--snapshots`), s.
    #[serde(default)]
    pub snapshots: Vec<f64>,
}

impl RunConfig {
    /// The sampling interval of the time series, s.
    pub fn series_interval(&self) -> f64 {
        self.sample_interval.unwrap_or(self.duration / 100.0)
    }
}

/// `[analysis]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AnalysisConfig {
    /// Smallest number of grains a cluster must have to be counted in the
    /// time series (default 2).
    #[serde(default = "default_min_cluster")]
    pub min_cluster: usize,
}

impl Default for AnalysisConfig {
    fn default() -> Self {
        AnalysisConfig {
            min_cluster: default_min_cluster(),
        }
    }
}

fn default_min_cluster() -> usize {
    2
}

/// One additional species of grains, `[[grains.species]]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SpeciesConfig {
    /// Number of grains of this species.
    pub count: usize,
    /// Radius, m.
    pub radius: f64,
    /// Material density, kg/m^3.
    pub density: f64,
}

/// `[numerics]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct NumericsConfig {
    /// Relative tolerance of root polishing on event times (default 0:
    /// round-off).
    #[serde(default)]
    pub root_tolerance: f64,
    /// Event calendar: `"auto"` (default: the heap for one grain, the
    /// tournament tree below 8000 grains, the calendar queue from there on), `"calendar-queue"`, `"heap"`,
    /// `"tournament"` or `"reference"`.
    #[serde(default)]
    pub calendar: crate::engine::calendar::CalendarKind,
}

// ---------------------------------------------------------------------------
// Loading and `--set` overrides
// ---------------------------------------------------------------------------

/// The sections of a scene file, in file order (the top-level keys of
/// [`Scene`]).
pub const SECTIONS: [&str; 10] = [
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
];

/// Reads, overrides, checks and returns the scene in the file `path`.
///
/// `overrides` are `--set` arguments `section.key=value`, applied in order
/// after parsing and before deserialization, so they may add a key the file
/// lacks or replace a bad value. `base_dir` becomes the file's folder. A file
/// that cannot be read gives [`Error::Io`] naming it; every other failure is
/// an [`Error::Scene`] naming the file (with line and column when the error
/// sits in the file) or the override.
pub fn load(path: &Path, overrides: &[String]) -> Result<Scene> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    from_toml_str(&text, &path.display().to_string(), &base_dir, overrides)
}

/// Like [`load`], from the text of a scene file. `origin` names the text in
/// messages (usually the file name); `base_dir` is where relative paths in the
/// scene resolve.
pub fn from_toml_str(
    text: &str,
    origin: &str,
    base_dir: &Path,
    overrides: &[String],
) -> Result<Scene> {
    // Syntax first, with line and column.
    let mut table: toml::Table =
        toml::from_str(text).map_err(|e| located_error(origin, text, &e))?;
    // The schema check on the text itself keeps the positions. An unknown
    // key cannot be removed by an override, so it is final; other errors
    // (a missing key, a wrong type) may be fixed by an override.
    let direct = toml::from_str::<Scene>(text);
    if let Err(e) = &direct {
        if overrides.is_empty() || e.message().starts_with("unknown field") {
            return Err(located_error(origin, text, e));
        }
    }
    for spec in overrides {
        apply_override(&mut table, spec)?;
    }
    // Overrides were checked when applied, so a bad size is the file's.
    if let Some(len) = bad_size_length(&table) {
        return Err(size_length_error(origin, text, len));
    }
    let mut scene = match direct {
        Ok(scene) if overrides.is_empty() => scene,
        direct => match table.try_into::<Scene>() {
            Ok(scene) => scene,
            Err(e) => {
                // Point into the file when the error is the file's own.
                return Err(match &direct {
                    Err(file_error) if file_error.message() == e.message() => {
                        located_error(origin, text, file_error)
                    }
                    _ => Error::Scene(format!("{origin}: {}", one_line(&e.to_string()))),
                });
            }
        },
    };
    scene.base_dir = base_dir.to_path_buf();
    scene.validate().map_err(|e| match e {
        Error::Scene(message) => Error::Scene(format!("{origin}: {message}")),
        other => other,
    })?;
    Ok(scene)
}

/// `origin:line:column: message (`source line`)` for a TOML error.
fn located_error(origin: &str, text: &str, error: &toml::de::Error) -> Error {
    let message = one_line(error.message());
    // A span over the whole document (a missing top-level key) locates
    // nothing.
    let span = error
        .span()
        .filter(|span| span.start > 0 || span.end < text.trim_end().len());
    match span {
        Some(span) => {
            let (line, column) = line_column(text, span.start);
            let source = text.lines().nth(line - 1).unwrap_or("").trim();
            if source.is_empty() {
                Error::Scene(format!("{origin}:{line}:{column}: {message}"))
            } else {
                Error::Scene(format!(
                    "{origin}:{line}:{column}: {message} (at `{source}`)"
                ))
            }
        }
        None => Error::Scene(format!("{origin}: {message}")),
    }
}

/// The length of `cell.size` when it is an array of other than two numbers
/// (serde fills `[f64; 2]` from a longer array without complaint).
fn bad_size_length(table: &toml::Table) -> Option<usize> {
    match table.get("cell")?.get("size")? {
        toml::Value::Array(a) if a.len() != 2 => Some(a.len()),
        _ => None,
    }
}

/// The error for a `cell.size` of `len` numbers, located in `text` if it
/// can be.
fn size_length_error(origin: &str, text: &str, len: usize) -> Error {
    #[derive(Deserialize)]
    struct Probe {
        cell: Option<ProbeCell>,
    }
    #[derive(Deserialize)]
    struct ProbeCell {
        size: Option<toml::Spanned<toml::Value>>,
    }
    let message =
        format!("cell.size: invalid length {len}, expected an array of length 2 [Lx, Ly]");
    let span = toml::from_str::<Probe>(text)
        .ok()
        .and_then(|p| p.cell)
        .and_then(|c| c.size)
        .map(|s| s.span());
    match span {
        Some(span) => {
            let (line, column) = line_column(text, span.start);
            Error::Scene(format!("{origin}:{line}:{column}: {message}"))
        }
        None => Error::Scene(format!("{origin}: {message}")),
    }
}

/// 1-based line and column (in characters) of byte `offset` in `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = text[line_start..offset].chars().count() + 1;
    (line, column)
}

/// Joins the lines of a message with spaces.
fn one_line(message: &str) -> String {
    message
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}

/// The value of a `--set`: a TOML value when `text` is one (`1e-3`, `true`,
/// `[1, 2]`, `"gas"`), otherwise the plain string `text`.
fn parse_override_value(text: &str) -> toml::Value {
    if let Ok(mut table) = toml::from_str::<toml::Table>(&format!("v = {text}")) {
        if table.len() == 1 {
            if let Some(value) = table.remove("v") {
                return value;
            }
        }
    }
    toml::Value::String(text.to_string())
}

/// Probes the schema with a scene holding only `section.name = value`.
///
/// Serde reports an unknown field or a wrong type as soon as it meets the
/// key, and a missing field only at the end, so `Ok` (a missing field is
/// ignored) means the key exists and the value has its type.
fn probe_override(
    section: &str,
    name: &str,
    value: &toml::Value,
) -> std::result::Result<(), toml::de::Error> {
    let inner = toml::Table::from_iter([(name.to_string(), value.clone())]);
    let probe = toml::Table::from_iter([(section.to_string(), toml::Value::Table(inner))]);
    match probe.try_into::<Scene>() {
        Err(e) if !e.message().starts_with("missing field") => Err(e),
        _ => Ok(()),
    }
}

/// The first name in backquotes in a serde message.
fn quoted_name(message: &str) -> Option<&str> {
    let start = message.find('`')? + 1;
    let len = message[start..].find('`')?;
    Some(&message[start..start + len])
}

/// Applies one `--set section.key=value` to the parsed scene table, after
/// checking the key and the type of the value against the schema.
fn apply_override(table: &mut toml::Table, spec: &str) -> Result<()> {
    let malformed = || Error::Scene(format!("--set {spec}: expected section.key=value"));
    let (key, value_text) = spec.split_once('=').ok_or_else(malformed)?;
    let key = key.trim();
    let value_text = value_text.trim();
    let (section, name) = key.split_once('.').ok_or_else(malformed)?;
    if section.is_empty() || name.is_empty() || name.contains('.') {
        return Err(malformed());
    }
    if !SECTIONS.contains(&section) {
        return Err(Error::Scene(format!(
            "--set {key}: unknown section `{section}` (expected one of {})",
            SECTIONS.join(", ")
        )));
    }
    let mut value = parse_override_value(value_text);
    let size_in = |value: &toml::Value| {
        let cell = toml::Table::from_iter([(name.to_string(), value.clone())]);
        bad_size_length(&toml::Table::from_iter([(
            section.to_string(),
            toml::Value::Table(cell),
        )]))
    };
    if let Some(len) = size_in(&value) {
        return Err(Error::Scene(format!(
            "--set {key}={value_text}: invalid length {len}, expected an array of length 2"
        )));
    }
    if let Err(e) = probe_override(section, name, &value) {
        let message = e.message();
        let as_text = toml::Value::String(value_text.to_string());
        if message.starts_with("unknown field") && quoted_name(message) == Some(name) {
            let expected = message
                .split_once(", expected ")
                .map(|(_, rest)| format!(" (expected {rest})"))
                .unwrap_or_default();
            return Err(Error::Scene(format!("--set {key}: unknown key{expected}")));
        } else if message.starts_with("invalid type")
            && !value.is_str()
            && probe_override(section, name, &as_text).is_ok()
        {
            // `grains.file=123` names a file, it is not a number.
            value = as_text;
        } else {
            return Err(Error::Scene(format!(
                "--set {key}={value_text}: {}",
                one_line(message)
            )));
        }
    }

    let entry = table
        .entry(section.to_string())
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    match entry {
        toml::Value::Table(section_table) => {
            section_table.insert(name.to_string(), value);
            Ok(())
        }
        _ => Err(Error::Scene(format!(
            "--set {key}: `{section}` is not a table in the scene file"
        ))),
    }
}

// ---------------------------------------------------------------------------
// Validation
// ---------------------------------------------------------------------------

/// A number for messages: at most 10 significant digits, plain when
/// readable, scientific otherwise.
fn num(x: f64) -> String {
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

fn positive(key: &str, x: f64) -> Result<()> {
    if x > 0.0 {
        Ok(())
    } else {
        Err(Error::scene(
            key,
            format!("must be positive, got {}", num(x)),
        ))
    }
}

fn non_negative(key: &str, x: f64) -> Result<()> {
    if x >= 0.0 {
        Ok(())
    } else {
        Err(Error::scene(key, format!("must be >= 0, got {}", num(x))))
    }
}

fn unit_interval(key: &str, x: f64) -> Result<()> {
    if (0.0..=1.0).contains(&x) {
        Ok(())
    } else {
        Err(Error::scene(
            key,
            format!("must lie in [0, 1], got {}", num(x)),
        ))
    }
}

fn init_name(init: Init) -> &'static str {
    match init {
        Init::Rest => "rest",
        Init::File => "file",
        Init::Gas => "gas",
        Init::Lattice => "lattice",
    }
}

impl Scene {
    /// `[[field.schedule]]`: finite numbers, starts >= 0 and strictly
    /// increasing, frequencies >= 0.
    fn validate_schedule(&self) -> Result<()> {
        let mut previous: Option<f64> = None;
        for (k, seg) in self.field.schedule.iter().enumerate() {
            let key = |name: &str| format!("field.schedule[{k}].{name}");
            let values = [
                ("start", Some(seg.start)),
                ("amplitude", Some(seg.amplitude)),
                ("frequency", seg.frequency),
            ];
            for (name, value) in values {
                if let Some(x) = value.filter(|x| !x.is_finite()) {
                    return Err(Error::scene(
                        &key(name),
                        format!("must be a finite number, got {x}"),
                    ));
                }
            }
            if let Some(f) = seg.frequency {
                non_negative(&key("frequency"), f)?;
            }
            match previous {
                None => non_negative(&key("start"), seg.start)?,
                Some(p) if seg.start <= p => {
                    return Err(Error::scene(
                        &key("start"),
                        format!(
                            "must be later than the previous segment's start {} s, got {} s",
                            num(p),
                            num(seg.start)
                        ),
                    ))
                }
                Some(_) => {}
            }
            previous = Some(seg.start);
        }
        Ok(())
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

    /// Every floating-point key with its value, in file order.
    fn float_keys(&self) -> [(&'static str, f64); 25] {
        [
            ("cell.gap", self.cell.gap),
            ("cell.size[0]", self.cell.size[0]),
            ("cell.size[1]", self.cell.size[1]),
            ("field.amplitude", self.field.amplitude),
            ("field.frequency", self.field.frequency),
            ("field.phase", self.field.phase),
            ("physics.gravity", self.physics.gravity),
            ("grains.radius", self.grains.radius),
            ("grains.density", self.grains.density),
            ("grains.speed", self.grains.speed),
            ("contact.plate_restitution", self.contact.plate_restitution),
            ("contact.plate_roughness", self.contact.plate_roughness),
            ("contact.grain_restitution", self.contact.grain_restitution),
            ("contact.settle_speed", self.contact.settle_speed),
            ("contact.tc", self.contact.tc),
            (
                "contact.plate_tangential_restitution",
                self.contact.plate_tangential_restitution,
            ),
            ("contact.dislodge_speed", self.contact.dislodge_speed),
            ("contact.dislodge_cohesion", self.contact.dislodge_cohesion),
            (
                "contact.min_separation_speed",
                self.contact.min_separation_speed,
            ),
            ("screening.min_factor", self.screening.min_factor),
            ("screening.reach", self.screening.reach),
            ("screening.kernel_range", self.screening.kernel_range),
            (
                "screening.threshold_scatter",
                self.screening.threshold_scatter,
            ),
            ("run.duration", self.run.duration),
            ("numerics.root_tolerance", self.numerics.root_tolerance),
        ]
    }

    /// Checks every value and every combination the engine relies on; the
    /// error names the key and the reason. The rules are listed in
    /// docs/scene.md.
    pub fn validate(&self) -> Result<()> {
        for (key, value) in self.float_keys() {
            if !value.is_finite() {
                return Err(Error::scene(
                    key,
                    format!("must be a finite number, got {value}"),
                ));
            }
        }

        for (k, sp) in self.grains.species.iter().enumerate() {
            for (name, value) in [("radius", sp.radius), ("density", sp.density)] {
                let key = format!("grains.species[{k}].{name}");
                if !value.is_finite() {
                    return Err(Error::scene(
                        &key,
                        format!("must be a finite number, got {value}"),
                    ));
                }
                positive(&key, value)?;
            }
            if sp.count == 0 {
                return Err(Error::scene(
                    &format!("grains.species[{k}].count"),
                    "must be positive, got 0",
                ));
            }
            let d = 2.0 * sp.radius;
            if self.cell.walls == Walls::Plates && d >= self.cell.gap {
                return Err(Error::scene(
                    &format!("grains.species[{k}].radius"),
                    format!(
                        "a grain of diameter {} m does not fit in the gap {} m",
                        num(d),
                        num(self.cell.gap)
                    ),
                ));
            }
            if d > self.cell.size[0] || d > self.cell.size[1] {
                return Err(Error::scene(
                    &format!("grains.species[{k}].radius"),
                    format!("a grain of diameter {} m does not fit in the box", num(d)),
                ));
            }
        }
        if !self.grains.species.is_empty() && matches!(self.grains.init, Init::File | Init::Lattice)
        {
            return Err(Error::scene(
                "grains.species",
                format!(
                    "additional species are placed by init = \"rest\" or \"gas\", not \"{}\" (an init file gives each grain its radius)",
                    init_name(self.grains.init)
                ),
            ));
        }
        if let Some(dt) = self.run.sample_interval {
            if !dt.is_finite() || dt <= 0.0 {
                return Err(Error::scene(
                    "run.sample_interval",
                    format!("must be a positive number, got {}", num(dt)),
                ));
            }
        }
        for (k, &t) in self.run.snapshots.iter().enumerate() {
            // Times past the duration are allowed (a shortened run skips them).
            if !t.is_finite() || t < 0.0 {
                return Err(Error::scene(
                    &format!("run.snapshots[{k}]"),
                    format!("must be a time >= 0 s, got {}", num(t)),
                ));
            }
        }
        self.validate_schedule()?;
        if self.analysis.min_cluster == 0 {
            return Err(Error::scene(
                "analysis.min_cluster",
                "must be at least 1, got 0",
            ));
        }

        // [cell]
        positive("cell.gap", self.cell.gap)?;
        positive("cell.size[0]", self.cell.size[0])?;
        positive("cell.size[1]", self.cell.size[1])?;

        // [field], [physics]
        non_negative("field.frequency", self.field.frequency)?;
        if self.physics.gravity < 0.0 {
            return Err(Error::scene(
                "physics.gravity",
                format!(
                    "must be >= 0 (gravity points to -z), got {}",
                    num(self.physics.gravity)
                ),
            ));
        }

        // [grains]
        let g = &self.grains;
        positive("grains.radius", g.radius)?;
        positive("grains.density", g.density)?;
        non_negative("grains.speed", g.speed)?;
        match g.count {
            Some(0) => return Err(Error::scene("grains.count", "must be positive, got 0")),
            None if g.init != Init::File => {
                return Err(Error::scene(
                    "grains.count",
                    format!("required for grains.init = \"{}\"", init_name(g.init)),
                ));
            }
            _ => {}
        }
        match (g.init, &g.file) {
            (Init::File, None) => {
                return Err(Error::scene(
                    "grains.file",
                    "required when grains.init = \"file\"",
                ));
            }
            (Init::File, Some(f)) if f.trim().is_empty() => {
                return Err(Error::scene("grains.file", "must not be empty"));
            }
            (init, Some(_)) if init != Init::File => {
                return Err(Error::scene(
                    "grains.file",
                    format!(
                        "given but grains.init = \"{}\" (set grains.init = \"file\" or remove grains.file)",
                        init_name(init)
                    ),
                ));
            }
            _ => {}
        }
        if self.cell.walls == Walls::Periodic && g.init == Init::Rest {
            return Err(Error::scene(
                "grains.init",
                "\"rest\" needs a bottom plate, but cell.walls = \"periodic\" has none",
            ));
        }
        let d = 2.0 * g.radius;
        match self.cell.walls {
            Walls::Plates if d >= self.cell.gap => {
                return Err(Error::scene(
                    "grains.radius",
                    format!(
                        "grains of diameter {} m do not fit in the gap cell.gap = {} m (need 2 radius < gap)",
                        num(d),
                        num(self.cell.gap)
                    ),
                ));
            }
            Walls::Periodic if d > self.cell.gap => {
                return Err(Error::scene(
                    "grains.radius",
                    format!(
                        "grains of diameter {} m do not fit in the periodic height cell.gap = {} m",
                        num(d),
                        num(self.cell.gap)
                    ),
                ));
            }
            _ => {}
        }
        for (i, &l) in self.cell.size.iter().enumerate() {
            if d > l {
                return Err(Error::scene(
                    "grains.radius",
                    format!(
                        "grains of diameter {} m do not fit in the box: cell.size[{i}] = {} m",
                        num(d),
                        num(l)
                    ),
                ));
            }
        }

        // [contact]
        let c = &self.contact;
        unit_interval("contact.plate_restitution", c.plate_restitution)?;
        unit_interval("contact.grain_restitution", c.grain_restitution)?;
        non_negative("contact.plate_roughness", c.plate_roughness)?;
        non_negative("contact.settle_speed", c.settle_speed)?;
        non_negative("contact.tc", c.tc)?;
        unit_interval(
            "contact.plate_tangential_restitution",
            c.plate_tangential_restitution,
        )?;
        non_negative("contact.dislodge_speed", c.dislodge_speed)?;
        non_negative("contact.dislodge_cohesion", c.dislodge_cohesion)?;
        if c.dislodge_cohesion > 0.0 && !c.dislodge {
            return Err(Error::scene(
                "contact.dislodge_cohesion",
                "acts on impacts that dislodge resting grains: it needs contact.dislodge = true",
            ));
        }
        if c.dislodge_cohesion > 0.0 && !self.screening.enabled {
            return Err(Error::scene(
                "contact.dislodge_cohesion",
                "counts the touching resting neighbours that screening keeps: it needs screening.enabled = true",
            ));
        }
        non_negative("contact.min_separation_speed", c.min_separation_speed)?;
        if self.cell.walls == Walls::Plates && c.plate_restitution < 1.0 && c.settle_speed == 0.0 {
            return Err(Error::scene(
                "contact.settle_speed",
                format!(
                    "must be positive when contact.plate_restitution = {} < 1: with settle_speed = 0 a grain bouncing on the bottom plate makes infinitely many hits in finite time (Zeno stall)",
                    num(c.plate_restitution)
                ),
            ));
        }

        // [screening]
        let s = &self.screening;
        if s.min_factor <= 0.0 || s.min_factor > 1.0 {
            return Err(Error::scene(
                "screening.min_factor",
                format!("must lie in (0, 1], got {}", num(s.min_factor)),
            ));
        }
        if s.full_neighbors == 0 {
            return Err(Error::scene(
                "screening.full_neighbors",
                "must be at least 1, got 0",
            ));
        }
        non_negative("screening.reach", s.reach)?;
        if s.kernel_range <= 1.0 {
            return Err(Error::scene(
                "screening.kernel_range",
                format!(
                    "must exceed 1 (it is in contact distances a_i + a_j), got {}",
                    num(s.kernel_range)
                ),
            ));
        }
        non_negative("screening.threshold_scatter", s.threshold_scatter)?;
        if s.threshold_scatter > 0.0 && !s.enabled {
            return Err(Error::scene(
                "screening.threshold_scatter",
                "scatters the thresholds of the resting grains that screening keeps: it needs screening.enabled = true",
            ));
        }

        // [image_force]
        if self.image_force.enabled && self.cell.walls == Walls::Periodic {
            return Err(Error::scene(
                "image_force.enabled",
                "needs plates, but cell.walls = \"periodic\" has none",
            ));
        }
        let largest = self
            .grains
            .species
            .iter()
            .map(|sp| sp.radius)
            .fold(self.grains.radius, f64::max);
        self.image_force.validate(largest, self.cell.gap)?;

        // [run], [numerics]
        non_negative("run.duration", self.run.duration)?;
        let tol = self.numerics.root_tolerance;
        if !(0.0..=MAX_ROOT_TOLERANCE).contains(&tol) {
            return Err(Error::scene(
                "numerics.root_tolerance",
                format!("must lie in [0, 1e-3], got {}", num(tol)),
            ));
        }
        Ok(())
    }

    /// The initial-state CSV, resolved against `base_dir` when relative
    /// (`None` unless `grains.file` is given).
    pub fn init_file_path(&self) -> Option<PathBuf> {
        self.grains.file.as_ref().map(|f| {
            let p = Path::new(f);
            if p.is_absolute() {
                p.to_path_buf()
            } else {
                self.base_dir.join(p)
            }
        })
    }

    /// The grains at `t = 0`, placed as `grains.init` says (see the module
    /// docs and docs/scene.md). Validates the scene first. Random placement
    /// uses `Xoshiro256PlusPlus::seed_from_u64(run.seed)`, so a seed gives the
    /// same grains on every machine; it takes O(N) expected time.
    pub fn initial_grains(&self) -> Result<Vec<GrainInit>> {
        self.validate()?;
        match self.grains.init {
            Init::Rest => self.place_rest(),
            Init::Gas => self.place_gas(),
            Init::Lattice => self.place_lattice(),
            Init::File => self.read_init_file(),
        }
    }
}

/// Largest accepted `numerics.root_tolerance`.
pub const MAX_ROOT_TOLERANCE: f64 = 1e-3;

// ---------------------------------------------------------------------------
// Initial grains
// ---------------------------------------------------------------------------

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

/// Random sequential adsorption of equal disks jams near 54.7% coverage:
/// above this, `rest` placement is refused at once.
const RSA_DISK_LIMIT: f64 = 0.547;
/// Random sequential addition of equal spheres jams near 38.4%.
const RSA_SPHERE_LIMIT: f64 = 0.384;
/// Densest packing of equal spheres (FCC), `pi / (3 sqrt 2)`.
const FCC_FRACTION: f64 = 0.740_480_489_693_061;
/// Tries per grain before random placement gives up.
const MAX_ATTEMPTS: usize = 100_000;
/// Relative slack on the `z` range of grains read from a file.
const Z_SLACK: f64 = 1e-12;
/// Overlap tolerance of grains read from a file or put on a lattice
/// (relative to the sum of the radii): round-off of a placement at contact,
/// the audit's tolerance. The engine treats such pairs as touching.
const OVERLAP_SLACK: f64 = 1e-9;

/// The columns an init file may have; the first six are required.
const INIT_COLUMNS: [&str; 9] = ["x", "y", "z", "vx", "vy", "vz", "radius", "q", "density"];

/// The fields of one CSV line: split at commas outside double quotes,
/// trimmed, the quotes removed (`""` inside quotes is one quote).
fn csv_fields(line: &str) -> std::result::Result<Vec<String>, String> {
    let mut fields = Vec::new();
    let mut field = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                field.push('"');
                chars.next();
            }
            '"' if quoted => quoted = false,
            '"' if field.trim().is_empty() => {
                field.clear();
                quoted = true;
            }
            ',' if !quoted => fields.push(std::mem::take(&mut field).trim().to_string()),
            c => field.push(c),
        }
    }
    if quoted {
        return Err("unterminated quote".to_string());
    }
    fields.push(field.trim().to_string());
    Ok(fields)
}

/// A uniform number in `[0, l)`.
fn uniform_below(rng: &mut Xoshiro256PlusPlus, l: f64) -> f64 {
    let x = rng.random::<f64>() * l;
    if x < l {
        x
    } else {
        0.0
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

/// No grain (end of a cell list).
const NONE: usize = usize::MAX;

/// A cell list over the box for O(1) expected overlap queries. Cells are at
/// least as wide as the largest contact distance, so only the 3^3 (or 3^2)
/// cells around a point need checking; periodic axes use minimum images.
#[derive(Debug)]
struct Grid {
    len: [f64; 3],
    periodic: [bool; 3],
    n: [usize; 3],
    width: [f64; 3],
    head: Vec<usize>,
    next: Vec<usize>,
}

impl Grid {
    /// A grid over `[0, len)`; `planar` keeps one layer in `z`. Cells are at
    /// least `min_width` wide and no more numerous than `expected`.
    fn new(
        len: [f64; 3],
        periodic: [bool; 3],
        planar: bool,
        min_width: f64,
        expected: usize,
    ) -> Result<Grid> {
        let dims = if planar { 2 } else { 3 };
        let volume: f64 = len[..dims].iter().product();
        let typical = (volume / expected.max(1) as f64).powf(1.0 / dims as f64);
        let side = min_width.max(typical) * (1.0 + 1e-9);
        let mut n = [1usize; 3];
        for k in 0..dims {
            let cells = (len[k] / side).floor();
            // `as` saturates; the product is bounded by `expected` anyway.
            n[k] = if cells >= 1.0 { cells as usize } else { 1 };
        }
        let cells = n[0].saturating_mul(n[1]).saturating_mul(n[2]);
        let mut head = reserve(cells)?;
        head.resize(cells, NONE);
        let next = reserve(expected)?;
        Ok(Grid {
            len,
            periodic,
            n,
            width: [
                len[0] / n[0] as f64,
                len[1] / n[1] as f64,
                len[2] / n[2] as f64,
            ],
            head,
            next,
        })
    }

    /// The cell of coordinate `x` along axis `k`.
    fn axis_cell(&self, k: usize, x: f64) -> usize {
        let x = if self.periodic[k] {
            x.rem_euclid(self.len[k])
        } else {
            x
        };
        let c = (x / self.width[k]).floor();
        if c >= 1.0 {
            (c as usize).min(self.n[k] - 1)
        } else {
            0
        }
    }

    fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.n[1] + c[1]) * self.n[0] + c[0]
    }

    /// Adds the next grain (its index is the number of grains added before).
    fn insert(&mut self, p: &Vector3<f64>) {
        let c = [
            self.axis_cell(0, p.x),
            self.axis_cell(1, p.y),
            self.axis_cell(2, p.z),
        ];
        let cell = self.index(c);
        let id = self.next.len();
        self.next.push(self.head[cell]);
        self.head[cell] = id;
    }

    /// The distinct cells next to cell `c` along axis `k` (itself included).
    fn around(&self, k: usize, c: usize) -> ([usize; 3], usize) {
        let n = self.n[k];
        let mut out = [c; 3];
        let mut len = 1;
        let mut push = |v: usize| {
            if !out[..len].contains(&v) {
                out[len] = v;
                len += 1;
            }
        };
        if c > 0 {
            push(c - 1);
        } else if self.periodic[k] {
            push(n - 1);
        }
        if c + 1 < n {
            push(c + 1);
        } else if self.periodic[k] {
            push(0);
        }
        (out, len)
    }

    /// Distance between two points, with minimum images on periodic axes.
    fn distance(&self, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
        let mut d2 = 0.0;
        for k in 0..3 {
            let mut d = a[k] - b[k];
            if self.periodic[k] {
                d -= self.len[k] * (d / self.len[k]).round();
            }
            d2 += d * d;
        }
        d2.sqrt()
    }

    /// A grain of the grid closer to `p` than `(r + r_j) factor`, with the
    /// distance. `get(j)` gives grain `j`'s centre and radius.
    fn overlap(
        &self,
        p: &Vector3<f64>,
        r: f64,
        factor: f64,
        get: impl Fn(usize) -> (Vector3<f64>, f64),
    ) -> Option<(usize, f64)> {
        let (xs, nx) = self.around(0, self.axis_cell(0, p.x));
        let (ys, ny) = self.around(1, self.axis_cell(1, p.y));
        let (zs, nz) = self.around(2, self.axis_cell(2, p.z));
        for &cz in &zs[..nz] {
            for &cy in &ys[..ny] {
                for &cx in &xs[..nx] {
                    let mut j = self.head[self.index([cx, cy, cz])];
                    while j != NONE {
                        let (q, rj) = get(j);
                        let d = self.distance(p, &q);
                        if d < (r + rj) * factor {
                            return Some((j, d));
                        }
                        j = self.next[j];
                    }
                }
            }
        }
        None
    }
}

/// Cells per side of an FCC lattice of at least `count` sites in a box of
/// sides `len`: `n_k = max(1, round(n len_k / len_max))` for the smallest
/// `n` with `4 n_x n_y n_z >= count`.
fn lattice_cells(len: [f64; 3], count: usize) -> [usize; 3] {
    let longest = len[0].max(len[1]).max(len[2]);
    let cells = |n: usize| {
        len.map(|l| {
            let c = (n as f64 * l / longest).round();
            if c >= 1.0 {
                c as usize
            } else {
                1
            }
        })
    };
    let sites = |c: &[usize; 3]| 4 * c[0] as u128 * c[1] as u128 * c[2] as u128;
    let mut n = 1;
    while sites(&cells(n)) < count as u128 {
        n += 1;
    }
    cells(n)
}

impl Scene {
    /// `grains.count` after validation (always given for random inits).
    fn count(&self) -> Result<usize> {
        self.grains.count.ok_or_else(|| {
            Error::scene(
                "grains.count",
                format!(
                    "required for grains.init = \"{}\"",
                    init_name(self.grains.init)
                ),
            )
        })
    }

    fn placement_rng(&self) -> Xoshiro256PlusPlus {
        Xoshiro256PlusPlus::seed_from_u64(self.run.seed)
    }

    fn grain(&self, position: Vector3<f64>, velocity: Vector3<f64>) -> GrainInit {
        GrainInit {
            position,
            velocity,
            radius: self.grains.radius,
            density: self.grains.density,
            charge: None,
        }
    }

    /// Radius and density of every grain, in order: the main species, then
    /// each `[[grains.species]]`.
    fn grain_kinds(&self) -> Result<Vec<(f64, f64)>> {
        let n = self.count()?;
        let total = n + self.grains.species.iter().map(|s| s.count).sum::<usize>();
        let mut kinds: Vec<(f64, f64)> = reserve(total)?;
        kinds.extend(std::iter::repeat_n(
            (self.grains.radius, self.grains.density),
            n,
        ));
        for sp in &self.grains.species {
            kinds.extend(std::iter::repeat_n((sp.radius, sp.density), sp.count));
        }
        Ok(kinds)
    }

    /// `init = "rest"`: random sequential placement on the bottom plate.
    fn place_rest(&self) -> Result<Vec<GrainInit>> {
        let kinds = self.grain_kinds()?;
        let [lx, ly] = self.cell.size;
        let coverage = kinds.iter().map(|&(a, _)| PI * a * a).sum::<f64>() / (lx * ly);
        let n = kinds.len();
        let fail = || {
            Error::scene(
                "grains.count",
                format!(
                    "cannot place {n} grains of radius {} m on the plate (coverage {:.1}%)",
                    num(self.grains.radius),
                    coverage * 100.0
                ),
            )
        };
        if coverage > RSA_DISK_LIMIT {
            return Err(fail());
        }
        let (positions, _) = self
            .place_sequential(&kinds, [true, true, false], true, |rng, a| {
                Vector3::new(uniform_below(rng, lx), uniform_below(rng, ly), a)
            })
            .ok_or_else(fail)?;
        Ok(positions
            .into_iter()
            .zip(&kinds)
            .map(|(p, &(a, rho))| GrainInit {
                position: p,
                velocity: Vector3::zeros(),
                radius: a,
                density: rho,
                charge: None,
            })
            .collect())
    }

    /// `init = "gas"`: random sequential placement in the volume.
    fn place_gas(&self) -> Result<Vec<GrainInit>> {
        let kinds = self.grain_kinds()?;
        let [lx, ly] = self.cell.size;
        let h = self.cell.gap;
        let periodic_z = self.cell.walls == Walls::Periodic;
        let fraction = kinds
            .iter()
            .map(|&(a, _)| 4.0 / 3.0 * PI * a.powi(3))
            .sum::<f64>()
            / (lx * ly * h);
        let n = kinds.len();
        let fail = || {
            Error::scene(
                "grains.count",
                format!(
                    "cannot place {n} grains of radius {} m in the volume (volume fraction {:.1}%)",
                    num(self.grains.radius),
                    fraction * 100.0
                ),
            )
        };
        if fraction > RSA_SPHERE_LIMIT {
            return Err(fail());
        }
        let (positions, mut rng) = self
            .place_sequential(&kinds, [true, true, periodic_z], false, |rng, a| {
                let z = if periodic_z {
                    uniform_below(rng, h)
                } else {
                    (a + uniform_below(rng, h - 2.0 * a)).min(h - a)
                };
                Vector3::new(uniform_below(rng, lx), uniform_below(rng, ly), z)
            })
            .ok_or_else(fail)?;
        // Velocities continue the placement stream.
        let velocities = self.random_velocities(&mut rng, n)?;
        Ok(positions
            .into_iter()
            .zip(velocities)
            .zip(&kinds)
            .map(|((p, v), &(a, rho))| GrainInit {
                position: p,
                velocity: v,
                radius: a,
                density: rho,
                charge: None,
            })
            .collect())
    }

    /// Random sequential addition: the largest grains first, each at the
    /// first trial position (`sample(rng, radius)`) that overlaps no grain
    /// placed before. Returns positions in the order of `kinds` and the
    /// generator after placement, or `None` when some grain found no place.
    fn place_sequential(
        &self,
        kinds: &[(f64, f64)],
        periodic: [bool; 3],
        planar: bool,
        mut sample: impl FnMut(&mut Xoshiro256PlusPlus, f64) -> Vector3<f64>,
    ) -> Option<(Vec<Vector3<f64>>, Xoshiro256PlusPlus)> {
        let [lx, ly] = self.cell.size;
        let n = kinds.len();
        let a_max = kinds.iter().map(|k| k.0).fold(0.0, f64::max);
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&i, &j| kinds[j].0.total_cmp(&kinds[i].0));
        let mut rng = self.placement_rng();
        let mut grid = Grid::new([lx, ly, self.cell.gap], periodic, planar, 2.0 * a_max, n).ok()?;
        let mut placed: Vec<(Vector3<f64>, f64)> = Vec::with_capacity(n);
        let mut positions = vec![Vector3::zeros(); n];
        for &i in &order {
            let a = kinds[i].0;
            let mut ok = false;
            for _ in 0..MAX_ATTEMPTS {
                let p = sample(&mut rng, a);
                if grid.overlap(&p, a, 1.0, |j| placed[j]).is_none() {
                    grid.insert(&p);
                    placed.push((p, a));
                    positions[i] = p;
                    ok = true;
                    break;
                }
            }
            if !ok {
                return None;
            }
        }
        Some((positions, rng))
    }

    /// `init = "lattice"`: the first `count` sites of an FCC lattice, layer
    /// by layer from the bottom.
    fn place_lattice(&self) -> Result<Vec<GrainInit>> {
        let n = self.count()?;
        let a = self.grains.radius;
        let [lx, ly] = self.cell.size;
        let h = self.cell.gap;
        let periodic_z = self.cell.walls == Walls::Periodic;
        let fraction = n as f64 * 4.0 / 3.0 * PI * a.powi(3) / (lx * ly * h);
        // (At contact to round-off, as the overlap check below allows.)
        if fraction > FCC_FRACTION * (1.0 + 3.0 * OVERLAP_SLACK) {
            return Err(Error::scene(
                "grains.count",
                format!(
                    "an FCC lattice of {n} grains of radius {} m does not fit in the cell (volume fraction {:.1}% > 74.0%)",
                    num(a),
                    fraction * 100.0
                ),
            ));
        }
        // Between plates the lattice fills the range of centres [a, H - a].
        let (z0, lz) = if periodic_z {
            (0.0, h)
        } else {
            (a, h - 2.0 * a)
        };
        let len = [lx, ly, lz];
        let cells = lattice_cells(len, n);
        let c = [
            len[0] / cells[0] as f64,
            len[1] / cells[1] as f64,
            len[2] / cells[2] as f64,
        ];
        let mut positions: Vec<Vector3<f64>> = reserve(n)?;
        'fill: for layer in 0..2 * cells[2] {
            let half = layer % 2 == 1;
            let z = z0 + ((layer / 2) as f64 + if half { 0.5 } else { 0.0 } + 0.25) * c[2];
            let basis = if half {
                [(0.5, 0.0), (0.0, 0.5)]
            } else {
                [(0.0, 0.0), (0.5, 0.5)]
            };
            for iy in 0..cells[1] {
                for ix in 0..cells[0] {
                    for (bx, by) in basis {
                        if positions.len() == n {
                            break 'fill;
                        }
                        positions.push(Vector3::new(
                            (ix as f64 + bx + 0.25) * c[0],
                            (iy as f64 + by + 0.25) * c[1],
                            z,
                        ));
                    }
                }
            }
        }
        let mut grid = Grid::new([lx, ly, h], [true, true, periodic_z], false, 2.0 * a, n)?;
        for (i, p) in positions.iter().enumerate() {
            // Neighbours at the diameter to round-off touch (as in init
            // files, OVERLAP_SLACK).
            if let Some((j, d)) = grid.overlap(p, a, 1.0 - OVERLAP_SLACK, |j| (positions[j], a)) {
                return Err(Error::scene(
                    "grains.count",
                    format!(
                        "an FCC lattice of {n} grains ({} x {} x {} cells of {} x {} x {} m) puts neighbours (grains {j} and {i}) {} m apart, less than the diameter {} m",
                        cells[0],
                        cells[1],
                        cells[2],
                        num(c[0]),
                        num(c[1]),
                        num(c[2]),
                        num(d),
                        num(2.0 * a)
                    ),
                ));
            }
            debug_assert_eq!(grid.next.len(), i);
            grid.insert(p);
        }
        let mut rng = self.placement_rng();
        let velocities = self.random_velocities(&mut rng, n)?;
        Ok(positions
            .into_iter()
            .zip(velocities)
            .map(|(p, v)| self.grain(p, v))
            .collect())
    }

    /// Normal velocity components of standard deviation `grains.speed`; for
    /// periodic walls the mean is removed (zero total momentum).
    fn random_velocities(
        &self,
        rng: &mut Xoshiro256PlusPlus,
        n: usize,
    ) -> Result<Vec<Vector3<f64>>> {
        let s = self.grains.speed;
        let mut v: Vec<Vector3<f64>> = reserve(n)?;
        for _ in 0..n {
            if s > 0.0 {
                let vx: f64 = rng.sample(StandardNormal);
                let vy: f64 = rng.sample(StandardNormal);
                let vz: f64 = rng.sample(StandardNormal);
                v.push(Vector3::new(vx, vy, vz) * s);
            } else {
                v.push(Vector3::zeros());
            }
        }
        if self.cell.walls == Walls::Periodic && s > 0.0 && n > 0 {
            let mean = v.iter().sum::<Vector3<f64>>() / n as f64;
            for vi in &mut v {
                *vi -= mean;
            }
        }
        Ok(v)
    }

    /// `init = "file"`: reads and checks the initial-state CSV.
    fn read_init_file(&self) -> Result<Vec<GrainInit>> {
        let path = self
            .init_file_path()
            .ok_or_else(|| Error::scene("grains.file", "required when grains.init = \"file\""))?;
        let bytes = std::fs::read(&path).map_err(|source| Error::Io {
            path: path.clone(),
            source,
        })?;
        let err = |message: String| Error::InitFile {
            path: path.clone(),
            message,
        };
        let text = match std::str::from_utf8(&bytes) {
            Ok(text) => text,
            Err(e) => {
                let line = bytes[..e.valid_up_to()]
                    .iter()
                    .filter(|b| **b == b'\n')
                    .count()
                    + 1;
                return Err(err(format!("line {line}: not valid UTF-8 text")));
            }
        };
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        // Numbered lines that are neither blank nor comments.
        let mut rows = text.split('\n').enumerate().filter_map(|(i, l)| {
            let l = l.trim();
            (!l.is_empty() && !l.starts_with('#')).then_some((i + 1, l))
        });

        // Header.
        let Some((header_line, header_text)) = rows.next() else {
            return Err(err(
                "empty file: expected the header x,y,z,vx,vy,vz".to_string()
            ));
        };
        let header = csv_fields(header_text)
            .map_err(|m| err(format!("line {header_line}: bad header: {m}")))?;
        let mut index: [Option<usize>; 9] = [None; 9];
        for (i, name) in header.iter().enumerate() {
            match INIT_COLUMNS.iter().position(|c| c == name) {
                Some(k) if index[k].is_some() => {
                    return Err(err(format!(
                        "line {header_line}: bad header: duplicate column `{name}`"
                    )))
                }
                Some(k) => index[k] = Some(i),
                None => {
                    return Err(err(format!(
                        "line {header_line}: bad header: unknown column `{name}` (expected x, y, z, vx, vy, vz and optionally radius, q, density)"
                    )))
                }
            }
        }
        let mut required = [0usize; 6];
        for k in 0..6 {
            required[k] = index[k].ok_or_else(|| {
                err(format!(
                    "line {header_line}: bad header: missing column `{}` (expected x, y, z, vx, vy, vz and optionally radius, q, density)",
                    INIT_COLUMNS[k]
                ))
            })?;
        }
        let columns = header.len();

        // Rows.
        let [lx, ly] = self.cell.size;
        let h = self.cell.gap;
        let plates = self.cell.walls == Walls::Plates;
        let mut grains: Vec<GrainInit> = Vec::new();
        let mut lines: Vec<usize> = Vec::new();
        let mut a_max: f64 = 0.0;
        for (line, row) in rows {
            let r = csv_fields(row).map_err(|m| err(format!("line {line}: {m}")))?;
            if r.len() != columns {
                return Err(err(format!(
                    "line {line}: expected {columns} fields as in the header, found {}",
                    r.len()
                )));
            }
            let value = |k: usize, i: usize| -> Result<f64> {
                let text = r.get(i).map_or("", String::as_str);
                let name = INIT_COLUMNS[k];
                let v: f64 = text.parse().map_err(|_| {
                    err(format!(
                        "line {line}: column `{name}`: not a number: `{text}`"
                    ))
                })?;
                if !v.is_finite() {
                    return Err(err(format!(
                        "line {line}: column `{name}`: must be a finite number, got `{text}`"
                    )));
                }
                Ok(v)
            };
            let mut v6 = [0.0; 6];
            for k in 0..6 {
                v6[k] = value(k, required[k])?;
            }
            let radius = match index[6] {
                Some(i) => value(6, i)?,
                None => self.grains.radius,
            };
            let charge = match index[7] {
                Some(i) => Some(value(7, i)?),
                None => None,
            };
            let density = match index[8] {
                Some(i) => value(8, i)?,
                None => self.grains.density,
            };
            if density <= 0.0 {
                return Err(err(format!(
                    "line {line}: density must be positive, got {}",
                    num(density)
                )));
            }
            if radius <= 0.0 {
                return Err(err(format!(
                    "line {line}: radius must be positive, got {}",
                    num(radius)
                )));
            }
            let d = 2.0 * radius;
            if d > lx || d > ly || (plates && d >= h) || (!plates && d > h) {
                return Err(err(format!(
                    "line {line}: a grain of radius {} m does not fit in the cell",
                    num(radius)
                )));
            }
            let [x, y, mut z, vx, vy, vz] = v6;
            let out = |axis: &str, value: f64, range: String| {
                err(format!(
                    "line {line}: grain out of the cell: {axis} = {} m outside {range}",
                    num(value)
                ))
            };
            if !(0.0..lx).contains(&x) {
                return Err(out("x", x, format!("[0, {}) m", num(lx))));
            }
            if !(0.0..ly).contains(&y) {
                return Err(out("y", y, format!("[0, {}) m", num(ly))));
            }
            let velocity = Vector3::new(vx, vy, vz);
            if plates {
                let (lo, hi) = (radius, h - radius);
                if z < lo * (1.0 - Z_SLACK) || z > hi * (1.0 + Z_SLACK) {
                    return Err(out(
                        "z",
                        z,
                        format!("[radius, gap - radius] = [{}, {}] m", num(lo), num(hi)),
                    ));
                }
                z = z.clamp(lo, hi);
                if (z - radius).abs() <= Z_SLACK * radius && velocity == Vector3::zeros() {
                    z = radius;
                }
            } else if !(0.0..h).contains(&z) {
                return Err(out("z", z, format!("[0, {}) m", num(h))));
            }
            a_max = a_max.max(radius);
            grains.push(GrainInit {
                position: Vector3::new(x, y, z),
                velocity,
                radius,
                density,
                charge,
            });
            lines.push(line);
        }
        if grains.is_empty() {
            return Err(err(format!(
                "empty file: no grains after the header on line {header_line}"
            )));
        }
        if let Some(count) = self.grains.count {
            if count != grains.len() {
                return Err(err(format!(
                    "has {} grains but grains.count = {count}",
                    grains.len()
                )));
            }
        }
        let mut grid = Grid::new(
            [lx, ly, h],
            [true, true, !plates],
            false,
            2.0 * a_max,
            grains.len(),
        )?;
        for (i, g) in grains.iter().enumerate() {
            let hit = grid.overlap(&g.position, g.radius, 1.0 - OVERLAP_SLACK, |j| {
                (grains[j].position, grains[j].radius)
            });
            if let Some((j, d)) = hit {
                return Err(err(format!(
                    "line {}: grain overlaps the grain on line {} (centres {} m apart, radii sum {} m)",
                    lines[i],
                    lines[j],
                    num(d),
                    num(g.radius + grains[j].radius)
                )));
            }
            grid.insert(&g.position);
        }
        Ok(grains)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = "[cell]\ngap = 1e-3\nsize = [1e-3, 2e-3]\n\
        [grains]\ncount = 10\nradius = 1e-5\ndensity = 1000\n[run]\nduration = 1\n";

    fn minimal(overrides: &[&str]) -> Result<Scene> {
        let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        from_toml_str(MINIMAL, "t.toml", Path::new("base"), &overrides)
    }

    #[test]
    fn sections_match_the_schema() {
        let scene = minimal(&[]).expect("valid");
        let table = toml::Table::try_from(&scene).expect("serializes");
        let keys: Vec<&str> = table.keys().map(String::as_str).collect();
        let mut sections = SECTIONS.to_vec();
        sections.sort_unstable();
        let mut keys = keys;
        keys.sort_unstable();
        assert_eq!(keys, sections);
        assert_eq!(scene.base_dir, Path::new("base"));
    }

    #[test]
    fn line_and_column() {
        assert_eq!(line_column("ab\ncd", 0), (1, 1));
        assert_eq!(line_column("ab\ncd", 4), (2, 2));
        assert_eq!(line_column("é\nxé = 1", 6), (2, 3));
        assert_eq!(line_column("ab", 99), (1, 3));
    }

    #[test]
    fn csv_splitting() {
        assert_eq!(csv_fields(" x , y,z ").unwrap(), ["x", "y", "z"]);
        assert_eq!(
            csv_fields("\"x\",\"a,b\", \"q\"\"\"").unwrap(),
            ["x", "a,b", "q\""]
        );
        assert_eq!(csv_fields("1,,2").unwrap(), ["1", "", "2"]);
        assert!(csv_fields("\"x,y").is_err());
    }

    #[test]
    fn override_values() {
        assert_eq!(parse_override_value("3"), toml::Value::Integer(3));
        assert_eq!(parse_override_value("1e-3"), toml::Value::Float(1e-3));
        assert_eq!(parse_override_value("true"), toml::Value::Boolean(true));
        assert_eq!(
            parse_override_value("gas"),
            toml::Value::String("gas".into())
        );
        assert_eq!(
            parse_override_value("\"gas\""),
            toml::Value::String("gas".into())
        );
        assert_eq!(
            parse_override_value("1\nw = 2"),
            toml::Value::String("1\nw = 2".into())
        );
        assert!(parse_override_value("[1, 2]").is_array());
        // A number where a file name is expected is a file name.
        let s = minimal(&["grains.init=file", "grains.file=123"]).expect("valid");
        assert_eq!(s.grains.file.as_deref(), Some("123"));
        assert_eq!(s.init_file_path(), Some(PathBuf::from("base/123")));
        // Unknown section and key.
        let e = minimal(&["grain.count=1"]).unwrap_err().to_string();
        assert!(
            e.contains("--set grain.count: unknown section `grain`"),
            "{e}"
        );
        let e = minimal(&["grains.grains=1"]).unwrap_err().to_string();
        assert!(e.contains("--set grains.grains: unknown key"), "{e}");
        let e = minimal(&["cell.size=[1, 2, 3]"]).unwrap_err().to_string();
        assert!(e.contains("invalid length 3"), "{e}");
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

    #[test]
    fn lattice_sizes() {
        assert_eq!(lattice_cells([1.0, 1.0, 1.0], 256), [4, 4, 4]);
        assert_eq!(lattice_cells([1.0, 1.0, 1.0], 255), [4, 4, 4]);
        assert_eq!(lattice_cells([1.0, 1.0, 1.0], 257), [5, 5, 5]);
        assert_eq!(lattice_cells([1.0, 1.0, 1.0], 1), [1, 1, 1]);
        assert_eq!(lattice_cells([2.0, 1.0, 1.0], 64), [4, 2, 2]);
        assert_eq!(lattice_cells([1.0, 2.0, 1.0], 63), [2, 4, 2]);
        // 16 x 5 x 3 holds only 960 sites.
        assert_eq!(lattice_cells([3.0, 1.0, 0.5], 1000), [17, 6, 3]);
        assert_eq!(lattice_cells([1.0, 1.0, 1e-3], 400), [10, 10, 1]);
    }

    #[test]
    fn grid_neighbours_and_images() {
        let grid =
            Grid::new([1.0, 1.0, 1.0], [true, true, false], false, 0.0999, 10_000).expect("grid");
        assert_eq!(grid.n, [10, 10, 10]);
        assert_eq!(grid.around(0, 0), ([0, 9, 1], 3));
        assert_eq!(grid.around(2, 0), ([0, 1, 0], 2));
        assert_eq!(grid.around(2, 9), ([9, 8, 9], 2));
        let a = Vector3::new(0.01, 0.99, 0.5);
        let b = Vector3::new(0.99, 0.01, 0.5);
        assert!((grid.distance(&a, &b) - 0.02 * 2f64.sqrt()).abs() < 1e-12);
        let small = Grid::new([1.0, 1.0, 1.0], [true; 3], false, 0.6, 10).expect("grid");
        assert_eq!(small.n, [1, 1, 1]);
        assert_eq!(small.around(0, 0), ([0, 0, 0], 1));
        let two = Grid::new([1.0, 1.0, 1.0], [true; 3], false, 0.5, 10).expect("grid");
        assert_eq!(two.n, [1, 1, 1]);
        let two = Grid::new([1.0, 1.0, 1.0], [true; 3], false, 0.4, 10).expect("grid");
        assert_eq!(two.n, [2, 2, 2]);
        assert_eq!(two.around(0, 1), ([1, 0, 1], 2));
    }

    #[test]
    fn grid_finds_overlaps_across_the_boundary() {
        let mut grid = Grid::new([1.0, 1.0, 1.0], [true; 3], false, 0.1, 100).expect("grid");
        let points = [Vector3::new(0.02, 0.5, 0.5), Vector3::new(0.5, 0.5, 0.5)];
        for p in &points {
            grid.insert(p);
        }
        let get = |j: usize| (points[j], 0.05);
        let hit = grid.overlap(&Vector3::new(0.95, 0.5, 0.5), 0.05, 1.0, get);
        assert_eq!(hit.map(|h| h.0), Some(0));
        assert!(grid
            .overlap(&Vector3::new(0.8, 0.5, 0.5), 0.05, 1.0, get)
            .is_none());
    }

    #[test]
    fn rest_grains_sit_on_the_plate() {
        let s = minimal(&["grains.count=200"]).expect("valid");
        let g = s.initial_grains().expect("places");
        assert_eq!(g.len(), 200);
        assert!(g
            .iter()
            .all(|g| g.position.z == 1e-5 && g.velocity == Vector3::zeros() && g.charge.is_none()));
    }

    #[test]
    fn validation_of_a_built_scene() {
        let mut s = minimal(&[]).expect("valid");
        s.contact.tc = f64::NAN;
        let e = s.validate().unwrap_err().to_string();
        assert_eq!(e, "contact.tc: must be a finite number, got NaN");
        // initial_grains validates too.
        assert!(s.initial_grains().is_err());
    }
}
