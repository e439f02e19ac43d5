//! Snapshots (`run.snapshots`): at each requested time a state CSV, a frame
//! of the extended-XYZ trajectory and a top view in PNG and SVG.
//!
//! Owns the file names in the snapshot folder; the formats belong to
//! `state`, `xyz` and `picture`.

use super::{append_xyz_frame, write_top_view, PictureOptions, State};
use crate::engine::Simulation;
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// Writes snapshots into one folder: `state-t<time>.csv`,
/// `top-t<time>.png`, `top-t<time>.svg` and `trajectory.xyz`.
pub struct SnapshotWriter {
    dir: PathBuf,
    options: PictureOptions,
}

impl SnapshotWriter {
    /// Creates the folder. `amplitude` and `e1` label the pictures.
    pub fn new(dir: &Path, amplitude: f64, e1: Option<f64>) -> Result<Self> {
        std::fs::create_dir_all(dir).map_err(|e| Error::Io {
            path: dir.to_path_buf(),
            source: e,
        })?;
        Ok(SnapshotWriter {
            dir: dir.to_path_buf(),
            options: PictureOptions {
                amplitude: Some(amplitude),
                e1,
                ..PictureOptions::default()
            },
        })
    }

    /// The file name stem of a snapshot at `t`.
    pub fn stem(t: f64) -> String {
        format!("t{t:?}")
    }

    /// Writes the snapshot of the simulation's current time.
    pub fn write(&self, sim: &Simulation) -> Result<()> {
        let state = State::from_simulation(sim);
        let stem = Self::stem(state.time);
        state.write_csv_file(&self.dir.join(format!("state-{stem}.csv")))?;
        append_xyz_frame(&self.dir.join("trajectory.xyz"), &state)?;
        for ext in ["png", "svg"] {
            write_top_view(
                &state,
                &self.dir.join(format!("top-{stem}.{ext}")),
                &self.options,
            )?;
        }
        Ok(())
    }
}
