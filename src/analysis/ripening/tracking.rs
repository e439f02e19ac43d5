//! Clusters followed from snapshot to snapshot by the grains they share.
//!
//! Owns the identity of a cluster in time. Between two consecutive
//! snapshots, with `ov(a, b)` the grains that cluster `a` of the earlier
//! one and cluster `b` of the later one have in common:
//!
//! - `a` *contributes* to `b` when `ov(a, b) >= share * size(a)`, and `b`
//!   *receives* from `a` when `ov(a, b) >= share * size(b)` (`share` 0.25
//!   by default);
//! - `b` is a **merge** when two or more earlier clusters contribute to
//!   it; it starts a new track;
//! - otherwise `b` is a **split** when it receives from its main parent
//!   (the `a` with the largest overlap) and so does at least one other
//!   later cluster (the time reverse of a merge); each piece starts a new
//!   track;
//! - otherwise `b` **continues** the track of `a` when each is the other's
//!   largest overlap;
//! - otherwise `b` is a **birth** (a new track; so is every cluster of the
//!   first snapshot, by convention);
//! - an earlier cluster that is continued by none, merged into none and
//!   split into none has **dissolved**: its track gets a `death` row at the
//!   later snapshot, with size 0 and its last centre.
//!
//! Ties in the largest overlap go to the earlier cluster in the snapshot's
//! order (largest first). So a track never crosses a merger or a split,
//! and its rows are consecutive snapshots.

use crate::analysis::clusters::Cluster;
use crate::error::{Error, Result};
use std::collections::{BTreeMap, HashMap};

/// One cluster of one snapshot as the tracking sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct ClusterRecord {
    /// Its grains (any distinct indices that name the same grain in every
    /// snapshot, e.g. rows of the state file).
    pub members: Vec<usize>,
    /// Radius `R`, m (see [`Cluster::radius`]).
    pub radius: f64,
    /// Centre `[x, y]`, m.
    pub centre: [f64; 2],
}

impl ClusterRecord {
    /// Number of grains.
    pub fn size(&self) -> usize {
        self.members.len()
    }
}

impl From<&Cluster> for ClusterRecord {
    fn from(c: &Cluster) -> Self {
        ClusterRecord {
            members: c.members.clone(),
            radius: c.radius,
            centre: c.centre,
        }
    }
}

/// How a row of a track came to be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrackEvent {
    /// The same cluster as in the previous snapshot.
    Continue,
    /// A new cluster (or one of the first snapshot).
    Birth,
    /// Two or more earlier clusters joined.
    Merge,
    /// A piece of an earlier cluster that broke up.
    Split,
    /// The cluster of the previous snapshot dissolved (size 0 row).
    Death,
}

impl TrackEvent {
    /// The name written in the tracks CSV.
    pub fn name(self) -> &'static str {
        match self {
            TrackEvent::Continue => "continue",
            TrackEvent::Birth => "birth",
            TrackEvent::Merge => "merge",
            TrackEvent::Split => "split",
            TrackEvent::Death => "death",
        }
    }
}

/// What became of a track after its last row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrackEnd {
    /// Still there in the last snapshot.
    Open,
    /// Dissolved: absent from the snapshot after its last row.
    Dissolved,
    /// Contributed to a merger.
    Merged,
    /// Broke up into two or more pieces.
    Split,
}

/// One row of the tracks table: a cluster at a snapshot.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackRow {
    /// Track id (from 0, in order of appearance).
    pub track: usize,
    /// Snapshot index (time order, from 0).
    pub snapshot: usize,
    /// Snapshot time, s.
    pub time: f64,
    /// Grains (0 on a `death` row).
    pub size: usize,
    /// Radius `R`, m (0 on a `death` row).
    pub radius: f64,
    /// Centre `[x, y]`, m (the last one on a `death` row).
    pub centre: [f64; 2],
    /// How the row came to be.
    pub event: TrackEvent,
    /// The tracks it came from: the contributors of a merge, the broken-up
    /// cluster of a split, the track itself on `continue`, none otherwise.
    pub from: Vec<usize>,
}

