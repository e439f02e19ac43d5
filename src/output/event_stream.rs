//! Where the event stream goes and what it keeps: a file (plain CSV, or
//! compressed by its name: `.gz` gzip, `.zst` Zstandard), standard output,
//! or nowhere; and the rows kept by kind and by grain (`--kinds`,
//! `--grains`).
//!
//! Owns the file formats of `--events` and the row filter; the row text
//! itself belongs to `events_csv`. Nothing here changes a run: a filtered
//! or compressed stream holds the same bytes, once decompressed, as the
//! rows of the plain stream it keeps.

use super::EventCsvWriter;
use crate::error::{Error, Result};
use crate::model::events::{EventHandler, EventKind, EventRecord};
use std::fs::File;
use std::io::{BufWriter, Stdout, Write};
use std::path::{Path, PathBuf};

/// Which rows of the event stream are written.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EventFilter {
    /// The kinds kept (`None`: every kind).
    kinds: Option<[bool; 5]>,
    /// The grains kept, as sorted disjoint inclusive ranges of indices
    /// (`None`: every grain). A row is kept when its grain `i` is in them
    /// (a collision's row of the partner `j` is kept for `j`).
    grains: Option<Vec<(usize, usize)>>,
}

impl EventFilter {
    /// Keeps every row.
    pub fn all() -> EventFilter {
        EventFilter::default()
    }

    /// Whether every row is kept.
    pub fn keeps_everything(&self) -> bool {
        self.kinds.is_none() && self.grains.is_none()
    }

    /// The filter of `--kinds` (comma-separated kind names, e.g.
    /// `liftoff,top`) and `--grains` (comma-separated indices and inclusive
    /// ranges, e.g. `0-99,200`), for a run of `grain_count` grains. Errors
    /// name the option and the bad item.
    pub fn parse(kinds: Option<&str>, grains: Option<&str>, grain_count: usize) -> Result<Self> {
        let kinds = kinds.map(parse_kinds).transpose()?;
        let grains = grains
            .map(|text| parse_grains(text, grain_count))
            .transpose()?;
        Ok(EventFilter { kinds, grains })
    }

    /// Whether the row `e` is kept.
    #[inline]
    pub fn keeps(&self, e: &EventRecord) -> bool {
        if let Some(kinds) = &self.kinds {
            if !kinds[e.kind.index()] {
                return false;
            }
        }
        match &self.grains {
            None => true,
            Some(ranges) => {
                // The last range starting at or before the grain.
                let k = ranges.partition_point(|&(lo, _)| lo <= e.grain);
                k > 0 && e.grain <= ranges[k - 1].1
            }
        }
    }
}

fn parse_kinds(text: &str) -> Result<[bool; 5]> {
    let mut keep = [false; 5];
    for item in text.split(',').map(str::trim) {
        let kind = EventKind::ALL
            .into_iter()
            .find(|k| k.name() == item)
            .ok_or_else(|| {
                let names: Vec<&str> = EventKind::ALL.iter().map(|k| k.name()).collect();
                Error::Input(format!(
                    "--kinds: unknown event kind `{item}` (the kinds are {})",
                    names.join(", ")
                ))
            })?;
        keep[kind.index()] = true;
    }
    Ok(keep)
}

