//! Files replaced whole: written under a temporary name in the same
//! folder, then renamed over the final name, so that a reader (or a run
//! killed halfway) sees the old file or the new one, never a part.
//!
//! Owns the temporary names and the rename; what goes in the file is the
//! caller's.

use crate::error::{Error, Result};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The temporary name of `path` while it is written: the same folder and
/// extension (pictures are drawn by extension), a hidden `.partial-` name.
pub fn partial_name(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map_or_else(|| "file".into(), |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".partial-{name}"))
}

/// Moves the finished temporary file `partial` to `path`.
pub fn rename_into_place(partial: &Path, path: &Path) -> Result<()> {
    std::fs::rename(partial, path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Writes `path` whole through `write`, under a temporary name renamed
/// into place; with `sync`, the data reach the disk (fsync of the file and
/// of its folder) before the rename, so that a crash leaves the old file
/// or the new one.
pub fn replace_file(
    path: &Path,
    sync: bool,
    write: impl FnOnce(&mut BufWriter<std::fs::File>) -> Result<()>,
) -> Result<()> {
    let partial = partial_name(path);
    let io = |source| Error::Io {
        path: partial.clone(),
        source,
    };
    let file = std::fs::File::create(&partial).map_err(io)?;
    let mut out = BufWriter::new(file);
    let written = write(&mut out).and_then(|_| out.flush().map_err(io));
    if let Err(e) = written {
        let _ = std::fs::remove_file(&partial);
        return Err(e);
    }
    if sync {
        out.get_ref().sync_all().map_err(io)?;
    }
    drop(out);
    rename_into_place(&partial, path)?;
    if sync {
        // The rename itself reaches the disk with the folder's entry.
        let folder = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        if let Ok(dir) = std::fs::File::open(folder) {
            let _ = dir.sync_all();
        }
    }
    Ok(())
}
