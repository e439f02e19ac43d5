//! Extended-XYZ trajectories: one frame per snapshot, appended to one file
//! that OVITO and VMD open as an animation.
//!
//! Owns the frame format. Each frame is the grain count, a comment line
//!
//! ```text
//! Lattice="Lx 0 0 0 Ly 0 0 0 H" Properties=species:S:1:pos:R:3:velo:R:3:radius:R:1:charge:R:1:resting:I:1 Time=t Field=E pbc="T T F"
//! ```
//!
//! and one line per grain: species `R` (resting) or `F` (flying), position
//! (m), velocity (m/s), radius (m), charge (C), resting flag (1 or 0).
//! Lengths stay in metres; OVITO takes the `radius` column as the display
//! radius, VMD reads the species and positions. Floats are in shortest
//! round-trip form.

use crate::error::{Error, Result};
use crate::output::state::State;
use crate::output::write_float;
use std::io::Write;
use std::path::Path;

/// The `Properties` key of every frame.
pub const XYZ_PROPERTIES: &str = "species:S:1:pos:R:3:velo:R:3:radius:R:1:charge:R:1:resting:I:1";

/// Writes extended-XYZ frames to a stream.
#[derive(Debug)]
pub struct XyzWriter<W: Write> {
    out: W,
    frames: u64,
}

impl<W: Write> XyzWriter<W> {
    /// A writer that appends frames to `out` (which may already hold some).
    pub fn new(out: W) -> Self {
        XyzWriter { out, frames: 0 }
    }

    /// Frames written by this writer.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Writes one frame of `state` (format in the module docs).
    pub fn write_frame(&mut self, state: &State) -> Result<()> {
        let buf = frame_bytes(state);
        self.out
            .write_all(&buf)
            .map_err(|e| Error::Output(format!("XYZ trajectory: {e}")))?;
        self.frames += 1;
        Ok(())
    }

    /// Flushes the stream.
    pub fn flush(&mut self) -> Result<()> {
        self.out
            .flush()
            .map_err(|e| Error::Output(format!("XYZ trajectory: {e}")))
    }

    /// The stream back.
    pub fn into_inner(self) -> W {
        self.out
    }
}

/// The text of one frame.
fn frame_bytes(state: &State) -> Vec<u8> {
    let [lx, ly, h] = state.cell;
    let mut buf = Vec::with_capacity(300 + 160 * state.grains.len());
    let _ = writeln!(buf, "{}", state.grains.len());
    buf.extend_from_slice(b"Lattice=\"");
    for (k, x) in [lx, 0.0, 0.0, 0.0, ly, 0.0, 0.0, 0.0, h]
        .into_iter()
        .enumerate()
    {
        if k > 0 {
            buf.push(b' ');
        }
        write_float(&mut buf, x);
    }
    let _ = write!(buf, "\" Properties={XYZ_PROPERTIES} Time=");
    write_float(&mut buf, state.time);
    buf.extend_from_slice(b" Field=");
    write_float(&mut buf, state.field);
    buf.extend_from_slice(b" pbc=\"T T F\"\n");
    for g in &state.grains {
        buf.push(if g.resting { b'R' } else { b'F' });
        let p = g.position;
        let v = g.velocity;
        for x in [p.x, p.y, p.z, v.x, v.y, v.z, g.radius, g.charge] {
            buf.push(b' ');
            write_float(&mut buf, x);
        }
        buf.extend_from_slice(if g.resting { b" 1\n" } else { b" 0\n" });
    }
    buf
}

/// Appends one frame of `state` to the trajectory file `path`, creating it
/// when it does not exist.
pub fn append_xyz_frame(path: &Path, state: &State) -> Result<()> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(io)?;
    file.write_all(&frame_bytes(state)).map_err(io)?;
    file.flush().map_err(io)
}
