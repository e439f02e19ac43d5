//! The reader of initial-state CSV files (`grains.init = "file"`): one
//! grain a line, columns `x, y, z, vx, vy, vz` and optionally `radius`, `q`,
//! `density`, in any order.
//!
//! Owns the format and its checks, each error naming the file and the line:
//! the header, the fields of a row, a grain inside the cell and apart from
//! the others. It may not draw random numbers or fill in what the file
//! lacks beyond the scene's radius and density.

use super::config::Walls;
use super::grid::{Grid, OVERLAP_SLACK};
use super::{num, GrainInit, Scene};
use crate::error::{Error, Result};
use nalgebra::Vector3;
use std::path::{Path, PathBuf};

/// Relative slack on the `z` range of grains read from a file.
const Z_SLACK: f64 = 1e-12;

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

/// Where each column of [`INIT_COLUMNS`] stands in the header of an init
/// file.
struct Header {
    /// The field of each of [`INIT_COLUMNS`], when the file has it.
    index: [Option<usize>; 9],
    /// The fields of the six required columns.
    required: [usize; 6],
    /// The number of fields of every row.
    columns: usize,
}

/// The text of an init file: UTF-8, without a byte-order mark.
fn init_text(bytes: &[u8]) -> std::result::Result<&str, String> {
    let text = match std::str::from_utf8(bytes) {
        Ok(text) => text,
        Err(e) => {
            let line = bytes[..e.valid_up_to()]
                .iter()
                .filter(|b| **b == b'\n')
                .count()
                + 1;
            return Err(format!("line {line}: not valid UTF-8 text"));
        }
    };
    Ok(text.strip_prefix('\u{feff}').unwrap_or(text))
}

impl Header {
    /// The header on `header_line`, `text`: every column known, none twice, the
    /// first six present.
    fn parse(header_line: usize, text: &str) -> std::result::Result<Header, String> {
        let header =
            csv_fields(text).map_err(|m| format!("line {header_line}: bad header: {m}"))?;
        let mut index: [Option<usize>; 9] = [None; 9];
        for (i, name) in header.iter().enumerate() {
            match INIT_COLUMNS.iter().position(|c| c == name) {
                Some(k) if index[k].is_some() => {
                    return Err(format!(
                        "line {header_line}: bad header: duplicate column `{name}`"
                    ))
                }
                Some(k) => index[k] = Some(i),
                None => {
                    return Err(format!(
                        "line {header_line}: bad header: unknown column `{name}` (expected x, y, z, vx, vy, vz and optionally radius, q, density)"
                    ))
                }
            }
        }
        let mut required = [0usize; 6];
        for k in 0..6 {
            required[k] = index[k].ok_or_else(|| {
                format!(
                    "line {header_line}: bad header: missing column `{}` (expected x, y, z, vx, vy, vz and optionally radius, q, density)",
                    INIT_COLUMNS[k]
                )
            })?;
        }
        Ok(Header {
            index,
            required,
            columns: header.len(),
        })
    }
}

/// The number in field `i` of row `r` (on `line`), for column `k` of
/// [`INIT_COLUMNS`]: it must parse and be finite.
fn column_value(r: &[String], line: usize, k: usize, i: usize) -> std::result::Result<f64, String> {
    let text = r.get(i).map_or("", String::as_str);
    let name = INIT_COLUMNS[k];
    let v: f64 = text
        .parse()
        .map_err(|_| format!("line {line}: column `{name}`: not a number: `{text}`"))?;
    if !v.is_finite() {
        return Err(format!(
            "line {line}: column `{name}`: must be a finite number, got `{text}`"
        ));
    }
    Ok(v)
}

impl Scene {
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

