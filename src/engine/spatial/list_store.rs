//! The storage of the neighbour lists: one `u32` list per grain, packed
//! in grain order in one array with a few free slots each, so that the
//! memory follows the lists' mean length (a packed memory array).
//!
//! Owns the slots and their moves; what an entry means (a grain and its
//! periodic image) is `neighbor_list.rs`.

use super::neighbor_list::INDEX_MASK;

/// Free slots per list, on average, when the lists are packed: room to
/// gain neighbours in place.
const SPARE: usize = 2;
/// The lists are packed again when their array holds more than
/// `1 + SHRINK` times the slots a packing would give it (they have shrunk).
const SHRINK: f64 = 0.125;
/// Most lists around one that has outgrown its room whose slots are shared
/// out again; when these are not enough, all lists are packed again.
const WINDOW: usize = 64;

/// Where one grain's list lives in [`ListStore::entries`].
#[derive(Debug, Clone, Copy, Default, serde::Serialize, serde::Deserialize)]
pub(super) struct Span {
    /// First slot; the list may fill the slots up to the next list's start.
    pub(super) start: u32,
    /// Entries in the list.
    pub(super) len: u32,
}

/// Lists of `u32` entries, one per grain, packed in grain order in one
/// array, each followed by a few free slots.
///
/// When a list outgrows its room, the free slots of a few lists around it
/// are shared out again among them, moving their entries (a packed memory
/// array, in the manner of Bender and Hu, ACM TODS 32, 2007): the lists
/// around hold about [`SPARE`] free slots each, so this moves a few lists.
/// Only if [`WINDOW`] lists around do not have room, and when the lists
/// have shrunk (checked once every `n` lists set), are all lists packed
/// again, each with [`SPARE`] free slots. The memory thus follows the
/// lists' mean length. A list keeps the order of its entries through every
/// move.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub(super) struct ListStore {
    /// Per grain, and one more whose start is the end of the array.
    pub(super) spans: Vec<Span>,
    /// The lists and their free slots.
    pub(super) entries: Vec<u32>,
    /// Lists to set before the size is checked.
    sets_to_check: usize,
}

impl ListStore {
    /// Empty lists, packed with room for the given lengths.
    pub(super) fn with_lengths(lengths: &[usize]) -> Self {
        let mut store = ListStore {
            spans: vec![Span::default(); lengths.len() + 1],
            entries: Vec::new(),
            sets_to_check: lengths.len().max(1),
        };
        store.pack(lengths);
        store
    }

    /// Grain `i`'s list.
    #[inline]
    pub(super) fn list(&self, i: usize) -> &[u32] {
        let span = self.spans[i];
        let start = span.start as usize;
        &self.entries[start..start + span.len as usize]
    }

    /// Slots grain `i`'s list may fill in place.
    #[inline]
    pub(super) fn room(&self, i: usize) -> usize {
        (self.spans[i + 1].start - self.spans[i].start) as usize
    }

    /// Appends an entry to grain `i`'s list.
    #[inline]
    pub(super) fn push(&mut self, i: usize, entry: u32) {
        let mut span = self.spans[i];
        if span.start + span.len == self.spans[i + 1].start {
            self.make_room(i, span.len as usize + 1);
            span = self.spans[i];
        }
        self.entries[(span.start + span.len) as usize] = entry;
        self.spans[i].len += 1;
    }

    /// Takes every entry of grain `j` out of grain `k`'s list (the last
    /// entry takes the place of each one taken).
    pub(super) fn remove(&mut self, k: usize, j: usize) {
        let span = self.spans[k];
        let start = span.start as usize;
        let mut count = span.len as usize;
        let mut slot = 0;
        while slot < count {
            if (self.entries[start + slot] & INDEX_MASK) as usize == j {
                count -= 1;
                self.entries[start + slot] = self.entries[start + count];
            } else {
                slot += 1;
            }
        }
        self.spans[k].len = count as u32;
    }

    /// Makes `entries` grain `i`'s list.
    #[inline]
    pub(super) fn set(&mut self, i: usize, entries: &[u32]) {
        if entries.len() > self.room(i) {
            self.spans[i].len = 0;
            self.make_room(i, entries.len());
        }
        let start = self.spans[i].start as usize;
        self.entries[start..start + entries.len()].copy_from_slice(entries);
        self.spans[i].len = entries.len() as u32;
        self.sets_to_check -= 1;
        if self.sets_to_check == 0 {
            self.check_size();
        }
    }

    /// Packs the lists again if their array holds more than `1 + SHRINK`
    /// times the slots a packing would give it.
    #[cold]
    #[inline(never)]
    pub(super) fn check_size(&mut self) {
        let n = self.spans.len() - 1;
        self.sets_to_check = n.max(1);
        let lengths = || self.spans[..n].iter().map(|span| span.len as usize);
        if self.entries.len() as f64 > (1.0 + SHRINK) * packed_slots(lengths()) as f64 {
            let lengths: Vec<usize> = lengths().collect();
            self.pack(&lengths);
        }
    }

