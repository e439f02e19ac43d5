//! An indexed binary min-heap with one slot per grain.

use super::{EventCalendar, EventTime};

const ABSENT: u32 = u32::MAX;

/// A binary min-heap of `(time, grain)` with a position index per grain, so
/// that rescheduling a grain is `O(log n)` without searching.
#[derive(Debug, Clone)]
pub struct IndexedHeap {
    /// Heap of grain indices.
    heap: Vec<u32>,
    /// Time of each grain's entry (valid while it is in the heap).
    times: Vec<f64>,
    /// Position of each grain in `heap`, or `ABSENT`.
    slot: Vec<u32>,
}

impl IndexedHeap {
    /// A heap for grains `0..n` that will hold only a few of them at a
    /// time (the current bucket of a calendar queue): the heap itself
    /// grows as needed instead of reserving a slot per grain.
    pub fn for_few_of(n: usize) -> Self {
        IndexedHeap {
            heap: Vec::new(),
            times: vec![f64::INFINITY; n],
            slot: vec![ABSENT; n],
        }
    }

    /// Memory per grain, bytes: time, position and heap slot.
    pub fn bytes_per_grain(&self) -> f64 {
        let n = self.slot.len().max(1) as f64;
        let bytes = self.times.len() * std::mem::size_of::<f64>()
            + self.slot.len() * std::mem::size_of::<u32>()
            + self.heap.capacity() * std::mem::size_of::<u32>();
        bytes as f64 / n
    }

    #[inline]
    fn less(&self, a: u32, b: u32) -> bool {
        let (ta, tb) = (self.times[a as usize], self.times[b as usize]);
        ta < tb || (ta == tb && a < b)
    }

    #[inline]
    fn sift_up(&mut self, mut pos: usize) {
        let g = self.heap[pos];
        while pos > 0 {
            let parent = (pos - 1) / 2;
            let p = self.heap[parent];
            if !self.less(g, p) {
                break;
            }
            self.heap[pos] = p;
            self.slot[p as usize] = pos as u32;
            pos = parent;
        }
        self.heap[pos] = g;
        self.slot[g as usize] = pos as u32;
    }

    #[inline]
    fn sift_down(&mut self, mut pos: usize) {
        let n = self.heap.len();
        let g = self.heap[pos];
        loop {
            let left = 2 * pos + 1;
            if left >= n {
                break;
            }
            let right = left + 1;
            let child = if right < n && self.less(self.heap[right], self.heap[left]) {
                right
            } else {
                left
            };
            let c = self.heap[child];
            if !self.less(c, g) {
                break;
            }
            self.heap[pos] = c;
            self.slot[c as usize] = pos as u32;
            pos = child;
        }
        self.heap[pos] = g;
        self.slot[g as usize] = pos as u32;
    }
}

impl EventCalendar for IndexedHeap {
    fn with_grains(n: usize) -> Self {
        let mut heap = Self::for_few_of(n);
        heap.heap.reserve_exact(n);
        heap
    }

    fn schedule(&mut self, grain: usize, time: EventTime) {
        let t = time.into_inner();
        let pos = self.slot[grain];
        if pos == ABSENT {
            self.times[grain] = t;
            self.heap.push(grain as u32);
            self.sift_up(self.heap.len() - 1);
        } else {
            let old = self.times[grain];
            self.times[grain] = t;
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
            self.slot[last as usize] = pos as u32;
            self.sift_up(pos);
            let p = self.slot[last as usize] as usize;
            self.sift_down(p);
        }
    }

    fn peek(&self) -> Option<(usize, EventTime)> {
        self.heap.first().map(|&g| {
            (
                g as usize,
                EventTime::new(self.times[g as usize]).expect("times are never NaN"),
            )
        })
    }

    fn time_of(&self, grain: usize) -> Option<EventTime> {
        (self.slot[grain] != ABSENT)
            .then(|| EventTime::new(self.times[grain]).expect("times are never NaN"))
    }
}
