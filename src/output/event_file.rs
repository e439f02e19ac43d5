//! The repair of an event file after a write error (a full disk, a lost
//! mount): the file is cut back to its last whole row, so that it stays
//! valid CSV. The writer that calls it, and names the file in its error,
//! is [`super::EventSink`].
//!
//! Owns that cut; it writes no rows.

use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

/// The longest event row, bytes (twelve fields of at most 24 bytes).
const LONGEST_ROW: u64 = 512;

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
