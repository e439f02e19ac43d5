//! The event stream written to a file that may fill up: after a write
//! error (a full disk, a lost mount) the file is cut back to its last
//! whole row, so that it stays valid CSV, and the error names the file.
//!
//! Owns that file's writer and its repair; the rows are
//! [`EventCsvWriter`]'s.

use super::EventCsvWriter;
use crate::error::{Error, Result};
use crate::model::events::{EventHandler, EventRecord};
use std::io::{BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// Bytes of buffer between the rows and the file.
const BUFFER: usize = 1 << 16;

/// The longest event row, bytes (twelve fields of at most 24 bytes).
const LONGEST_ROW: u64 = 512;

/// The event stream to the file `path` through the writer `W` (a
/// [`std::fs::File`], or in tests one that fails).
pub struct EventFile<W: Write> {
    csv: Option<EventCsvWriter<BufWriter<W>>>,
    path: PathBuf,
}

impl EventFile<std::fs::File> {
    /// Creates `path` and writes the header.
    pub fn create(path: &Path) -> Result<Self> {
        let file = std::fs::File::create(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::new(file, path)
    }
}

impl<W: Write> EventFile<W> {
    /// The event stream through `out`, which writes the file `path`.
    pub fn new(out: W, path: &Path) -> Result<Self> {
        let mut file = EventFile {
            csv: None,
            path: path.to_path_buf(),
        };
        match EventCsvWriter::new(BufWriter::with_capacity(BUFFER, out)) {
            Ok(csv) => file.csv = Some(csv),
            Err(e) => return Err(file.failed(e)),
        }
        Ok(file)
    }

    /// Flushes every row written so far.
    pub fn flush(&mut self) -> Result<()> {
        match self.csv.as_mut().map(EventCsvWriter::flush) {
            None | Some(Ok(())) => Ok(()),
            Some(Err(e)) => Err(self.failed(e)),
        }
    }

    /// After the write error `e`: the buffer is dropped unwritten, the file
    /// cut back to its last whole row, and the error names the file.
    #[cold]
    fn failed(&mut self, e: Error) -> Error {
        if let Some(csv) = self.csv.take() {
            // (`into_parts` gives the buffer back without writing it.)
            drop(csv.into_inner().into_parts());
        }
        let reason = match e {
            Error::Output(reason) => reason,
            other => other.to_string(),
        };
        let kept = match end_on_whole_row(&self.path) {
            Ok(len) => format!("the file ends on its last whole row ({len} bytes)"),
            Err(cut) => format!("cutting it back to its last whole row failed too: {cut}"),
        };
        Error::Output(format!(
            "{}: writing the event stream failed: {reason}; {kept}",
            self.path.display()
        ))
    }
}

impl<W: Write> EventHandler for EventFile<W> {
    fn on_event(&mut self, e: &EventRecord) -> Result<()> {
        let Some(csv) = self.csv.as_mut() else {
            return Err(Error::Output(format!(
                "{}: the event stream already failed",
                self.path.display()
            )));
        };
        match csv.on_event(e) {
            Ok(()) => Ok(()),
            Err(err) => Err(self.failed(err)),
        }
    }
}

/// Cuts the regular file `path` after its last newline (rows end in one)
/// and returns its new length.
pub fn end_on_whole_row(path: &Path) -> std::io::Result<u64> {
    let mut file = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(path)?;
    let meta = file.metadata()?;
    if !meta.is_file() {
        // A device or a pipe: nothing to cut (and reading it may not end).
        return Err(std::io::Error::other("not a regular file, left as it is"));
    }
    let len = meta.len();
    let from = len.saturating_sub(LONGEST_ROW);
    file.seek(SeekFrom::Start(from))?;
    let mut tail = Vec::with_capacity((len - from) as usize);
    file.read_to_end(&mut tail)?;
    let keep = match tail.iter().rposition(|&b| b == b'\n') {
        Some(k) => from + k as u64 + 1,
        None => 0,
    };
    if keep < len {
        file.set_len(keep)?;
        file.sync_all()?;
    }
    Ok(keep)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::events::EventKind;
    use nalgebra::Vector3;

    /// A file that takes `left` more bytes, then fails as a full disk.
    struct FillsUp {
        file: std::fs::File,
        left: usize,
    }

    impl Write for FillsUp {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if self.left == 0 {
                return Err(std::io::Error::from_raw_os_error(28)); // ENOSPC
            }
            let n = buf.len().min(self.left);
            self.left -= n;
            self.file.write(&buf[..n])
        }
        fn flush(&mut self) -> std::io::Result<()> {
            self.file.flush()
        }
    }

    fn record(k: usize) -> EventRecord {
        EventRecord {
            time: 1e-3 * k as f64 + 1.0 / 3.0,
            kind: EventKind::Bottom,
            grain: k,
            partner: None,
            position: Vector3::new(1.0 / 7.0, 2.0 / 7.0, 17.5e-6),
            velocity: Vector3::new(-0.1 / 3.0, 0.2, 1.0 / 9.0),
            charge: -1.0e-14 / 3.0,
            normal_speed: 0.3,
            impulse: 0.0,
            charge_delivered: 0.0,
            mass: 1e-10,
            contact_distance: 0.0,
        }
    }

    #[test]
    fn a_full_disk_leaves_whole_rows_and_names_the_file() {
        let dir = std::env::temp_dir().join(format!("edgran-event-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // The disk fills at every byte count across a few buffers' worth
        // of rows (a row is about 200 bytes; the buffer 64 KiB).
        for (n, left) in [1usize, 40, 100_000, 150_001, 200_017]
            .into_iter()
            .enumerate()
        {
            let path = dir.join(format!("events{n}.csv"));
            let out = FillsUp {
                file: std::fs::File::create(&path).unwrap(),
                left,
            };
            let mut events = EventFile::new(out, &path);
            let err = match &mut events {
                Err(e) => e.to_string(),
                Ok(w) => (0..10_000)
                    .map(|k| w.on_event(&record(k)))
                    .find_map(|r| r.err())
                    .or_else(|| w.flush().err())
                    .expect("the disk fills")
                    .to_string(),
            };
            assert!(err.contains(&path.display().to_string()), "{err}");
            assert!(err.contains("os error 28"), "{err}");
            let text = std::fs::read_to_string(&path).unwrap();
            assert!(text.is_empty() || text.ends_with('\n'), "{left}: {text:?}");
            assert!(text.len() <= left);
            // Every row whole: header, then rows of 12 fields.
            for (k, line) in text.lines().enumerate() {
                let fields = line.split(',').count();
                assert_eq!(fields, 12, "{left}: row {k}: {line}");
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