fn parse_grains(text: &str, grain_count: usize) -> Result<Vec<(usize, usize)>> {
    let bad = |item: &str, why: String| Error::Input(format!("--grains: `{item}`: {why}"));
    let index = |item: &str, s: &str| -> Result<usize> {
        let i: usize = s.trim().parse().map_err(|_| {
            bad(
                item,
                "expected a grain index (from 0) or a range such as 0-99".into(),
            )
        })?;
        if i >= grain_count {
            return Err(bad(
                item,
                format!(
                    "grain {i} does not exist (the run has {}, 0 to {})",
                    super::counted(grain_count as u64, "grain"),
                    grain_count.saturating_sub(1)
                ),
            ));
        }
        Ok(i)
    };
    let mut ranges = Vec::new();
    for item in text.split(',').map(str::trim) {
        let range = match item.split_once('-') {
            Some((lo, hi)) => (index(item, lo)?, index(item, hi)?),
            None => {
                let i = index(item, item)?;
                (i, i)
            }
        };
        if range.0 > range.1 {
            return Err(bad(item, "the range runs backwards".into()));
        }
        ranges.push(range);
    }
    ranges.sort_unstable();
    let mut merged: Vec<(usize, usize)> = Vec::with_capacity(ranges.len());
    for (lo, hi) in ranges {
        match merged.last_mut() {
            Some(last) if lo <= last.1 + 1 => last.1 = last.1.max(hi),
            _ => merged.push((lo, hi)),
        }
    }
    Ok(merged)
}

/// How an event file is written, from its name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Compression {
    /// Plain CSV.
    None,
    /// gzip (`.gz`), at flate2's fast level 1.
    Gzip,
    /// Zstandard (`.zst`), at zstd's default level 3.
    Zstd,
}

impl Compression {
    /// The compression that the extension of `path` names: `.gz` gzip,
    /// `.zst` Zstandard, anything else none. pandas' `read_csv` infers
    /// the same from the name.
    pub fn from_path(path: &Path) -> Compression {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("gz") => Compression::Gzip,
            Some("zst") => Compression::Zstd,
            _ => Compression::None,
        }
    }
}

/// A plain stream above this many bytes gets a warning.
pub const LARGE_STREAM_BYTES: f64 = 1e9;

/// The writer a file stream goes through.
enum Encoder {
    Plain(BufWriter<File>),
    Gzip(flate2::write::GzEncoder<BufWriter<File>>),
    Zstd(zstd::stream::write::Encoder<'static, BufWriter<File>>),
}

impl Write for Encoder {
    #[inline]
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self {
            Encoder::Plain(w) => w.write(buf),
            Encoder::Gzip(w) => w.write(buf),
            Encoder::Zstd(w) => w.write(buf),
        }
    }

    #[inline]
    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        match self {
            Encoder::Plain(w) => w.write_all(buf),
            Encoder::Gzip(w) => w.write_all(buf),
            Encoder::Zstd(w) => w.write_all(buf),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match self {
            Encoder::Plain(w) => w.flush(),
            Encoder::Gzip(w) => w.flush(),
            Encoder::Zstd(w) => w.flush(),
        }
    }
}

impl Encoder {
    /// Writes the compressed stream's end (gzip trailer, zstd end frame)
    /// and flushes the file.
    fn finish(self) -> std::io::Result<()> {
        match self {
            Encoder::Plain(mut w) => w.flush(),
            Encoder::Gzip(w) => w.finish()?.flush(),
            Encoder::Zstd(w) => w.finish()?.flush(),
        }
    }
}

/// A file stream: its rows, and what is needed to warn that it grows
/// large.
struct FileStream {
    writer: EventCsvWriter<Encoder>,
    path: PathBuf,
    compression: Compression,
    /// The run's simulated duration, s, for the size estimate.
    duration: f64,
    warned: bool,
}

/// Where the event stream of a run goes: nowhere, a file, or standard
/// output; rows pass the filter first.
pub struct EventSink {
    target: Target,
    filter: EventFilter,
}

enum Target {
    None,
    File(Box<FileStream>),
    Stdout(EventCsvWriter<BufWriter<Stdout>>),
}

impl EventSink {
    /// No stream.
    pub fn none() -> EventSink {
        EventSink {
            target: Target::None,
            filter: EventFilter::all(),
        }
    }

