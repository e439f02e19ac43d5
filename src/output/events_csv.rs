//! The event stream as CSV: `t,kind,i,j,x,y,z,vx,vy,vz,q,vn`.

use super::{write_float, write_integer};
use crate::error::{Error, Result};
use crate::model::events::{EventHandler, EventRecord};
use std::io::Write;

/// The CSV header of the event stream.
pub const EVENT_HEADER: &str = "t,kind,i,j,x,y,z,vx,vy,vz,q,vn";

/// Streams event rows to a writer as they happen; never collects them.
/// Rows are written whole, so the file is valid CSV up to the last flush.
pub struct EventCsvWriter<W: Write> {
    out: W,
    row: Vec<u8>,
    rows: u64,
    bytes: u64,
}

impl<W: Write> EventCsvWriter<W> {
    /// Writes the header and returns the writer.
    pub fn new(mut out: W) -> Result<Self> {
        writeln!(out, "{EVENT_HEADER}").map_err(|e| Error::Output(e.to_string()))?;
        Ok(EventCsvWriter {
            out,
            row: Vec::with_capacity(256),
            rows: 0,
            bytes: EVENT_HEADER.len() as u64 + 1,
        })
    }

    /// A writer that continues a stream whose header (and first rows) are
    /// already in `out`: no header is written.
    pub fn continuing(out: W) -> Self {
        EventCsvWriter {
            out,
            row: Vec::with_capacity(256),
            rows: 0,
            bytes: 0,
        }
    }

    /// The writer the rows go to.
    pub fn get_ref(&self) -> &W {
        &self.out
    }

    /// Rows written so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Bytes this writer has written so far (the header included when it
    /// wrote one).
    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    /// The writer, after the last row (to end a compressed stream),
    /// without flushing anything more.
    pub fn into_inner(self) -> W {
        self.out
    }

    /// Flushes everything written so far.
    pub fn flush(&mut self) -> Result<()> {
        self.out.flush().map_err(|e| Error::Output(e.to_string()))
    }
}

impl<W: Write> EventHandler for EventCsvWriter<W> {
    fn on_event(&mut self, e: &EventRecord) -> Result<()> {
        let r = &mut self.row;
        r.clear();
        write_float(r, e.time);
        r.push(b',');
        r.extend_from_slice(e.kind.name().as_bytes());
        r.push(b',');
        write_integer(r, e.grain);
        r.push(b',');
        if let Some(j) = e.partner {
            write_integer(r, j);
        }
        for x in [
            e.position.x,
            e.position.y,
            e.position.z,
            e.velocity.x,
            e.velocity.y,
            e.velocity.z,
            e.charge,
            e.normal_speed,
        ] {
            r.push(b',');
            write_float(r, x);
        }
        r.push(b'\n');
        self.rows += 1;
        self.bytes += r.len() as u64;
        self.out
            .write_all(r)
            .map_err(|e| Error::Output(e.to_string()))
    }
}
