//! Output paths checked before any work: every file a command will write
//! has its folder made and is opened for writing up front, so that an
//! unwritable `--summary` or plot is an error before the run, not after
//! it.
//!
//! Owns these checks; it writes nothing a command keeps (a file that did
//! not exist is created and removed again; an existing one is opened
//! without being truncated).

use crate::error::{Error, Result};
use std::path::Path;

/// The folder of `path` is made and `path` can be opened for writing.
/// `-` (standard output) needs nothing.
pub fn check_file(path: &Path) -> Result<()> {
    if path.as_os_str() == "-" {
        return Ok(());
    }
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    if let Some(folder) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(folder).map_err(|e| {
            Error::Output(format!(
                "{}: cannot make its folder {}: {e}",
                path.display(),
                folder.display()
            ))
        })?;
    }
    let existed = path.exists();
    std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(false)
        .open(path)
        .map_err(io)?;
    if !existed {
        std::fs::remove_file(path).map_err(io)?;
    }
    Ok(())
}

/// Every path of `paths` passes [`check_file`].
pub fn check_files<'a>(paths: impl IntoIterator<Item = &'a Path>) -> Result<()> {
    paths.into_iter().try_for_each(check_file)
}

/// The folder `dir` is made and a file can be created in it.
pub fn check_folder(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    check_file(&dir.join(format!(".edgran-write-check-{}", std::process::id())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn makes_folders_leaves_no_file_and_names_the_unwritable_path() {
        let root = std::env::temp_dir().join(format!("edgran-outputs-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let file = root.join("a/b/summary.json");
        check_file(&file).unwrap();
        assert!(root.join("a/b").is_dir() && !file.exists());
        // An existing file keeps its content.
        std::fs::write(&file, "kept").unwrap();
        check_file(&file).unwrap();
        assert_eq!(std::fs::read_to_string(&file).unwrap(), "kept");
        // A folder where a file should be: the error names the path.
        let err = check_file(&root.join("a")).unwrap_err().to_string();
        assert!(
            err.starts_with(&root.join("a").display().to_string()),
            "{err}"
        );
        // A file where a folder should be.
        let err = check_folder(&file.join("snapshots"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("summary.json"), "{err}");
        check_folder(&root.join("snaps")).unwrap();
        assert_eq!(std::fs::read_dir(root.join("snaps")).unwrap().count(), 0);
        std::fs::remove_dir_all(&root).unwrap();
    }
}