    /// The stream of `--events PATH` (`-`: standard output) keeping the
    /// rows `filter` keeps, for a run of `duration` simulated seconds (the
    /// size estimate of a plain file). The header is written at once.
    pub fn open(path: &Path, filter: EventFilter, duration: f64) -> Result<EventSink> {
        let target = if path.as_os_str() == "-" {
            Target::Stdout(EventCsvWriter::new(BufWriter::with_capacity(
                1 << 16,
                std::io::stdout(),
            ))?)
        } else {
            let file = File::create(path).map_err(|e| Error::Io {
                path: path.to_path_buf(),
                source: e,
            })?;
            let file = BufWriter::with_capacity(1 << 16, file);
            let compression = Compression::from_path(path);
            let encoder = match compression {
                Compression::None => Encoder::Plain(file),
                Compression::Gzip => Encoder::Gzip(flate2::write::GzEncoder::new(
                    file,
                    flate2::Compression::fast(),
                )),
                Compression::Zstd => Encoder::Zstd(
                    zstd::stream::write::Encoder::new(file, 3)
                        .map_err(|e| Error::Output(format!("{}: {e}", path.display())))?,
                ),
            };
            Target::File(Box::new(FileStream {
                writer: EventCsvWriter::new(encoder)?,
                path: path.to_path_buf(),
                compression,
                duration,
                warned: false,
            }))
        };
        Ok(EventSink { target, filter })
    }

    /// Rows written so far.
    pub fn rows(&self) -> u64 {
        match &self.target {
            Target::None => 0,
            Target::File(f) => f.writer.rows(),
            Target::Stdout(w) => w.rows(),
        }
    }

    /// Flushes what was written so far (a compressed file stays
    /// incomplete until [`EventSink::finish`]).
    pub fn flush(&mut self) -> Result<()> {
        let flushed = match &mut self.target {
            Target::None => Ok(()),
            Target::File(f) => f.writer.flush(),
            Target::Stdout(w) => w.flush(),
        };
        flushed.map_err(|e| self.failed(e))
    }

    /// After the write error `e` on a file: a plain file's buffer is
    /// dropped unwritten and the file cut back to its last whole row, so
    /// that it stays valid CSV (a full disk, a lost mount); the stream
    /// ends, and the error names the file.
    #[cold]
    fn failed(&mut self, e: Error) -> Error {
        let Target::File(f) = std::mem::replace(&mut self.target, Target::None) else {
            return e;
        };
        let path = f.path.clone();
        let reason = match e {
            Error::Output(reason) => reason,
            other => other.to_string(),
        };
        let kept = match f.writer.into_inner() {
            Encoder::Plain(w) => {
                // (`into_parts` gives the buffer back without writing it.)
                drop(w.into_parts());
                match super::end_on_whole_row(&path) {
                    Ok(len) => format!("; the file ends on its last whole row ({len} bytes)"),
                    Err(cut) => {
                        format!("; cutting it back to its last whole row failed too: {cut}")
                    }
                }
            }
            _ => "; a compressed stream cut short cannot be read to its end".to_string(),
        };
        Error::Output(format!(
            "{}: writing the event stream failed: {reason}{kept}",
            path.display()
        ))
    }

    /// Ends the stream: flushes it and, for a compressed file, writes the
    /// end of the compressed data, so that the file is complete.
    pub fn finish(self) -> Result<()> {
        match self.target {
            Target::None => Ok(()),
            Target::Stdout(mut w) => w.flush(),
            Target::File(f) => {
                let path = f.path;
                f.writer
                    .into_inner()
                    .finish()
                    .map_err(|e| Error::Output(format!("{}: {e}", path.display())))
            }
        }
    }
}

