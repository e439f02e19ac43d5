//! Grain-state tables: the snapshot of every grain at one instant, written
//! and read as CSV.
//!
//! Owns [`State`] and [`GrainState`], the state CSV format and its reader.
//! The CSV is an init file in the sense of docs/scene.md (columns
//! `x,y,z,vx,vy,vz,radius,q`), so a scene with `init = "file"` and
//! `file = "snapshot.csv"` continues a run from it. The header lines are
//! comments that the init-file reader skips and [`read_state_csv`] reads:
//!
//! ```text
//! # edgran state
//! # time = 1.0
//! # field = 226000.0
//! # box = 0.007 0.007 0.0015
//! # grains = 3000
//! # resting = 812
//! x,y,z,vx,vy,vz,radius,q
//! 0.0012,0.0034,1.75e-5,0.0,0.0,0.0,1.75e-5,-4.1e-16
//! ```
//!
//! `time` is in s, `field` is the field `E(t)` at that time in V/m and `box`
//! is `Lx Ly H` in m. Floats are written in shortest round-trip form, so
//! a state read back is bit-identical to the one written.

use crate::engine::grain::Phase;
use crate::engine::Simulation;
use crate::error::{Error, Result};
use crate::output::write_float;
use nalgebra::Vector3;
use std::io::Write;
use std::path::Path;

/// The columns of a state CSV, in the order they are written.
pub const STATE_COLUMNS: [&str; 8] = ["x", "y", "z", "vx", "vy", "vz", "radius", "q"];

/// Relative tolerance on `z == radius` for a grain read back as resting (the
/// init-file reader's).
const REST_SLACK: f64 = 1e-12;

/// One grain at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GrainState {
    /// Centre, m.
    pub position: Vector3<f64>,
    /// Velocity, m/s (zero for a resting grain).
    pub velocity: Vector3<f64>,
    /// Radius `a`, m.
    pub radius: f64,
    /// Charge `q`, C.
    pub charge: f64,
    /// True when the grain rests on the bottom plate.
    pub resting: bool,
}

/// Every grain at one instant, with the cell it lives in.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Simulated time, s.
    pub time: f64,
    /// The field `E(t)` at `time`, V/m.
    pub field: f64,
    /// The cell `[Lx, Ly, H]`, m: the periodic lateral box and the gap.
    pub cell: [f64; 3],
    /// The grains, in the engine's order.
    pub grains: Vec<GrainState>,
}

/// What a state CSV holds: the grains and whichever header lines it had.
#[derive(Debug, Clone, PartialEq)]
pub struct StateFile {
    /// `# time = t`, s.
    pub time: Option<f64>,
    /// `# field = E`, V/m.
    pub field: Option<f64>,
    /// `# box = Lx Ly H`, m.
    pub cell: Option<[f64; 3]>,
    /// The rows.
    pub grains: Vec<GrainState>,
}

impl StateFile {
    /// The [`State`], when the file had its `time`, `field` and `box` lines.
    pub fn into_state(self) -> Option<State> {
        Some(State {
            time: self.time?,
            field: self.field?,
            cell: self.cell?,
            grains: self.grains,
        })
    }
}

/// `x` wrapped into `[0, l)` (`rem_euclid` alone may return `l` for a tiny
/// negative `x`).
fn wrap(x: f64, l: f64) -> f64 {
    let w = x.rem_euclid(l);
    if w < l {
        w
    } else {
        0.0
    }
}

impl State {
    /// The state of a simulation at its current time: positions wrapped into
    /// the box, resting grains marked, the field `E(t)`.
    pub fn from_simulation(sim: &Simulation) -> State {
        let t = sim.time();
        let p = sim.params();
        let grains = sim
            .grains()
            .iter()
            .enumerate()
            .map(|(i, g)| {
                let (position, velocity) = sim.state_of(i, t);
                GrainState {
                    position,
                    velocity,
                    radius: g.radius,
                    charge: g.charge,
                    resting: g.phase == Phase::Resting,
                }
            })
            .collect();
        State {
            time: t,
            field: p.field.value(t),
            cell: [p.size[0], p.size[1], p.gap],
            grains,
        }
    }

    /// Number of resting grains.
    pub fn resting_count(&self) -> usize {
        self.grains.iter().filter(|g| g.resting).count()
    }

