//! Output: the event CSV stream (and its file, cut back to whole rows after
//! a write error), the run statistics and summary, the time
//! series, grain states (CSV, extended XYZ), snapshots, top-view pictures,
//! coarsening plots, the pictures of hysteresis loops and phase diagrams,
//! the speed-against-error plot, the cost-per-event plot of the benches,
//! and the tables and pictures of the ripening diagnostics.
//!
//! Stream sinks implement [`crate::model::events::EventHandler`]; nothing here can
//! change the simulation.

pub mod accuracy_plot;
mod atomic;
pub mod checkpoint;
mod cost_plot;
mod event_file;
mod event_stream;
mod events_csv;
pub mod hysteresis_plot;
mod legend;
pub mod picture;
pub mod plot;
pub mod ripening_plot;
pub mod ripening_tables;
mod series;
mod snapshots;
pub mod state;
mod statistics;
pub mod xyz;

pub use accuracy_plot::{write_accuracy_plot, AccuracyPanel, AccuracyPoint};
pub use atomic::{partial_name, rename_into_place, replace_file};
pub use cost_plot::{write_cost_plot, CostCurve};
pub use event_file::end_on_whole_row;
pub use event_stream::{Compression, EventFilter, EventSink, LARGE_STREAM_BYTES};
pub use events_csv::EventCsvWriter;
pub use picture::{write_top_view, ClusterColours, PictureOptions};
pub use plot::write_coarsening_plot;
pub use series::{sample_times, SeriesCarry, SeriesWriter, SERIES_HEADER};
pub use snapshots::SnapshotWriter;
pub use state::{read_state_csv, GrainState, State, StateFile};
pub use statistics::{Histogram, RunFacts, Statistics, Summary};
pub use xyz::{append_xyz_frame, XyzWriter};

use std::io::Write;

/// Appends `x` in shortest round-trip form (`0.1`, `1e-7`, `-3.5`), laid
/// out as Rust's `{x:?}`: plain decimals from 1e-4 to 1e16, exponent form
/// outside.
#[inline]
pub fn write_float(out: &mut Vec<u8>, x: f64) {
    // Ryu finds the shortest digits at a third of the cost of Rust's
    // formatter (the event CSV spends most of its time here) and lays them
    // out the same way, except for magnitudes in [1e-5, 1e-4), where Rust
    // switches to exponent form and Ryu does not yet. Where two shortest
    // digit strings are equally close to `x` (a decimal tie, possible only
    // when `x` has a short exact expansion), Ryu takes the even last digit
    // and Rust the upper one; both read back to `x`.
    let magnitude = x.abs();
    if (1e-5..1e-4).contains(&magnitude) {
        let _ = write!(out, "{x:?}");
    } else {
        out.extend_from_slice(ryu::Buffer::new().format(x).as_bytes());
    }
}

/// `n` and the noun, singular for one: `counted(1, "grain")` is `1 grain`,
/// `counted(3, "grain")` is `3 grains` (nouns whose plural adds an `s`).
pub fn counted(n: u64, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

/// Appends the decimal digits of `n`.
#[inline]
pub fn write_integer(out: &mut Vec<u8>, n: usize) {
    out.extend_from_slice(itoa::Buffer::new().format(n).as_bytes());
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every text reads back to the same bits, and it is Rust's `{:?}` text
    /// except, at a decimal tie, in the last digit.
    #[test]
    fn counted_nouns_agree_with_their_number() {
        assert_eq!(counted(0u64, "grain"), "0 grains");
        assert_eq!(counted(1u64, "grain"), "1 grain");
        assert_eq!(counted(2u64, "run"), "2 runs");
    }

    #[test]
    fn write_float_is_shortest_round_trip_in_rust_layout() {
        let mut cases = vec![
            0.0,
            -0.0,
            1.0,
            -1.5,
            0.1,
            1e-4,
            1e-5,
            9.999999999999999e-5,
            9.999999999999999e-6,
            1e16,
            9999999999999998.0,
            1e15,
            1e21,
            1e22,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            // Decimal ties: x = 1658206780088562.25 exactly, and 2^-25.
            f64::from_bits(0x4317_9085_685d_83c9),
            2f64.powi(-25),
        ];
        // A fixed xorshift sequence: random mantissas over every exponent,
        // and over the magnitudes of the simulation's quantities.
        let mut state = 0x9E37_79B9_7F4A_7C15_u64;
        for k in 0..400_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let bits = if k % 2 == 0 {
                state
            } else {
                let exponent = 1023 - 100 + (state >> 52) % 160;
                (state & ((1 << 52) - 1)) | (exponent << 52) | (state & (1 << 63))
            };
            cases.push(f64::from_bits(bits));
        }
        // The layout thresholds.
        for k in -330..=310 {
            let p = 10f64.powi(k);
            cases.extend([p, p.next_up(), p.next_down(), 3.0 * p, 9.5 * p]);
        }
        let mut ours = Vec::new();
        let mut ties = 0;
        for x in cases.into_iter().filter(|x| x.is_finite()) {
            ours.clear();
            write_float(&mut ours, x);
            let text = std::str::from_utf8(&ours).unwrap();
            let back: f64 = text.parse().unwrap();
            assert_eq!(back.to_bits(), x.to_bits(), "{text} does not read back");
            let rust = format!("{x:?}");
            if text != rust {
                // Same layout and length, only the last mantissa digit moved.
                let last_digit = |s: &str| s.find('e').unwrap_or(s.len()) - 1;
                let (i, j) = (last_digit(text), last_digit(&rust));
                assert_eq!(
                    (i, &text[..i], &text[i + 1..]),
                    (j, &rust[..j], &rust[j + 1..]),
                    "{x:e}"
                );
                ties += 1;
            }
        }
        // The tie cases above exist, so the branch was exercised.
        assert!(ties >= 2, "{ties} ties");
    }
}
