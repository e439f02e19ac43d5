//! What the scheduler keeps per grain between events: the pending event
//! itself ([`Pending`]) and what the last predictions found, so that a
//! later one need not search again (the best pair of a cell scan, the
//! runner-up of a list scan, the plate search of a flight).
//!
//! Owns these records only; what makes them and when they are stale is
//! `next_event.rs`, what an event does is `rules/`.

use crate::engine::predict::PlateStatus;
use crate::engine::spatial::neighbor_list::IMAGES;

/// What a grain waits for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub(super) enum Pending {
    /// Nothing before the end of the run.
    Idle,
    /// Its lift-off instant.
    Liftoff,
    /// A plate hit.
    Plate(PlateStatus),
    /// A collision with `partner`, valid while the partner is at `version`.
    Collision {
        partner: u32,
        version: u32,
        image: [i8; 3],
    },
    /// Leaving its cell through a face (bookkeeping).
    CellExit { axis: u8, step: i8 },
    /// Perhaps leaving its skin sphere: rebuild its neighbour list
    /// (bookkeeping).
    SkinExit,
    /// The search horizon: predict again (bookkeeping).
    Recheck,
    /// Crossing into the image-force zone above or below (bookkeeping).
    ZoneCrossing { up: bool },
}

/// The best collision found for a grain in its last scan.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub(super) struct PairCandidate {
    pub(super) time: f64,
    pub(super) partner: u32,
    pub(super) version: u32,
    pub(super) image: [i8; 3],
    /// Every scanned partner's collisions before this time are known.
    pub(super) scanned_until: f64,
}

impl PairCandidate {
    pub(super) const NONE: PairCandidate = PairCandidate {
        time: f64::INFINITY,
        partner: 0,
        version: 0,
        image: [0; 3],
        scanned_until: f64::NEG_INFINITY,
    };

    /// Takes the impact with `partner` (its version, in the periodic
    /// `image`) at `t` if it comes before the best so far, and lowers the
    /// scan's limit `best_time` to it.
    #[inline(always)]
    pub(super) fn offer(
        &mut self,
        t: f64,
        partner: usize,
        version: u32,
        image: [i8; 3],
        best_time: &mut f64,
    ) {
        if t < self.time {
            *best_time = best_time.min(t);
            *self = PairCandidate {
                time: t,
                partner: partner as u32,
                version,
                image,
                scanned_until: self.scanned_until,
            };
        }
    }
}

/// The second-earliest collision of a grain's last list scan (a
/// hard-sphere gas): what the grain does next when the earliest one has
/// gone stale, without a new scan. Every other listed partner unchanged
/// since the scan meets it no earlier; a partner changed since has tested
/// it in its own later scan, and one listed since in the scan after its
/// rebuild, so their pairs are held by those partners' pending events.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub(super) struct RunnerUp {
    /// Its time; with no partner, the scan's horizon.
    pub(super) time: f64,
    /// The partner's index and, above [`RunnerUp::INDEX_BITS`], its image
    /// code (as in the lists); or [`RunnerUp::HORIZON`], [`RunnerUp::SPENT`].
    /// Packed so that the record takes 16 bytes.
    pub(super) entry: u32,
    /// The partner's version at the scan.
    pub(super) version: u32,
}

impl RunnerUp {
    /// Bits of `entry` that hold the partner's index.
    pub(super) const INDEX_BITS: u32 = 27;
    /// No second collision before `time`, the scan's horizon.
    pub(super) const HORIZON: u32 = u32::MAX;
    /// Already used, or the last scan was not a hard-sphere list scan: a
    /// stale pop scans again.
    pub(super) const SPENT: u32 = u32::MAX - 1;
    pub(super) const NONE: RunnerUp = RunnerUp {
        time: f64::NEG_INFINITY,
        entry: RunnerUp::SPENT,
        version: 0,
    };

    /// The collision with `partner` (in the periodic image of code
    /// `image_code`, see [`IMAGES`], at its `version`) at `time`.
    #[inline(always)]
    pub(super) fn collision(time: f64, partner: usize, image_code: usize, version: u32) -> Self {
        RunnerUp {
            time,
            entry: partner as u32 | (image_code as u32) << Self::INDEX_BITS,
            version,
        }
    }

    /// The partner and its image, when the runner-up is a collision.
    pub(super) fn partner(&self) -> Option<(usize, [i8; 3])> {
        (self.entry < Self::SPENT).then(|| {
            let index = self.entry & ((1 << Self::INDEX_BITS) - 1);
            (
                index as usize,
                IMAGES[(self.entry >> Self::INDEX_BITS) as usize],
            )
        })
    }
}

/// A flier's last plate-hit search, valid for one trajectory.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub(super) struct PlateCache {
    pub(super) version: u32,
    pub(super) t0: f64,
    pub(super) status: PlateStatus,
    /// The hit's absolute time; with `Neither`, the horizon searched to.
    pub(super) time: f64,
    /// Vertical velocity at the hit (the search's last sample).
    pub(super) velocity: f64,
    /// `sin` and `cos` of the field phase at the hit (the search's, when
    /// it sampled the field).
    pub(super) phase: (f64, f64),
    /// With image-force zones: the exit is a zone crossing, up or down.
    pub(super) crossing: Option<bool>,
}

impl PlateCache {
    pub(super) const NONE: PlateCache = PlateCache {
        version: u32::MAX,
        t0: f64::NAN,
        status: PlateStatus::Neither,
        // Searched to no horizon at all.
        time: f64::NEG_INFINITY,
        velocity: 0.0,
        phase: (0.0, 1.0),
        crossing: None,
    };

    /// The event found, if any: a plate hit or a zone crossing.
    pub(super) fn pending(&self) -> Option<(f64, Pending)> {
        (self.status != PlateStatus::Neither).then_some(match self.crossing {
            Some(up) => (self.time, Pending::ZoneCrossing { up }),
            None => (self.time, Pending::Plate(self.status)),
        })
    }
}
