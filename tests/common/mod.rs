//! Helpers of the tests that run the `edgran` binary: scratch folders, the
//! binary's output and exit codes.

use std::path::PathBuf;
use std::process::{Command, Output};

/// A fresh folder per test, removed when dropped.
pub struct Scratch(PathBuf);

impl Scratch {
    /// An empty folder named after the test crate, `test` and the process.
    pub fn new(test: &str) -> Self {
        let dir = std::env::temp_dir().join(format!(
            "edgran-{}-{test}-{}",
            env!("CARGO_CRATE_NAME"),
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("scratch folder");
        Scratch(dir)
    }

    /// `name` inside the folder.
    pub fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Runs `edgran` with `args`.
pub fn edgran<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_edgran"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// The standard error of a finished run, as text.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Asserts success and returns stdout.
pub fn ok(out: Output) -> Vec<u8> {
    assert!(
        out.status.success(),
        "exit {:?}, stderr:\n{}",
        out.status.code(),
        stderr(&out)
    );
    out.stdout
}

/// Asserts exit code 1 with a one-line `error: ...` naming every `needle`.
pub fn fails_with(out: Output, needles: &[&str]) {
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "stderr:\n{err}");
    assert!(err.starts_with("error: "), "stderr:\n{err}");
    for needle in needles {
        assert!(err.contains(needle), "`{needle}` not in stderr:\n{err}");
    }
}