/// One track: a cluster between its birth (or a merge or split) and its
/// end.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    /// Its id (its index in [`Tracks::tracks`]).
    pub id: usize,
    /// The event of its first row.
    pub origin: TrackEvent,
    /// What became of it.
    pub end: TrackEnd,
    /// Its rows in [`Tracks::rows`], in time order (the `death` row not
    /// among them).
    pub rows: Vec<usize>,
}

impl Track {
    /// True when it came out of a merger or went into one.
    pub fn in_merger(&self) -> bool {
        self.origin == TrackEvent::Merge || self.end == TrackEnd::Merged
    }
}

/// Every track of a series of snapshots.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Tracks {
    /// The rows, snapshot by snapshot; within one, its clusters in the
    /// given order, then the `death` rows by track id.
    pub rows: Vec<TrackRow>,
    /// The tracks, by id.
    pub tracks: Vec<Track>,
    /// The snapshot times, s.
    pub times: Vec<f64>,
    /// The mean radius `<R>` of each snapshot's clusters, m (0 with none).
    pub mean_radius: Vec<f64>,
    /// The first row of each snapshot in `rows`.
    first_row: Vec<usize>,
}

impl Tracks {
    /// The cluster rows (not `death` rows) of snapshot `k`.
    pub fn clusters_at(&self, k: usize) -> impl Iterator<Item = &TrackRow> {
        let start = self.first_row.get(k).copied().unwrap_or(self.rows.len());
        let end = self
            .first_row
            .get(k + 1)
            .copied()
            .unwrap_or(self.rows.len());
        self.rows[start..end]
            .iter()
            .filter(|r| r.event != TrackEvent::Death)
    }

    /// The track of `row`.
    pub fn track_of(&self, row: &TrackRow) -> &Track {
        &self.tracks[row.track]
    }
}

/// Builds [`Tracks`] one snapshot at a time, keeping only the members of
/// the previous snapshot.
#[derive(Debug, Clone)]
pub struct Tracker {
    share: f64,
    /// The previous snapshot: each cluster's members and track id.
    previous: Vec<(Vec<usize>, usize)>,
    tracks: Tracks,
}

/// The overlaps between the clusters of two consecutive snapshots.
struct Overlaps {
    /// For each later cluster `b`: earlier cluster `a` -> grains shared.
    into: Vec<BTreeMap<usize, usize>>,
    /// For each earlier cluster `a`: later cluster `b` -> grains shared.
    out_of: Vec<BTreeMap<usize, usize>>,
}

/// The key with the largest value (the smallest key among equals).
fn largest(map: &BTreeMap<usize, usize>) -> Option<usize> {
    map.iter()
        .fold(None, |best: Option<(usize, usize)>, (&k, &v)| match best {
            Some((_, bv)) if bv >= v => best,
            _ => Some((k, v)),
        })
        .map(|(k, _)| k)
}

impl Tracker {
    /// A tracker with the share that makes a contribution count (0.25 in
    /// `edgran ripening`); an error unless `0 < share <= 1`.
    pub fn new(share: f64) -> Result<Tracker> {
        if !(share > 0.0 && share <= 1.0) {
            return Err(Error::Input(format!(
                "the merger share must lie in (0, 1], got {share}"
            )));
        }
        Ok(Tracker {
            share,
            previous: Vec::new(),
            tracks: Tracks::default(),
        })
    }

