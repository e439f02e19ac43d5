//! Snapshots (`run.snapshots`): at each requested time a state CSV, a frame
//! of the extended-XYZ trajectory and a top view in PNG and SVG.
//!
//! Owns the file names in the snapshot folder; the formats belong to
//! `state`, `xyz` and `picture`.

use super::{
    append_xyz_frame, partial_name, rename_into_place, write_top_view, PictureOptions, State,
};
use crate::engine::Simulation;
use crate::error::{Error, Result};
use crate::model::schedule::FieldSchedule;
use std::path::{Path, PathBuf};

/// Writes snapshots into one folder: `state-t<time>.csv`,
/// `top-t<time>.png`, `top-t<time>.svg` and `trajectory.xyz`.
pub struct SnapshotWriter {
    dir: PathBuf,
    /// The field of the run: each picture's caption shows the amplitude in
    /// force at its time (a scheduled run changes it).
    field: FieldSchedule,
    options: PictureOptions,
}

impl SnapshotWriter {
    /// Creates the folder. The amplitude of `field` at each snapshot's time
    /// and `e1` label the pictures.
    pub fn new(dir: &Path, field: FieldSchedule, e1: Option<f64>) -> Result<Self> {
        std::fs::create_dir_all(dir).map_err(|e| Error::Io {
            path: dir.to_path_buf(),
            source: e,
        })?;
        Ok(SnapshotWriter {
            dir: dir.to_path_buf(),
            field,
            options: PictureOptions {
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
        // Each file under a temporary name, renamed once whole: a run
        // killed meanwhile leaves no half-written snapshot.
        let csv = self.dir.join(format!("state-{stem}.csv"));
        state.write_csv_file(&partial_name(&csv))?;
        rename_into_place(&partial_name(&csv), &csv)?;
        append_xyz_frame(&self.dir.join("trajectory.xyz"), &state)?;
        let options = PictureOptions {
            amplitude: Some(self.field.field_at(state.time).amplitude),
            ..self.options.clone()
        };
        for ext in ["png", "svg"] {
            let picture = self.dir.join(format!("top-{stem}.{ext}"));
            write_top_view(&state, &partial_name(&picture), &options)?;
            rename_into_place(&partial_name(&picture), &picture)?;
        }
        Ok(())
    }
}
