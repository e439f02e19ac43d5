//! An indexed binary min-heap with one slot per grain.

use super::{EventCalendar, EventTime};

const ABSENT: u32 = u32::MAX;

/// One heap entry; the time is kept inline so that sifting reads one array
/// and the heap takes no per-grain time table when it holds few grains.
#[derive(Debug, Clone, Copy)]
struct Entry {
    time: f64,
    grain: u32,
}

impl Entry {
    /// Earlier time first, ties by grain index (the `EventTime` order).
    #[inline]
    fn before(&self, other: &Entry) -> bool {
        self.time < other.time || (self.time == other.time && self.grain < other.grain)
    }
}

/// A binary min-heap of `(time, grain)` with a position index per grain, so
/// that rescheduling a grain is `O(log n)` without searching.
#[derive(Debug, Clone)]
pub struct IndexedHeap {
    /// The heap of entries.
    heap: Vec<Entry>,
    /// Position of each grain in `heap`, or `ABSENT`.
    slot: Vec<u32>,
}

impl IndexedHeap {
    /// Frees the heap's unused capacity (after it held many more entries
    /// than it will again).
    pub fn release_spare(&mut self) {
        self.heap.shrink_to_fit();
    }

    /// Memory per grain, bytes: position index and heap entries.
    pub fn bytes_per_grain(&self) -> f64 {
        let n = self.slot.len().max(1) as f64;
        let bytes = self.slot.len() * std::mem::size_of::<u32>()
            + self.heap.capacity() * std::mem::size_of::<Entry>();
        bytes as f64 / n
    }

    #[inline]
    fn sift_up(&mut self, mut pos: usize) {
        let e = self.heap[pos];
        while pos > 0 {
            let parent = (pos - 1) / 2;
            let p = self.heap[parent];
            if !e.before(&p) {
                break;
            }
            self.heap[pos] = p;
            self.slot[p.grain as usize] = pos as u32;
            pos = parent;
        }
        self.heap[pos] = e;
        self.slot[e.grain as usize] = pos as u32;
    }

    #[inline]
    fn sift_down(&mut self, mut pos: usize) {
        let n = self.heap.len();
        let e = self.heap[pos];
        loop {
            let left = 2 * pos + 1;
            if left >= n {
                break;
            }
            let right = left + 1;
            let child = if right < n && self.heap[right].before(&self.heap[left]) {
                right
            } else {
                left
            };
            let c = self.heap[child];
            if !c.before(&e) {
                break;
            }
            self.heap[pos] = c;
            self.slot[c.grain as usize] = pos as u32;
            pos = child;
        }
        self.heap[pos] = e;
        self.slot[e.grain as usize] = pos as u32;
    }
}

impl EventCalendar for IndexedHeap {
    fn with_grains(n: usize) -> Self {
        IndexedHeap {
            heap: Vec::with_capacity(n),
            slot: vec![ABSENT; n],
        }
    }

    #[inline(always)]
    fn schedule(&mut self, grain: usize, time: EventTime) {
        let t = time.into_inner();
        let pos = self.slot[grain];
        if pos == ABSENT {
            self.heap.push(Entry {
                time: t,
                grain: grain as u32,
            });
            self.sift_up(self.heap.len() - 1);
        } else if self.heap.len() == 1 {
            // A lone entry (one grain in flight) is in order whatever its time.
            self.heap[0].time = t;
        } else {
            let old = self.heap[pos as usize].time;
            self.heap[pos as usize].time = t;
            if t <= old {
                self.sift_up(pos as usize);
            } else {
                self.sift_down(pos as usize);
            }
        }
    }

    fn cancel(&mut self, grain: usize) {
        let pos = self.slot[grain];
        if pos == ABSENT {
            return;
        }
        let pos = pos as usize;
        self.slot[grain] = ABSENT;
        let last = self.heap.pop().expect("heap holds the grain");
        if pos < self.heap.len() {
            self.heap[pos] = last;
            self.slot[last.grain as usize] = pos as u32;
            self.sift_up(pos);
            let p = self.slot[last.grain as usize] as usize;
            self.sift_down(p);
        }
    }

    fn peek(&self) -> Option<(usize, EventTime)> {
        self.heap.first().map(|e| {
            (
                e.grain as usize,
                EventTime::new(e.time).expect("times are never NaN"),
            )
        })
    }

    fn time_of(&self, grain: usize) -> Option<EventTime> {
        let pos = self.slot[grain];
        (pos != ABSENT)
            .then(|| EventTime::new(self.heap[pos as usize].time).expect("times are never NaN"))
    }
}