    /// `init = "file"`: reads and checks the initial-state CSV.
    pub(super) fn read_init_file(&self) -> Result<Vec<GrainInit>> {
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
        let text = init_text(&bytes).map_err(err)?;
        // Numbered lines that are neither blank nor comments.
        let mut rows = text.split('\n').enumerate().filter_map(|(i, l)| {
            let l = l.trim();
            (!l.is_empty() && !l.starts_with('#')).then_some((i + 1, l))
        });
        let Some((header_line, header_text)) = rows.next() else {
            return Err(err(
                "empty file: expected the header x,y,z,vx,vy,vz".to_string()
            ));
        };
        let header = Header::parse(header_line, header_text).map_err(err)?;
        let mut grains: Vec<GrainInit> = Vec::new();
        let mut lines: Vec<usize> = Vec::new();
        let mut a_max: f64 = 0.0;
        for (line, row) in rows {
            let grain = self.init_grain(&header, line, row).map_err(err)?;
            a_max = a_max.max(grain.radius);
            grains.push(grain);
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
        self.check_init_overlaps(&grains, &lines, a_max, &path)?;
        Ok(grains)
    }

    /// The grain of one row, on `line`: the fields the header asks for, a
    /// positive radius and density, inside the cell.
    fn init_grain(
        &self,
        header: &Header,
        line: usize,
        row: &str,
    ) -> std::result::Result<GrainInit, String> {
        let r = csv_fields(row).map_err(|m| format!("line {line}: {m}"))?;
        let columns = header.columns;
        if r.len() != columns {
            return Err(format!(
                "line {line}: expected {columns} fields as in the header, found {}",
                r.len()
            ));
        }
        let value = |k: usize, i: usize| column_value(&r, line, k, i);
        let required = header.required;
        let mut v6 = [0.0; 6];
        for k in 0..6 {
            v6[k] = value(k, required[k])?;
        }
        let radius = match header.index[6] {
            Some(i) => value(6, i)?,
            None => self.grains.radius,
        };
        let charge = match header.index[7] {
            Some(i) => Some(value(7, i)?),
            None => None,
        };
        let density = match header.index[8] {
            Some(i) => value(8, i)?,
            None => self.grains.density,
        };
        if density <= 0.0 {
            return Err(format!(
                "line {line}: density must be positive, got {}",
                num(density)
            ));
        }
        if radius <= 0.0 {
            return Err(format!(
                "line {line}: radius must be positive, got {}",
                num(radius)
            ));
        }
        let [x, y, z, vx, vy, vz] = v6;
        let velocity = Vector3::new(vx, vy, vz);
        Ok(GrainInit {
            position: self.init_position(line, [x, y, z], radius, velocity)?,
            velocity,
            radius,
            density,
            charge,
        })
    }

    /// The centre of a grain of `radius` read on `line`, checked to lie in
    /// the cell; between plates a `z` within round-off of the range is
    /// clamped into it, and a grain at rest within round-off of the bottom
    /// plate is put on it.
    fn init_position(
        &self,
        line: usize,
        [x, y, mut z]: [f64; 3],
        radius: f64,
        velocity: Vector3<f64>,
    ) -> std::result::Result<Vector3<f64>, String> {
        let [lx, ly] = self.cell.size;
        let h = self.cell.gap;
        let plates = self.cell.walls == Walls::Plates;
        let d = 2.0 * radius;
        if d > lx || d > ly || (plates && d >= h) || (!plates && d > h) {
            return Err(format!(
                "line {line}: a grain of radius {} m does not fit in the cell",
                num(radius)
            ));
        }
        let out = |axis: &str, value: f64, range: String| {
            format!(
                "line {line}: grain out of the cell: {axis} = {} m outside {range}",
                num(value)
            )
        };
        if !(0.0..lx).contains(&x) {
            return Err(out("x", x, format!("[0, {}) m", num(lx))));
        }
        if !(0.0..ly).contains(&y) {
            return Err(out("y", y, format!("[0, {}) m", num(ly))));
        }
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
        Ok(Vector3::new(x, y, z))
    }

    /// Refuses grains of an init file that overlap (beyond round-off,
    /// `OVERLAP_SLACK`); `lines` are their lines in the file at `path`.
    fn check_init_overlaps(
        &self,
        grains: &[GrainInit],
        lines: &[usize],
        a_max: f64,
        path: &Path,
    ) -> Result<()> {
        let [lx, ly] = self.cell.size;
        let h = self.cell.gap;
        let plates = self.cell.walls == Walls::Plates;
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
                return Err(Error::InitFile {
                    path: path.to_path_buf(),
                    message: format!(
                        "line {}: grain overlaps the grain on line {} (centres {} m apart, radii sum {} m)",
                        lines[i],
                        lines[j],
                        num(d),
                        num(g.radius + grains[j].radius)
                    ),
                });
            }
            grid.insert(&g.position);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
