//! A complete binary tournament tree over grain indices (Rapaport, "The
//! Art of Molecular Dynamics Simulation", ch. 14; DynamO's CBT sorter).
//!
//! Leaf `m + g` holds grain `g`'s entry; internal node `k` (`1 <= k < m`)
//! holds the earlier of its children `2k` and `2k + 1`, so node 1 holds the
//! earliest entry. This layout works for any even `m` (the number of
//! grains, plus one when odd): every node below `2m` has its parent at
//! `k / 2`, the internal nodes are exactly those below `m`, and siblings
//! `k`, `k ^ 1` are both leaves or both internal. Ties are broken by the
//! smaller grain index, as in every calendar.
//!
//! Updating grain `g` replays the matches on the path from its leaf to the
//! root and stops at the first node whose winner does not change. That
//! saves less than one might hope in an event loop: the grains rescheduled
//! are mostly those at the front, winners all the way up (hard spheres,
//! N = 4000: three quarters of the updates reach the root, 9.5 levels of
//! 12 on average). The gain over the heap is that a level is one match
//! against a sibling read from one slot.
//!
//! Owns only the ordering of grains by time; it may not look at what the
//! events are.

use super::{EventCalendar, EventTime};

/// Winner of a node that has no entry below it.
const ABSENT: u32 = u32::MAX;

/// A node's winner: the time kept inline, so that a match reads one slot.
#[derive(Debug, Clone, Copy)]
struct Winner {
    time: f64,
    grain: u32,
}

impl Winner {
    const NONE: Winner = Winner {
        time: f64::INFINITY,
        grain: ABSENT,
    };

    /// Earlier time first, ties by grain index (the `EventTime` order; an
    /// empty node, `(inf, ABSENT)`, loses to every entry).
    #[inline(always)]
    fn before(&self, other: &Winner) -> bool {
        // `|` and `&`, not `||` and `&&`: no branch to mispredict. No time
        // is NaN, so `<=` without `<` is a tie.
        (self.time < other.time) | ((self.time <= other.time) & (self.grain < other.grain))
    }

    /// The winner of the match of `self` against `rival`. Without a
    /// branch: the outcome of a match is as good as random, and a
    /// mispredicted branch at each of the nine or so levels of an update
    /// cost more than the update's instructions (callgrind's branch
    /// simulation, hard spheres: 17 mispredictions per event).
    #[inline(always)]
    fn against(self, rival: Winner) -> Winner {
        use std::hint::select_unpredictable;
        let take = rival.before(&self);
        Winner {
            // On the bits: a select of two `f64` would become a branch.
            time: f64::from_bits(select_unpredictable(
                take,
                rival.time.to_bits(),
                self.time.to_bits(),
            )),
            grain: select_unpredictable(take, rival.grain, self.grain),
        }
    }

    /// The same winner, bit for bit.
    #[inline(always)]
    fn same(&self, other: &Winner) -> bool {
        self.grain == other.grain && self.time.to_bits() == other.time.to_bits()
    }
}

/// The tournament tree: see the module documentation.
#[derive(Debug, Clone)]
pub struct TournamentTree {
    /// Leaves: the grains, one more (never with an entry) when their
    /// number is odd, so that a leaf's rival is always a leaf and an
    /// internal node's always an internal node.
    m: usize,
    /// Internal nodes `1..m` (slot 0 unused).
    nodes: Vec<Winner>,
    /// Each leaf's entry time, NaN without an entry (NaN never enters
    /// the tree: [`EventTime`] excludes it).
    leaves: Vec<f64>,
}

impl TournamentTree {
    /// Memory per grain, bytes: a leaf and an internal node.
    pub fn bytes_per_grain(&self) -> f64 {
        let n = self.m.max(1) as f64;
        let bytes = self.nodes.len() * std::mem::size_of::<Winner>()
            + self.leaves.len() * std::mem::size_of::<f64>();
        bytes as f64 / n
    }

    /// Starts loading leaf `g`'s time, the first thing an update of its
    /// entry reads (see [`crate::platform::prefetch`]).
    #[inline(always)]
    pub fn prefetch(&self, g: usize) {
        if let Some(time) = self.leaves.get(g) {
            crate::platform::prefetch::prefetch_read(time);
        }
    }

