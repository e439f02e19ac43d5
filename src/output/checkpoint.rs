//! Checkpoint files (`edgran run --checkpoint`, `edgran resume`): the
//! framing of a run's saved state, written atomically and checked on
//! reading.
//!
//! # Format
//!
//! All integers little-endian:
//!
//! | bytes | content |
//! |---|---|
//! | 8 | the magic `EDGRANCK` |
//! | 4 | the format version, [`FORMAT_VERSION`] |
//! | 1 + n | the crate version (`n` bytes of text after its length) |
//! | 8 | the build id: a hash of the sources, the locked dependencies, the compiler, the target and the profile (`build.rs`) |
//! | 8 | the payload's length `p` |
//! | p | the payload (`cli/long_run.rs`): the length of the run's record (8 bytes), the record (postcard), the engine's state (postcard, `engine/saved_state.rs`) |
//! | 4 | CRC-32 (IEEE, `crc32fast`) of every byte before it |
//!
//! A file is refused, with the reason, when it is too short, does not
//! start with the magic, fails its checksum (corrupted or cut short), has
//! another format version, or was written by another crate version or
//! another build: a checkpoint resumes bit for bit only in the build that
//! wrote it, since any change of the engine may change its arithmetic.
//!
//! The file is written under a temporary name in the same folder, synced
//! to the disk, then renamed over the old checkpoint: a run killed while
//! writing leaves the previous checkpoint whole.
//!
//! Owns the framing; what the payload holds is the caller's.

use crate::error::{Error, Result};
use std::io::Write;
use std::path::Path;

/// The first bytes of every checkpoint.
pub const MAGIC: &[u8; 8] = b"EDGRANCK";
/// The version of the layout (raise it whenever a saved type changes).
pub const FORMAT_VERSION: u32 = 2;

/// The crate version of this build.
pub fn crate_version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

/// The build id of this build (see the module documentation).
pub fn build_id() -> u64 {
    u64::from_str_radix(env!("EDGRAN_BUILD_ID"), 16).unwrap_or(0)
}

/// The header before a payload of `len` bytes.
fn header(len: usize) -> Vec<u8> {
    let version = crate_version().as_bytes();
    let mut out = Vec::with_capacity(64);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.push(version.len() as u8);
    out.extend_from_slice(version);
    out.extend_from_slice(&build_id().to_le_bytes());
    out.extend_from_slice(&(len as u64).to_le_bytes());
    out
}

/// Writes the file of the payload made of `parts` (one after the other)
/// to `out`: header, parts, checksum. The parts are not copied (a large
/// run's state is hundreds of megabytes).
pub fn write_framed(out: &mut impl Write, parts: &[&[u8]]) -> std::io::Result<()> {
    let head = header(parts.iter().map(|p| p.len()).sum());
    let mut crc = crc32fast::Hasher::new();
    for part in std::iter::once(&head[..]).chain(parts.iter().copied()) {
        crc.update(part);
        out.write_all(part)?;
    }
    out.write_all(&crc.finalize().to_le_bytes())
}

/// The whole file for `payload`, framed and checksummed.
pub fn frame(payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(payload.len() + 64);
    write_framed(&mut out, &[payload]).expect("a vector takes every write");
    out
}

/// Writes the checkpoint of the payload made of `parts` to `path`
/// atomically (temporary name, fsync, rename).
pub fn write_checkpoint(path: &Path, parts: &[&[u8]]) -> Result<()> {
    super::replace_file(path, true, |out| {
        write_framed(out, parts).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })
    })
}

/// The payload of a checkpoint file's bytes, or why they are refused.
pub fn unframe(bytes: &[u8]) -> std::result::Result<&[u8], String> {
    if bytes.len() < MAGIC.len() + 4 || &bytes[..MAGIC.len()] != MAGIC {
        return Err("not an edgran checkpoint (no EDGRANCK magic)".into());
    }
    let (body, crc) = bytes.split_at(bytes.len() - 4);
    let stored = u32::from_le_bytes(crc.try_into().expect("4 bytes"));
    if crc32fast::hash(body) != stored {
        return Err("corrupted: its checksum does not match (changed or cut short)".into());
    }
    let mut at = MAGIC.len();
    let mut take = |n: usize| -> std::result::Result<&[u8], String> {
        let part = body
            .get(at..at + n)
            .ok_or_else(|| "corrupted: shorter than its header".to_string())?;
        at += n;
        Ok(part)
    };
    let format = u32::from_le_bytes(take(4)?.try_into().expect("4 bytes"));
    if format != FORMAT_VERSION {
        return Err(format!(
            "written in checkpoint format {format}, this build reads format {FORMAT_VERSION}"
        ));
    }
    let len = take(1)?[0] as usize;
    let version = String::from_utf8_lossy(take(len)?).into_owned();
    let build = u64::from_le_bytes(take(8)?.try_into().expect("8 bytes"));
    if version != crate_version() || build != build_id() {
        return Err(format!(
            "written by another build (edgran {version}, build {build:016x}; this is edgran {}, build {:016x}): a checkpoint resumes only in the build that wrote it",
            crate_version(),
            build_id()
        ));
    }
    let len = u64::from_le_bytes(take(8)?.try_into().expect("8 bytes")) as usize;
    let payload = take(len)?;
    if at != body.len() {
        return Err("corrupted: bytes after its payload".into());
    }
    Ok(payload)
}

/// A checkpoint file read and checked: its bytes, and where its payload
/// lies in them.
pub struct Checkpoint {
    bytes: Vec<u8>,
    payload: std::ops::Range<usize>,
}

impl Checkpoint {
    /// The payload.
    pub fn payload(&self) -> &[u8] {
        &self.bytes[self.payload.clone()]
    }
}

/// Reads the checkpoint at `path`; a refused file is an error naming it
/// and the reason.
pub fn read_checkpoint(path: &Path) -> Result<Checkpoint> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let payload = unframe(&bytes).map_err(|reason| Error::Checkpoint {
        path: path.to_path_buf(),
        reason,
    })?;
    let start = payload.as_ptr() as usize - bytes.as_ptr() as usize;
    let payload = start..start + payload.len();
    Ok(Checkpoint { bytes, payload })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_framed_payload_reads_back() {
        let payload = b"state of a run".to_vec();
        assert_eq!(unframe(&frame(&payload)).unwrap(), &payload[..]);
    }

    #[test]
    fn every_flipped_bit_is_refused() {
        let bytes = frame(b"some payload");
        for i in 0..bytes.len() * 8 {
            let mut bad = bytes.clone();
            bad[i / 8] ^= 1 << (i % 8);
            assert!(unframe(&bad).is_err(), "bit {i} flipped went through");
        }
    }

    #[test]
    fn a_cut_file_is_refused() {
        let bytes = frame(b"some payload");
        for n in 0..bytes.len() {
            assert!(unframe(&bytes[..n]).is_err(), "cut at {n} went through");
        }
    }
}
