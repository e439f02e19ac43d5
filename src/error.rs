//! The crate's error type.
//!
//! Every failure a user can cause ends here with a message that names the
//! key, file or line and the reason; nothing in the crate panics on input.

use std::path::PathBuf;

/// Everything that can go wrong in a run.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scene file or override is malformed or out of range.
    #[error("{0}")]
    Scene(String),
    /// An initial-state CSV file is malformed.
    #[error("{path}: {message}")]
    InitFile {
        /// The file.
        path: PathBuf,
        /// What is wrong, with the line.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// The engine met a state it cannot continue from (a NaN event time,
    /// an audit failure).
    #[error("simulation error at t = {time:?} s: {message}")]
    Simulation {
        /// Simulated time of the failure.
        time: f64,
        /// What happened.
        message: String,
    },
    /// A file or argument that a command reads (a time series, a state
    /// CSV, a fit window) is malformed or out of range; the message names
    /// the file or option and the reason.
    #[error("input: {0}")]
    Input(String),
    /// Writing output failed.
    #[error("output: {0}")]
    Output(String),
    /// SIGINT (Ctrl-C) or SIGTERM stopped a command before its end; what
    /// it wrote is valid.
    #[error("interrupted: {0}")]
    Interrupted(String),
    /// A checkpoint file is refused: corrupted, or from another build.
    #[error("checkpoint {path}: {reason}")]
    Checkpoint {
        /// The file.
        path: PathBuf,
        /// Why it is refused.
        reason: String,
    },
}

impl Error {
    /// A scene error naming `key`.
    pub fn scene(key: &str, reason: impl std::fmt::Display) -> Self {
        Error::Scene(format!("{key}: {reason}"))
    }
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, Error>;