    /// The entry of leaf `g`.
    #[inline(always)]
    fn leaf(&self, g: usize) -> Winner {
        let time = self.leaves[g];
        if time.is_nan() {
            Winner::NONE
        } else {
            Winner {
                time,
                grain: g as u32,
            }
        }
    }

    /// Replays the matches above grain `g`'s leaf after it changed.
    ///
    /// Node 0 (not a node of the tree) holds [`Winner::NONE`] for good:
    /// the rival of the root, it never wins, so the loop ends at the root
    /// without a test of its own.
    #[inline]
    fn replay(&mut self, g: usize) {
        let mut best = self.leaf(g).against(self.leaf(g ^ 1));
        // Leaf `g < m` (it was read above): its parent, and every node
        // above it, is below `m`, and so is each one's rival (`m` is even).
        let mut k = (self.m + g) >> 1;
        assert!(k < self.m && self.m <= self.nodes.len());
        while k > 0 {
            debug_assert!(k < self.m && (k ^ 1) < self.m);
            // SAFETY: `k` and `k ^ 1` are below `m <= nodes.len()` (above);
            // `k` only halves. The bounds checks, one per node, are a
            // fifth of an update's instructions.
            let node = unsafe { self.nodes.get_unchecked_mut(k) };
            if node.same(&best) {
                // This match has the same winner: so has every one above.
                return;
            }
            *node = best;
            // SAFETY: as above.
            best = best.against(unsafe { *self.nodes.get_unchecked(k ^ 1) });
            k >>= 1;
        }
    }
}

impl EventCalendar for TournamentTree {
    fn with_grains(n: usize) -> Self {
        assert!(
            n < ABSENT as usize,
            "tournament tree: {n} grains is too many"
        );
        let m = n + (n & 1);
        TournamentTree {
            m,
            nodes: vec![Winner::NONE; m.max(2)],
            leaves: vec![f64::NAN; m],
        }
    }

    fn schedule(&mut self, grain: usize, time: EventTime) {
        self.leaves[grain] = time.into_inner();
        self.replay(grain);
    }

    fn cancel(&mut self, grain: usize) {
        if self.leaves[grain].is_nan() {
            return;
        }
        self.leaves[grain] = f64::NAN;
        self.replay(grain);
    }

    fn peek(&self) -> Option<(usize, EventTime)> {
        let w = self.nodes[1];
        (w.grain != ABSENT).then(|| {
            (
                w.grain as usize,
                EventTime::new(w.time).expect("times are never NaN"),
            )
        })
    }

    fn time_of(&self, grain: usize) -> Option<EventTime> {
        EventTime::new(self.leaves[grain]).ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(t: f64) -> EventTime {
        EventTime::new(t).unwrap()
    }

    #[test]
    fn odd_sizes_find_the_earliest_entry() {
        // Sizes that are not powers of two: a leaf's sibling may be an
        // internal node. Each grain in turn is the earliest.
        for n in [1, 2, 3, 5, 7, 12, 33] {
            let mut tree = TournamentTree::with_grains(n);
            assert_eq!(tree.peek(), None);
            for g in 0..n {
                tree.schedule(g, at(10.0 + g as f64));
            }
            for g in (0..n).rev() {
                tree.schedule(g, at(1.0));
                assert_eq!(tree.peek(), Some((g, at(1.0))), "n = {n}, grain {g}");
            }
            // All tie at 1.0 now: the smallest index wins; removing it
            // passes the lead to the next.
            for g in 0..n {
                assert_eq!(tree.peek(), Some((g, at(1.0))), "n = {n}");
                tree.cancel(g);
                assert_eq!(tree.time_of(g), None);
            }
            assert_eq!(tree.peek(), None);
        }
    }

    #[test]
    fn entries_at_infinity_come_before_an_empty_tree() {
        let mut tree = TournamentTree::with_grains(4);
        tree.schedule(3, at(f64::INFINITY));
        tree.schedule(2, at(f64::INFINITY));
        assert_eq!(tree.peek(), Some((2, at(f64::INFINITY))));
        tree.cancel(2);
        assert_eq!(tree.peek(), Some((3, at(f64::INFINITY))));
        tree.cancel(3);
        tree.cancel(3);
        assert_eq!(tree.peek(), None);
    }
}
