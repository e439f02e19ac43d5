//! The results file of a sweep: its heading, one row per run, the reorder
//! buffer that writes rows in run order, and the merge of shard files.
//!
//! Owns the file format (docs/commands.md, "Sweeps"):
//!
//! ```text
//! # edgran sweep
//! # scene: data/scenes/x.toml
//! # set: run.duration=0.5
//! # vary: field.amplitude=2e5:3e5:5
//! # seeds: 2
//! # runs: 10
//! # scene content: 3f5a0c1d2e4b6a79
//! run,replica,seed,field.amplitude,gas_fraction,clusters,mean_radius,current,collisions_per_grain_per_second,events
//! 0,0,8846209437225779911,200000.0,0.0,0,0.0,0.0,0.0,0
//! ```
//!
//! The comment lines describe the whole sweep, never the shard, so every
//! shard of a sweep has the same heading and the merged file is exactly the
//! unsharded one. Floats are in shortest round-trip form; nothing in the
//! file depends on the machine, the thread count or the wall clock.

use super::grid::PlannedRun;
use super::measure::RunMeasurement;
use crate::error::{Error, Result};
use crate::output::write_float;
use std::collections::BTreeMap;
use std::io::Write;

/// The result columns, after `run,replica,seed` and the varied keys.
pub const RESULT_COLUMNS: [&str; 6] = [
    "gas_fraction",
    "clusters",
    "mean_radius",
    "current",
    "collisions_per_grain_per_second",
    "events",
];

/// What a results file says about its sweep.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SweepDescription {
    /// The scene file as given on the command line.
    pub scene: String,
    /// The `--set` overrides, in order (`--duration T` is `run.duration=T`).
    pub sets: Vec<String>,
    /// The `--vary` specifications, in order.
    pub varies: Vec<String>,
    /// The varied keys, in order (the parameter columns).
    pub keys: Vec<String>,
    /// Seeds per grid point.
    pub seeds: usize,
    /// Runs of the whole sweep.
    pub runs: usize,
    /// A hash of the scene's content after `sets` ([`scene_content_hash`]),
    /// so that shards run from an edited scene file do not merge.
    pub content: u64,
}