    /// Adds the clusters of the snapshot at `time` (later than the last
    /// one; an error otherwise).
    pub fn push(&mut self, time: f64, clusters: &[ClusterRecord]) -> Result<()> {
        if !time.is_finite() || self.tracks.times.last().is_some_and(|&t| time <= t) {
            return Err(Error::Input(format!(
                "snapshot times must increase: {time:?} s after {:?} s",
                self.tracks.times.last().copied().unwrap_or(f64::NAN)
            )));
        }
        let k = self.tracks.times.len();
        self.tracks.first_row.push(self.tracks.rows.len());
        self.tracks.times.push(time);
        let mean = if clusters.is_empty() {
            0.0
        } else {
            clusters.iter().map(|c| c.radius).sum::<f64>() / clusters.len() as f64
        };
        self.tracks.mean_radius.push(mean);
        let overlaps = self.overlaps(clusters);
        let mut continued = vec![false; self.previous.len()];
        let mut merged = vec![false; self.previous.len()];
        let mut split = vec![false; self.previous.len()];
        let mut next = Vec::with_capacity(clusters.len());
        for (b, c) in clusters.iter().enumerate() {
            let (event, from, parent) = self.classify(b, clusters, &overlaps);
            let track = match (event, parent) {
                (TrackEvent::Continue, Some(a)) => {
                    continued[a] = true;
                    self.previous[a].1
                }
                (TrackEvent::Split, Some(a)) => {
                    split[a] = true;
                    self.new_track(event)
                }
                (TrackEvent::Merge, _) => {
                    for &a in overlaps.into[b].keys() {
                        merged[a] |= self.contributes(a, b, &overlaps);
                    }
                    self.new_track(event)
                }
                _ => self.new_track(event),
            };
            let row = self.tracks.rows.len();
            self.tracks.tracks[track].rows.push(row);
            self.tracks.rows.push(TrackRow {
                track,
                snapshot: k,
                time,
                size: c.size(),
                radius: c.radius,
                centre: c.centre,
                event,
                from,
            });
            next.push((c.members.clone(), track));
        }
        self.end_tracks(k, time, &continued, &merged, &split);
        self.previous = next;
        Ok(())
    }

    /// The tracks built so far.
    pub fn finish(self) -> Tracks {
        self.tracks
    }

    fn new_track(&mut self, origin: TrackEvent) -> usize {
        let id = self.tracks.tracks.len();
        self.tracks.tracks.push(Track {
            id,
            origin,
            end: TrackEnd::Open,
            rows: Vec::new(),
        });
        id
    }

    /// The shared grains of every earlier and later cluster that share any.
    fn overlaps(&self, clusters: &[ClusterRecord]) -> Overlaps {
        let owner: HashMap<usize, usize> = self
            .previous
            .iter()
            .enumerate()
            .flat_map(|(a, (members, _))| members.iter().map(move |&m| (m, a)))
            .collect();
        let mut into = vec![BTreeMap::new(); clusters.len()];
        let mut out_of = vec![BTreeMap::new(); self.previous.len()];
        for (b, c) in clusters.iter().enumerate() {
            for m in &c.members {
                if let Some(&a) = owner.get(m) {
                    *into[b].entry(a).or_insert(0) += 1;
                    *out_of[a].entry(b).or_insert(0) += 1;
                }
            }
        }
        Overlaps { into, out_of }
    }

    /// `a` gives at least `share` of its own grains to `b`.
    fn contributes(&self, a: usize, b: usize, o: &Overlaps) -> bool {
        let shared = o.into[b].get(&a).copied().unwrap_or(0);
        shared as f64 >= self.share * self.previous[a].0.len() as f64
    }

    /// `b` takes at least `share` of its own grains from `a`.
    fn receives(&self, a: usize, b: usize, clusters: &[ClusterRecord], o: &Overlaps) -> bool {
        let shared = o.into[b].get(&a).copied().unwrap_or(0);
        shared > 0 && shared as f64 >= self.share * clusters[b].size() as f64
    }