    /// Writes the state CSV (format in the module docs) to `out`.
    ///
    /// `x` and `y` are wrapped into `[0, Lx)` and `[0, Ly)`. A resting grain
    /// is written with `z = radius` and zero velocity exactly, which is what
    /// makes the init-file reader put it at rest; a flier is written as it
    /// is (a flier with exactly `z = radius` and zero velocity, which only
    /// happens at its lift-off instant, is read back as resting and lifts
    /// off again at once).
    pub fn write_csv<W: Write>(&self, mut out: W) -> Result<()> {
        let mut buf: Vec<u8> = Vec::with_capacity(200 + 120 * self.grains.len());
        let [lx, ly, h] = self.cell;
        buf.extend_from_slice(b"# edgran state\n# time = ");
        write_float(&mut buf, self.time);
        buf.extend_from_slice(b"\n# field = ");
        write_float(&mut buf, self.field);
        buf.extend_from_slice(b"\n# box = ");
        for (k, l) in [lx, ly, h].into_iter().enumerate() {
            if k > 0 {
                buf.push(b' ');
            }
            write_float(&mut buf, l);
        }
        let _ = write!(
            buf,
            "\n# grains = {}\n# resting = {}\n",
            self.grains.len(),
            self.resting_count()
        );
        buf.extend_from_slice(STATE_COLUMNS.join(",").as_bytes());
        buf.push(b'\n');
        for g in &self.grains {
            let (z, v) = if g.resting {
                (g.radius, Vector3::zeros())
            } else {
                (g.position.z, g.velocity)
            };
            let values = [
                wrap(g.position.x, lx),
                wrap(g.position.y, ly),
                z,
                v.x,
                v.y,
                v.z,
                g.radius,
                g.charge,
            ];
            for (k, x) in values.into_iter().enumerate() {
                if k > 0 {
                    buf.push(b',');
                }
                write_float(&mut buf, x);
            }
            buf.push(b'\n');
        }
        out.write_all(&buf)
            .and_then(|()| out.flush())
            .map_err(|e| Error::Output(format!("state CSV: {e}")))
    }

    /// Writes the state CSV to the file `path` (created or replaced).
    pub fn write_csv_file(&self, path: &Path) -> Result<()> {
        let file = std::fs::File::create(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        self.write_csv(std::io::BufWriter::new(file))
            .map_err(|e| match e {
                Error::Output(m) => Error::Output(format!("{}: {m}", path.display())),
                other => other,
            })
    }

    /// Reads a state CSV that has its `time`, `field` and `box` lines.
    pub fn read_csv_file(path: &Path) -> Result<State> {
        read_state_csv(path)?.into_state().ok_or_else(|| Error::InitFile {
            path: path.to_path_buf(),
            message: "not a complete state file: needs the lines `# time = ...`, `# field = ...` and `# box = Lx Ly H`".to_string(),
        })
    }
}

/// Reads the state CSV in the file `path` (see [`parse_state_csv`]).
pub fn read_state_csv(path: &Path) -> Result<StateFile> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_state_csv(&text, path)
}

/// Parses the text of a state CSV; `origin` names it in errors.
///
/// Accepts what [`State::write_csv`] writes and, more loosely, any init file
/// with a `radius` column: blank lines and `#` comments are skipped, except
/// that `# time = t`, `# field = E` and `# box = Lx Ly H` are read; the
/// first other line is the header, whose columns may come in any order
/// (`x, y, z, vx, vy, vz, radius` are required, `q` is optional with default
/// 0, other columns are ignored). A grain is resting when `z == radius`
/// within a relative `1e-12` and its velocity is zero, as for the init-file
/// reader.
pub fn parse_state_csv(text: &str, origin: &Path) -> Result<StateFile> {
    let err = |line: usize, message: String| Error::InitFile {
        path: origin.to_path_buf(),
        message: format!("line {line}: {message}"),
    };
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut file = StateFile {
        time: None,
        field: None,
        cell: None,
        grains: Vec::new(),
    };
    let mut index: Option<[Option<usize>; 8]> = None;
    let mut columns = 0;
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let l = raw.trim();
        if l.is_empty() {
            continue;
        }
        if let Some(comment) = l.strip_prefix('#') {
            read_header_comment(comment, &mut file).map_err(|m| err(line, m))?;
            continue;
        }
        let fields: Vec<&str> = l.split(',').map(|f| f.trim().trim_matches('"')).collect();
        let Some(index) = index else {
            index = Some(header_columns(&fields).map_err(|m| err(line, m))?);
            columns = fields.len();
            continue;
        };
        let grain = grain_row(&fields, &index, columns).map_err(|m| err(line, m))?;
        file.grains.push(grain);
    }
    if index.is_none() {
        return Err(Error::InitFile {
            path: origin.to_path_buf(),
            message: "empty file: expected the header x,y,z,vx,vy,vz,radius,q".to_string(),
        });
    }
    Ok(file)
}