impl FileStream {
    /// Warns once on stderr when a plain file will be larger than
    /// [`LARGE_STREAM_BYTES`] at the end of the run: the bytes so far over
    /// the simulated time so far, times the duration. Checked when the
    /// row count reaches a power of two from 2^16 on.
    fn check_size(&mut self, time: f64) {
        let rows = self.writer.rows();
        if self.warned
            || self.compression != Compression::None
            || rows < 1 << 16
            || !rows.is_power_of_two()
            || time <= 0.0
        {
            return;
        }
        let bytes = self.writer.bytes() as f64;
        let estimate = bytes / time * self.duration;
        if estimate > LARGE_STREAM_BYTES {
            self.warned = true;
            eprintln!(
                "warning: the event stream {} will be about {:.1} GB ({:.0} rows per simulated second so far, {:.0} bytes a row, {} s); keep fewer rows with --kinds or --grains, or compress it with a .csv.zst or .csv.gz name",
                self.path.display(),
                estimate / 1e9,
                rows as f64 / time,
                bytes / rows as f64,
                self.duration
            );
        }
    }
}

impl EventHandler for EventSink {
    #[inline]
    fn on_event(&mut self, e: &EventRecord) -> Result<()> {
        if !self.filter.keeps(e) {
            return Ok(());
        }
        match &mut self.target {
            Target::None => Ok(()),
            Target::File(f) => match f.writer.on_event(e) {
                Ok(()) => {
                    f.check_size(e.time);
                    Ok(())
                }
                Err(err) => Err(self.failed(err)),
            },
            Target::Stdout(w) => w.on_event(e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grain_ranges_merge_and_bound() {
        let f = EventFilter::parse(None, Some("5-9, 0-2,3,4,20"), 30).unwrap();
        assert_eq!(f.grains, Some(vec![(0, 9), (20, 20)]));
        for bad in ["30", "4-2", "a", "1-", "-3"] {
            let e = EventFilter::parse(None, Some(bad), 30).unwrap_err();
            assert!(e.to_string().contains("--grains"), "{bad}: {e}");
        }
    }

    #[test]
    fn unknown_kind_is_named() {
        let e = EventFilter::parse(Some("liftoff,landing"), None, 1).unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("landing") && text.contains("settle"),
            "{text}"
        );
    }

    fn record(time: f64) -> EventRecord {
        let zero = nalgebra::Vector3::zeros();
        EventRecord {
            time,
            kind: EventKind::Bottom,
            grain: 7,
            partner: None,
            position: zero,
            velocity: zero,
            charge: 1e-15,
            normal_speed: 0.01,
            impulse: 0.0,
            charge_delivered: 0.0,
            mass: 1e-10,
            contact_distance: 0.0,
        }
    }

    /// 2^16 rows in 1 ms of a 1000 s run: a plain file of some 10 GB,
    /// which warns; the same rows compressed, or in a run short enough,
    /// do not.
    #[test]
    fn a_large_plain_stream_warns() {
        let dir = std::env::temp_dir().join(format!("edgran-warn-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let rows = 1u64 << 16;
        let warned = |name: &str, duration: f64| {
            let mut sink = EventSink::open(&dir.join(name), EventFilter::all(), duration).unwrap();
            for k in 0..rows {
                sink.on_event(&record(1e-3 * (k + 1) as f64 / rows as f64))
                    .unwrap();
            }
            let Target::File(f) = &sink.target else {
                panic!("a file")
            };
            let (warned, bytes) = (f.warned, f.writer.bytes());
            sink.finish().unwrap();
            (warned, bytes)
        };
        let (big, bytes) = warned("e.csv", 1e3);
        // The estimate the warning is about: bytes so far per simulated
        // second times the duration.
        assert!(bytes as f64 / 1e-3 * 1e3 > LARGE_STREAM_BYTES);
        assert!(big);
        assert!(!warned("e.csv.zst", 1e3).0);
        assert!(!warned("short.csv", 1e-3).0);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn compression_from_the_name() {
        assert_eq!(
            Compression::from_path(Path::new("a/e.csv.gz")),
            Compression::Gzip
        );
        assert_eq!(
            Compression::from_path(Path::new("e.csv.ZST")),
            Compression::Zstd
        );
        assert_eq!(
            Compression::from_path(Path::new("e.csv")),
            Compression::None
        );
    }
}