    /// The event of later cluster `b`, the tracks it came from, and the
    /// earlier cluster it continues or split from.
    fn classify(
        &self,
        b: usize,
        clusters: &[ClusterRecord],
        o: &Overlaps,
    ) -> (TrackEvent, Vec<usize>, Option<usize>) {
        let contributors: Vec<usize> = o.into[b]
            .keys()
            .copied()
            .filter(|&a| self.contributes(a, b, o))
            .collect();
        if contributors.len() >= 2 {
            let mut from: Vec<usize> = contributors.iter().map(|&a| self.previous[a].1).collect();
            from.sort_unstable();
            return (TrackEvent::Merge, from, None);
        }
        let Some(a) = largest(&o.into[b]) else {
            return (TrackEvent::Birth, Vec::new(), None);
        };
        let pieces = o.out_of[a]
            .keys()
            .filter(|&&b2| self.receives(a, b2, clusters, o))
            .count();
        let track = self.previous[a].1;
        if pieces >= 2 && self.receives(a, b, clusters, o) {
            (TrackEvent::Split, vec![track], Some(a))
        } else if largest(&o.out_of[a]) == Some(b) {
            (TrackEvent::Continue, vec![track], Some(a))
        } else {
            (TrackEvent::Birth, Vec::new(), None)
        }
    }

    /// Ends the tracks of the previous snapshot that no cluster of
    /// snapshot `k` continues: merged, split, or dissolved (a `death` row).
    fn end_tracks(
        &mut self,
        k: usize,
        time: f64,
        continued: &[bool],
        merged: &[bool],
        split: &[bool],
    ) {
        let mut deaths: Vec<usize> = Vec::new();
        for (a, &(_, track)) in self.previous.iter().enumerate() {
            if continued[a] {
                continue;
            }
            let end = if merged[a] {
                TrackEnd::Merged
            } else if split[a] {
                TrackEnd::Split
            } else {
                deaths.push(track);
                TrackEnd::Dissolved
            };
            self.tracks.tracks[track].end = end;
        }
        deaths.sort_unstable();
        for track in deaths {
            let last = self.tracks.tracks[track]
                .rows
                .last()
                .map_or([f64::NAN; 2], |&r| self.tracks.rows[r].centre);
            self.tracks.rows.push(TrackRow {
                track,
                snapshot: k,
                time,
                size: 0,
                radius: 0.0,
                centre: last,
                event: TrackEvent::Death,
                from: Vec::new(),
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(members: impl IntoIterator<Item = usize>) -> ClusterRecord {
        ClusterRecord {
            members: members.into_iter().collect(),
            radius: 1.0,
            centre: [0.0, 0.0],
        }
    }

    #[test]
    fn a_share_outside_0_to_1_is_refused() {
        for share in [0.0, -0.1, 1.5, f64::NAN] {
            assert!(Tracker::new(share).is_err(), "{share}");
        }
        assert!(Tracker::new(1.0).is_ok());
    }

    #[test]
    fn a_tie_goes_to_the_earlier_cluster_and_the_other_dissolves() {
        // At share 0.6 neither half (2 of 4 grains) contributes, so the
        // later cluster is no merger; it continues the first of the tied
        // parents, and the second, continued by none, dissolves.
        let mut tracker = Tracker::new(0.6).unwrap();
        tracker.push(0.0, &[record(0..4), record(4..8)]).unwrap();
        tracker.push(1.0, &[record([0, 1, 4, 5])]).unwrap();
        let t = tracker.finish();
        let later: Vec<&TrackRow> = t.rows.iter().filter(|r| r.snapshot == 1).collect();
        assert_eq!(later.len(), 2);
        assert_eq!((later[0].event, later[0].track), (TrackEvent::Continue, 0));
        assert_eq!((later[1].event, later[1].track), (TrackEvent::Death, 1));
        assert_eq!(t.clusters_at(1).count(), 1);
        assert_eq!(t.tracks[1].end, TrackEnd::Dissolved);
        assert_eq!(t.tracks[0].end, TrackEnd::Open);
        assert_eq!(t.mean_radius, vec![1.0, 1.0]);
    }
}