/// Reads a `# key = value` comment of a state CSV into `file`: `time`,
/// `field` (one number each) and `box` (three positive sizes); other
/// comments are skipped. The error is the message for the line.
fn read_header_comment(comment: &str, file: &mut StateFile) -> std::result::Result<(), String> {
    let Some((key, value)) = comment.split_once('=') else {
        return Ok(());
    };
    let numbers = || -> std::result::Result<Vec<f64>, String> {
        value
            .split_whitespace()
            .map(|w| {
                w.parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| format!("not a finite number: `{w}`"))
            })
            .collect()
    };
    let key = key.trim();
    match key {
        "time" | "field" => {
            let v = numbers().map_err(|m| format!("`{key}`: {m}"))?;
            let [x] = v[..] else {
                return Err(format!("`{key}`: expected one number"));
            };
            if key == "time" {
                file.time = Some(x);
            } else {
                file.field = Some(x);
            }
        }
        "box" => {
            let v = numbers().map_err(|m| format!("`box`: {m}"))?;
            let [lx, ly, h] = v[..] else {
                return Err("`box`: expected three numbers Lx Ly H".into());
            };
            if !(lx > 0.0 && ly > 0.0 && h > 0.0) {
                return Err("`box`: sizes must be positive".into());
            }
            file.cell = Some([lx, ly, h]);
        }
        _ => {}
    }
    Ok(())
}

/// The field of each of [`STATE_COLUMNS`] in the header `fields` (the
/// first seven required, `q` optional). The error is the message for the
/// line.
fn header_columns(fields: &[&str]) -> std::result::Result<[Option<usize>; 8], String> {
    let mut found = [None; 8];
    for (k, name) in fields.iter().enumerate() {
        if let Some(c) = STATE_COLUMNS.iter().position(|c| c == name) {
            if found[c].is_some() {
                return Err(format!("bad header: duplicate column `{name}`"));
            }
            found[c] = Some(k);
        }
    }
    if let Some(c) = (0..7).find(|&c| found[c].is_none()) {
        return Err(format!(
            "bad header: missing column `{}` (expected x, y, z, vx, vy, vz, radius and optionally q)",
            STATE_COLUMNS[c]
        ));
    }
    Ok(found)
}

/// One grain from a data row of `columns` fields, read through the header's
/// `index`: finite numbers, a positive radius, resting when `z == radius`
/// within [`REST_SLACK`] and at rest. The error is the message for the line.
fn grain_row(
    fields: &[&str],
    index: &[Option<usize>; 8],
    columns: usize,
) -> std::result::Result<GrainState, String> {
    if fields.len() != columns {
        return Err(format!(
            "expected {columns} fields as in the header, found {}",
            fields.len()
        ));
    }
    let mut v = [0.0; 8];
    for (c, slot) in index.iter().enumerate() {
        let Some(k) = *slot else { continue };
        let text = fields[k];
        v[c] = text
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| {
                format!(
                    "column `{}`: not a finite number: `{text}`",
                    STATE_COLUMNS[c]
                )
            })?;
    }
    let [x, y, z, vx, vy, vz, radius, q] = v;
    if radius <= 0.0 {
        return Err(format!("radius must be positive, got {radius:?}"));
    }
    let velocity = Vector3::new(vx, vy, vz);
    let resting = (z - radius).abs() <= REST_SLACK * radius && velocity == Vector3::zeros();
    Ok(GrainState {
        position: Vector3::new(x, y, z),
        velocity,
        radius,
        charge: q,
        resting,
    })
}