/// The 64-bit FNV-1a hash of `bytes`, continuing from `hash`.
fn fnv1a(hash: u64, bytes: &[u8]) -> u64 {
    bytes.iter().fold(hash, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// A hash of what a scene says, independent of where its file lies: every
/// key after the overrides (as JSON, floats in round-trip form) and, with
/// `grains.init = "file"`, the init file's bytes.
pub fn scene_content_hash(scene: &crate::scene::Scene) -> Result<u64> {
    let text = serde_json::to_string(scene).map_err(|e| Error::Output(e.to_string()))?;
    let mut hash = fnv1a(0xcbf2_9ce4_8422_2325, text.as_bytes());
    if let (crate::scene::Init::File, Some(file)) = (scene.grains.init, &scene.grains.file) {
        let path = scene.base_dir.join(file);
        let bytes = std::fs::read(&path).map_err(|source| Error::Io { path, source })?;
        hash = fnv1a(hash, &bytes);
    }
    Ok(hash)
}

/// `text` as one CSV field, quoted when it has to be.
fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// `text` on one line, for a comment.
fn one_line(text: &str) -> String {
    text.replace(['\n', '\r'], " ")
}

impl SweepDescription {
    /// The comment lines and the column header, each ending in a newline.
    pub fn heading(&self) -> String {
        let mut s = String::from("# edgran sweep\n");
        s.push_str(&format!("# scene: {}\n", one_line(&self.scene)));
        for set in &self.sets {
            s.push_str(&format!("# set: {}\n", one_line(set)));
        }
        for vary in &self.varies {
            s.push_str(&format!("# vary: {}\n", one_line(vary)));
        }
        s.push_str(&format!("# seeds: {}\n# runs: {}\n", self.seeds, self.runs));
        s.push_str(&format!("# scene content: {:016x}\n", self.content));
        let columns: Vec<String> = ["run", "replica", "seed"]
            .iter()
            .map(|c| c.to_string())
            .chain(self.keys.iter().map(|k| csv_field(k)))
            .chain(RESULT_COLUMNS.iter().map(|c| c.to_string()))
            .collect();
        s.push_str(&columns.join(","));
        s.push('\n');
        s
    }
}

/// The row of one run: index, replica, seed, the varied values (as given
/// to `--set`), then the measurement.
pub fn results_row(run: &PlannedRun, seed: u64, values: &[&str], m: &RunMeasurement) -> Vec<u8> {
    let mut r = Vec::with_capacity(160);
    let _ = write!(r, "{},{},{seed}", run.index, run.replica);
    for v in values {
        let _ = write!(r, ",{}", csv_field(v));
    }
    r.push(b',');
    write_float(&mut r, m.gas_fraction);
    let _ = write!(r, ",{},", m.clusters);
    write_float(&mut r, m.mean_radius);
    r.push(b',');
    write_float(&mut r, m.current);
    r.push(b',');
    write_float(&mut r, m.collisions_per_grain_per_second);
    let _ = writeln!(r, ",{}", m.events);
    r
}

/// Writes rows in order as they become ready: row `n` is written (and
/// flushed) once rows `0..n` are, so an interrupted sweep leaves a valid
/// prefix.
pub struct RowOrder<W: Write> {
    out: W,
    next: usize,
    waiting: BTreeMap<usize, Vec<u8>>,
}

impl<W: Write> RowOrder<W> {
    /// Writes `heading` and waits for row 0.
    pub fn new(mut out: W, heading: &str) -> Result<Self> {
        out.write_all(heading.as_bytes())
            .and_then(|_| out.flush())
            .map_err(|e| Error::Output(e.to_string()))?;
        Ok(RowOrder {
            out,
            next: 0,
            waiting: BTreeMap::new(),
        })
    }

    /// Adds row number `position` (0 for the first row of this file) and
    /// writes every row that is now next in line.
    pub fn add(&mut self, position: usize, row: Vec<u8>) -> Result<()> {
        self.waiting.insert(position, row);
        let mut wrote = false;
        while let Some(row) = self.waiting.remove(&self.next) {
            self.out
                .write_all(&row)
                .map_err(|e| Error::Output(e.to_string()))?;
            self.next += 1;
            wrote = true;
        }
        if wrote {
            self.out.flush().map_err(|e| Error::Output(e.to_string()))?;
        }
        Ok(())
    }

    /// Rows written so far.
    pub fn written(&self) -> usize {
        self.next
    }
}

/// A results file read back: heading, run count, and the rows by line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ResultsFile {
    /// Comment lines and column header, as in the file.
    pub heading: String,
    /// Runs of the whole sweep (`# runs:`).
    pub runs: usize,
    /// `(line number, run index, row text with its newline)`, in file order.
    pub rows: Vec<(usize, usize, String)>,
}

/// Reads a results file. `origin` names it in errors.
pub fn parse_results(text: &str, origin: &str) -> Result<ResultsFile> {
    let error =
        |line: usize, reason: String| Error::Scene(format!("{origin}: line {line}: {reason}"));
    let mut heading = String::new();
    let mut runs = None;
    let mut columns = None;
    let mut rows = Vec::new();
    for (k, line) in text.split_inclusive('\n').enumerate() {
        let number = k + 1;
        if !line.ends_with('\n') {
            return Err(error(
                number,
                "the last row is incomplete (no newline): was the sweep killed while writing?"
                    .into(),
            ));
        }
        let Some(columns) = columns else {
            heading.push_str(line);
            if let Some(count) = line.strip_prefix("# runs: ") {
                runs = Some(
                    count
                        .trim()
                        .parse::<usize>()
                        .map_err(|_| error(number, format!("bad run count `{}`", count.trim())))?,
                );
            } else if !line.starts_with('#') {
                if !line.starts_with("run,replica,seed,") {
                    return Err(error(
                        number,
                        "expected the header `run,replica,seed,...` of an edgran sweep".into(),
                    ));
                }
                columns = Some(record_len(line));
            }
            continue;
        };
        let fields = record_len(line);
        if fields != columns {
            return Err(error(
                number,
                format!("{fields} fields, the header has {columns}"),
            ));
        }
        let first = line.split(',').next().unwrap_or("");
        let run: usize = first
            .parse()
            .map_err(|_| error(number, format!("run index `{first}` is not a whole number")))?;
        rows.push((number, run, line.to_string()));
    }
    let runs = runs.ok_or_else(|| {
        Error::Scene(format!(
            "{origin}: no `# runs:` line: not the results of edgran sweep"
        ))
    })?;
    if columns.is_none() {
        return Err(Error::Scene(format!("{origin}: no column header")));
    }
    if let Some((line, run, _)) = rows.iter().find(|r| r.1 >= runs) {
        return Err(error(
            *line,
            format!("run {run} is out of range: the sweep has {runs} runs"),
        ));
    }
    Ok(ResultsFile {
        heading,
        runs,
        rows,
    })
}

/// Number of fields of one CSV line (quotes respected).
fn record_len(line: &str) -> usize {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(line.as_bytes());
    reader
        .records()
        .next()
        .and_then(|r| r.ok())
        .map_or(0, |r| r.len())
}

/// Joins the results files of the shards of one sweep, `(name, text)`,
/// into the file the unsharded sweep writes. Headings must agree, and every
/// run of the sweep must be in exactly one file.
pub fn merge_results(files: &[(String, String)]) -> Result<String> {
    let Some((first_name, _)) = files.first() else {
        return Err(Error::Scene("merge: no files given".into()));
    };
    let parsed: Vec<ResultsFile> = files
        .iter()
        .map(|(name, text)| parse_results(text, name))
        .collect::<Result<_>>()?;
    let reference = &parsed[0];
    for ((name, _), file) in files.iter().zip(&parsed).skip(1) {
        if file.heading != reference.heading {
            let (line, ours, theirs) = file
                .heading
                .lines()
                .zip(reference.heading.lines().chain(std::iter::repeat("")))
                .enumerate()
                .find(|(_, (a, b))| a != b)
                .map(|(k, (a, b))| (k + 1, a, b))
                .unwrap_or((reference.heading.lines().count() + 1, "", ""));
            return Err(Error::Scene(format!(
                "{name}: line {line}: heading differs from {first_name}: `{ours}` here, `{theirs}` there (not shards of the same sweep)"
            )));
        }
    }
    // Where each run was found: (file, line, row).
    let mut found: Vec<Option<(usize, usize, &str)>> = vec![None; reference.runs];
    for (f, file) in parsed.iter().enumerate() {
        for (line, run, row) in &file.rows {
            let (line, run) = (*line, *run);
            if let Some((g, other_line, _)) = found[run] {
                return Err(Error::Scene(format!(
                    "{}: line {line}: run {run} is also in {} (line {other_line})",
                    files[f].0, files[g].0
                )));
            }
            found[run] = Some((f, line, row));
        }
    }
    let missing: Vec<usize> = (0..reference.runs)
        .filter(|&run| found[run].is_none())
        .collect();
    if let Some(&run) = missing.first() {
        let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
        return Err(Error::Scene(format!(
            "run {run} is in none of {} ({} of {} runs missing{})",
            names.join(", "),
            missing.len(),
            reference.runs,
            if missing.len() > 1 {
                format!(
                    ": {}{}",
                    missing
                        .iter()
                        .take(10)
                        .map(usize::to_string)
                        .collect::<Vec<_>>()
                        .join(", "),
                    if missing.len() > 10 { ", ..." } else { "" }
                )
            } else {
                String::new()
            }
        )));
    }
    let mut out = reference.heading.clone();
    for (_, _, row) in found.into_iter().flatten() {
        out.push_str(row);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_written_in_order() {
        let mut order = RowOrder::new(Vec::new(), "h\n").unwrap();
        order.add(1, b"b\n".to_vec()).unwrap();
        assert_eq!(order.written(), 0);
        assert_eq!(order.out, b"h\n");
        order.add(0, b"a\n".to_vec()).unwrap();
        order.add(3, b"d\n".to_vec()).unwrap();
        assert_eq!(order.written(), 2);
        assert_eq!(order.out, b"h\na\nb\n");
    }

    #[test]
    fn values_are_quoted_when_needed() {
        assert_eq!(csv_field("gas"), "gas");
        assert_eq!(csv_field("\"gas\""), "\"\"\"gas\"\"\"");
        assert_eq!(record_len("1,\"a,b\",3\n"), 3);
    }
}