    /// Gives grain `i`'s list room for `needed` entries: shares out the
    /// slots of the fewest lists around it that hold all their entries and
    /// one free slot per list more, or packs all lists again.
    #[cold]
    #[inline(never)]
    pub(super) fn make_room(&mut self, i: usize, needed: usize) {
        let n = self.spans.len() - 1;
        // The window of lists a..b, and the entries they are to hold.
        let (mut a, mut b) = (i, i + 1);
        let mut held = needed;
        loop {
            let slots = (self.spans[b].start - self.spans[a].start) as usize;
            if slots >= held + (b - a) {
                break;
            }
            if b - a >= WINDOW || (a == 0 && b == n) {
                let mut lengths: Vec<usize> =
                    self.spans[..n].iter().map(|s| s.len as usize).collect();
                lengths[i] = needed;
                return self.pack(&lengths);
            }
            // Grow on the side nearer to i, where there is one.
            if b < n && (a == 0 || b - i <= i - a) {
                held += self.spans[b].len as usize;
                b += 1;
            } else {
                a -= 1;
                held += self.spans[a].len as usize;
            }
        }
        // The new starts, the window's free slots shared out evenly.
        let (count, end) = (b - a, self.spans[b].start as usize);
        let free = end - self.spans[a].start as usize - held;
        let mut starts = [0u32; WINDOW];
        let mut at = self.spans[a].start as usize;
        for (j, k) in (a..b).enumerate() {
            starts[j] = at as u32;
            let wanted = if k == i {
                needed
            } else {
                self.spans[k].len as usize
            };
            at += wanted + free / count + usize::from(j < free % count);
        }
        debug_assert_eq!(at, end);
        // In place: the lists that move down in ascending order, then
        // those that move up in descending order, so that no list is
        // overwritten before it has moved (the lists keep their order).
        for k in a..b {
            if starts[k - a] < self.spans[k].start {
                self.move_list(k, starts[k - a]);
            }
        }
        for k in (a..b).rev() {
            if starts[k - a] > self.spans[k].start {
                self.move_list(k, starts[k - a]);
            }
        }
    }

    /// Moves grain `k`'s list to start at slot `start`.
    pub(super) fn move_list(&mut self, k: usize, start: u32) {
        let span = self.spans[k];
        let from = span.start as usize;
        self.entries
            .copy_within(from..from + span.len as usize, start as usize);
        self.spans[k].start = start;
    }

    /// Packs the lists in grain order into a new array, each with room for
    /// its entry of `lengths` (at least its length) and [`SPARE`] more.
    pub(super) fn pack(&mut self, lengths: &[usize]) {
        let capacity = packed_slots(lengths.iter().copied());
        assert!(
            capacity <= u32::MAX as usize,
            "neighbour lists of {capacity} slots"
        );
        let mut entries = vec![0; capacity];
        let mut at = 0;
        for (k, &length) in lengths.iter().enumerate() {
            let span = self.spans[k];
            let start = span.start as usize;
            let len = span.len as usize;
            entries[at..at + len].copy_from_slice(&self.entries[start..start + len]);
            self.spans[k].start = at as u32;
            at += length + SPARE;
        }
        self.spans[lengths.len()] = Span {
            start: at as u32,
            len: 0,
        };
        self.entries = entries;
    }

    /// Bytes held per grain: the places of the lists and every slot of
    /// the array.
    pub(super) fn bytes_per_grain(&self) -> f64 {
        use std::mem::size_of;
        let n = (self.spans.len() - 1).max(1) as f64;
        (self.spans.len() * size_of::<Span>() + self.entries.capacity() * size_of::<u32>()) as f64
            / n
    }
}

/// The slots of an array packed with lists of `lengths`, each with
/// [`SPARE`] free slots.
pub(super) fn packed_slots(lengths: impl Iterator<Item = usize>) -> usize {
    lengths.map(|l| l + SPARE).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn packed_lists_keep_their_entries_in_order_and_their_memory_bounded() {
        // Random pushes, removals and whole lists set, against plain
        // vectors: every list keeps exactly its entries in order through
        // the moves and packings, and the array never holds more slots
        // than the largest packing of the lists so far. Then the lists
        // shrink, and the array with them.
        let n = 200;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        let mut want: Vec<Vec<u32>> = (0..n)
            .map(|_| {
                (0..rng.random_range(0..12))
                    .map(|_| rng.random_range(0..n as u32))
                    .collect()
            })
            .collect();
        let mut store = ListStore::with_lengths(&want.iter().map(Vec::len).collect::<Vec<_>>());
        for (i, w) in want.iter().enumerate() {
            store.set(i, w);
        }
        let mut most = 0;
        for step in 0..60_000 {
            let i = rng.random_range(0..n);
            let shrinking = step >= 30_000;
            match if shrinking { 2 } else { rng.random_range(0..3) } {
                0 if want[i].len() < 40 => {
                    let e = rng.random_range(0..n as u32);
                    store.push(i, e);
                    want[i].push(e);
                }
                1 => {
                    let j = rng.random_range(0..n);
                    store.remove(i, j);
                    // The last entry takes the place of each one taken.
                    let mut slot = 0;
                    while slot < want[i].len() {
                        if want[i][slot] as usize == j {
                            want[i].swap_remove(slot);
                        } else {
                            slot += 1;
                        }
                    }
                }
                _ => {
                    let len = rng.random_range(0..if shrinking { 6 } else { 30 });
                    want[i] = (0..len).map(|_| rng.random_range(0..n as u32)).collect();
                    store.set(i, &want[i]);
                }
            }
            most = most.max(packed_slots(want.iter().map(Vec::len)));
            assert!(
                store.entries.capacity() <= most,
                "step {step}: {} slots, the largest packing {most}",
                store.entries.capacity()
            );
            if step % 1000 == 0 {
                for (k, w) in want.iter().enumerate() {
                    assert_eq!(store.list(k), &w[..], "list {k} after {step} steps");
                }
            }
        }
        // The shrunk lists, checked every n sets, hold at most 1 + SHRINK
        // times a packing (and the lengths have moved little since).
        let packed = packed_slots(want.iter().map(Vec::len)) as f64;
        let slots = store.entries.capacity() as f64;
        assert!(
            slots <= 1.05 * (1.0 + SHRINK) * packed && slots < 0.5 * most as f64,
            "{slots} slots for lists packed into {packed} (at most {most})"
        );
    }
}
