//! A calendar queue in the manner of G. Paul (J. Comput. Phys. 221, 615,
//! 2007): updating a grain's entry is `O(1)` instead of `O(log n)`.
//!
//! Time from `origin` is cut into buckets of width `width`. The entries of
//! the current bucket (and any earlier ones) are kept ordered in a small
//! [`IndexedHeap`]; the next `ring - 1` buckets are unsorted doubly linked
//! lists in a ring, indexed by bucket number modulo `ring`; later entries
//! (and entries at infinity) wait in one overflow list. Updating an entry
//! unlinks it from its list and links it into another, touching a few
//! grains instead of `log n` heap levels at random memory places. When the
//! current bucket is used up, the next non-empty bucket is moved into the
//! heap; each time the ring has turned once, the overflow entries that now
//! fall inside it move into their buckets.
//!
//! The bucket of a time is `floor((t - origin) / width)`, a non-decreasing
//! function of `t` in floating point, so every entry outside the heap is
//! strictly later than every entry in it, and equal times always share a
//! bucket: the heap, ordering by time and then grain index, gives exactly
//! the order of the other calendars.
//!
//! The width is measured, not guessed: the queue starts as a plain heap,
//! and every [`WINDOW`] pops it measures the mean time between pops
//! (a pop being an update of the entry at the front, which the event loop
//! makes once per popped event) and rebuilds its buckets
//! [`POPS_PER_BUCKET`] pops wide when the width is off by more than a
//! factor 2 (at most once per `n / 2` pops, so that rebuilding, `O(n)`,
//! stays `O(1)` per pop). If the ring runs empty (everything left is in
//! the overflow), the buckets are rebuilt from the earliest entry, wide
//! enough that half of the entries fall into the ring.
//!
//! Owns only the ordering of grains by time; it may not look at what the
//! events are.

use super::{EventCalendar, EventTime, IndexedHeap};

/// Pops between measurements of the mean time between pops.
pub const WINDOW: u64 = 1024;
/// Bucket width in mean times between pops.
pub const POPS_PER_BUCKET: f64 = 2.0;
/// Fewest buckets in the ring.
const MIN_RING: usize = 16;

/// End of a list (no grain).
const NIL: u32 = u32::MAX;
/// `prev` of a grain whose entry is in the heap.
const IN_HEAP: u32 = u32::MAX - 1;
/// `prev` of a grain without an entry.
const ABSENT: u32 = u32::MAX - 2;

/// One grain's entry. `prev` is the previous grain in its list, or
/// `n + list` for the first grain of list `list` (ring buckets `0..ring`,
/// the overflow `ring`), or [`IN_HEAP`], or [`ABSENT`].
#[derive(Debug, Clone, Copy)]
struct Node {
    time: EventTime,
    next: u32,
    prev: u32,
}

/// Where an entry belongs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Place {
    /// The current bucket (or earlier): the heap.
    Heap,
    /// A ring bucket, or the overflow list (`ring`).
    List(usize),
}

/// A calendar queue: ring buckets of measured width, an overflow list and
/// an indexed heap for the current bucket. See the module documentation.
#[derive(Debug, Clone)]
pub struct CalendarQueue {
    /// Every grain's entry; empty while the queue is the plain heap of its
    /// start (built at the first rebuild, so that the start does not hold
    /// every entry twice).
    nodes: Vec<Node>,
    /// Grains the calendar is for.
    grains: usize,
    /// First grain of each list: ring buckets `0..ring`, then the overflow.
    heads: Vec<u32>,
    /// The current bucket's entries, ordered.
    heap: IndexedHeap,
    /// Entries in the calendar.
    len: usize,
    /// Buckets in the ring (a power of two).
    ring: usize,
    /// Before the first measurement (or with only infinite times) every
    /// entry goes to the heap.
    heap_only: bool,
    /// Time where bucket 0 starts, s.
    origin: f64,
    /// Bucket width, s.
    width: f64,
    /// Number of the current bucket since `origin`.
    current: u64,
    /// `current + 1` and `current + ring` as floats: where, in widths from
    /// `origin`, the heap's part and the ring's part end.
    heap_end: f64,
    ring_end: f64,
    /// Bucket at which the overflow is next moved into the ring.
    next_lap: u64,
    /// Pops in the current measurement window.
    window_pops: u64,
    /// Time of the first pop of the window, s.
    window_start: f64,
    /// Pops since the buckets were last rebuilt.
    pops_since_rebuild: u64,
    /// Bucket rebuilds so far (for tests and reports).
    rebuilds: u64,
    /// A width measured during an update, applied once the update is done.
    pending_width: Option<f64>,
}

impl CalendarQueue {
    /// Current bucket width, s (infinite while the queue is a plain heap).
    pub fn bucket_width(&self) -> f64 {
        if self.heap_only {
            f64::INFINITY
        } else {
            self.width
        }
    }

    /// Starts loading `grain`'s node, the first thing an update of its
    /// entry reads (see [`crate::platform::prefetch`]).
    #[inline(always)]
    pub fn prefetch(&self, grain: usize) {
        if let Some(node) = self.nodes.get(grain) {
            crate::platform::prefetch::prefetch_read(node);
        }
    }

    /// Number of times the buckets were rebuilt.
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }

    /// Entries waiting in the overflow list.
    pub fn overflow_len(&self) -> usize {
        self.list_len(self.ring)
    }

    /// Memory per grain, bytes: the entries, the heap, the ring's heads.
    pub fn bytes_per_grain(&self) -> f64 {
        let n = self.grains.max(1) as f64;
        (self.nodes.len() * std::mem::size_of::<Node>()) as f64 / n
            + self.heap.bytes_per_grain()
            + (self.heads.len() * std::mem::size_of::<u32>()) as f64 / n
    }

    /// Sets the bucket width and rebuilds the buckets around the earliest
    /// entry (a plain heap if no entry is finite).
    pub fn rebuild(&mut self, width: f64) {
        assert!(width > 0.0 && width.is_finite(), "bucket width {width}");
        self.rebuilds += 1;
        self.pops_since_rebuild = 0;
        if self.nodes.is_empty() {
            // The first rebuild: every entry is in the start-up heap.
            self.nodes = (0..self.grains)
                .map(|g| match self.heap.time_of(g) {
                    Some(time) => Node {
                        time,
                        next: NIL,
                        prev: IN_HEAP,
                    },
                    None => Node {
                        time: EventTime::default(),
                        next: NIL,
                        prev: ABSENT,
                    },
                })
                .collect();
        }
        while let Some((g, _)) = self.heap.peek() {
            self.heap.cancel(g);
        }
        // The plain-heap start held every grain: give that room back.
        self.heap.release_spare();
        self.heads.fill(NIL);
        let earliest = self
            .nodes
            .iter()
            .filter(|node| node.prev != ABSENT)
            .map(|node| node.time.into_inner())
            .fold(f64::INFINITY, f64::min);
        self.heap_only = !earliest.is_finite();
        self.origin = earliest;
        self.width = width;
        self.set_current(0);
        self.next_lap = self.ring as u64;
        for g in 0..self.nodes.len() {
            if self.nodes[g].prev != ABSENT {
                let place = self.place_of(self.nodes[g].time.into_inner());
                self.link(g, place);
            }
        }
    }

    /// Makes bucket `current` the current one.
    #[inline]
    fn set_current(&mut self, current: u64) {
        self.current = current;
        self.heap_end = (current + 1) as f64;
        self.ring_end = (current + self.ring as u64) as f64;
    }

    fn list_len(&self, list: usize) -> usize {
        let mut count = 0;
        let mut g = self.heads[list];
        while g != NIL {
            count += 1;
            g = self.nodes[g as usize].next;
        }
        count
    }

    /// Where an entry at `t` belongs now.
    #[inline]
    fn place_of(&self, t: f64) -> Place {
        if self.heap_only {
            return Place::Heap;
        }
        let x = (t - self.origin) / self.width;
        // floor(x) <= current, written so that it holds for x < 0 too.
        if x < self.heap_end {
            Place::Heap
        } else if x < self.ring_end {
            Place::List(x as u64 as usize & (self.ring - 1))
        } else {
            // Later than the ring, or infinite.
            Place::List(self.ring)
        }
    }

    #[inline]
    fn link(&mut self, g: usize, place: Place) {
        match place {
            Place::Heap => {
                self.nodes[g].prev = IN_HEAP;
                self.heap.schedule(g, self.nodes[g].time);
            }
            Place::List(list) => {
                let first = self.heads[list];
                self.nodes[g].next = first;
                self.nodes[g].prev = (self.nodes.len() + list) as u32;
                if first != NIL {
                    self.nodes[first as usize].prev = g as u32;
                }
                self.heads[list] = g as u32;
            }
        }
    }

    /// Takes `g` out of its list or the heap (it must have an entry).
    #[inline]
    fn unlink(&mut self, g: usize) {
        let Node { next, prev, .. } = self.nodes[g];
        if prev == IN_HEAP {
            self.heap.cancel(g);
            return;
        }
        let n = self.nodes.len() as u32;
        if prev < n {
            self.nodes[prev as usize].next = next;
        } else {
            self.heads[(prev - n) as usize] = next;
        }
        if next != NIL {
            self.nodes[next as usize].prev = prev;
        }
    }

    /// Counts a pop if `g` holds the front entry, and re-measures the
    /// width every [`WINDOW`] pops.
    #[inline]
    fn note_update(&mut self, g: usize) {
        let Some((front, t)) = self.heap.peek() else {
            return;
        };
        if front != g {
            return;
        }
        let t = t.into_inner();
        if self.window_pops == 0 {
            self.window_start = t;
        }
        self.window_pops += 1;
        self.pops_since_rebuild += 1;
        if self.window_pops <= WINDOW {
            return;
        }
        let between = (t - self.window_start) / WINDOW as f64;
        self.window_pops = 0;
        if !(between > 0.0 && between.is_finite()) {
            return;
        }
        let width = POPS_PER_BUCKET * between;
        let off = self.heap_only || !(0.5..=2.0).contains(&(width / self.width));
        if off && (self.heap_only || self.pops_since_rebuild >= self.grains as u64 / 2) {
            self.pending_width = Some(width);
        }
    }

    /// After an update: a pending rebuild, then the heap refilled from the
    /// next non-empty bucket if it ran empty.
    #[inline]
    fn settle(&mut self) {
        if let Some(width) = self.pending_width.take() {
            self.rebuild(width);
        }
        if self.heap.peek().is_none() && self.len > 0 {
            self.advance();
        }
    }

    /// Moves on to the next non-empty bucket (the heap is empty, the
    /// calendar is not).
    fn advance(&mut self) {
        let mut empty = 0;
        while self.heap.peek().is_none() {
            if empty > self.ring {
                // A whole turn found nothing: all entries are in the
                // overflow. Start again from the earliest one.
                let width = self.width.max(self.half_spread() / (self.ring - 1) as f64);
                self.rebuild(width);
                return;
            }
            self.set_current(self.current + 1);
            if self.current >= self.next_lap {
                self.drain_overflow();
            }
            let slot = self.current as usize & (self.ring - 1);
            let mut g = std::mem::replace(&mut self.heads[slot], NIL);
            while g != NIL {
                let next = self.nodes[g as usize].next;
                self.link(g as usize, Place::Heap);
                g = next;
            }
            empty += 1;
        }
    }

    /// Moves the overflow entries that now fall into the ring (or the
    /// current bucket) to their places.
    fn drain_overflow(&mut self) {
        self.next_lap = self.current + self.ring as u64;
        let mut g = self.heads[self.ring];
        while g != NIL {
            let next = self.nodes[g as usize].next;
            let place = self.place_of(self.nodes[g as usize].time.into_inner());
            if place != Place::List(self.ring) {
                self.unlink(g as usize);
                self.link(g as usize, place);
            }
            g = next;
        }
    }

    /// Time from the earliest entry to the median finite one, s.
    fn half_spread(&self) -> f64 {
        let mut times: Vec<f64> = self
            .nodes
            .iter()
            .filter(|node| node.prev != ABSENT)
            .map(|node| node.time.into_inner())
            .filter(|t| t.is_finite())
            .collect();
        if times.is_empty() {
            return 0.0;
        }
        let half = times.len() / 2;
        let (_, median, _) = times.select_nth_unstable_by(half, f64::total_cmp);
        let median = *median;
        median - times.iter().copied().fold(f64::INFINITY, f64::min)
    }
}

impl EventCalendar for CalendarQueue {
    fn with_grains(n: usize) -> Self {
        let ring = n.next_power_of_two().max(MIN_RING);
        assert!(
            n + ring < ABSENT as usize,
            "calendar queue: {n} grains is too many"
        );
        CalendarQueue {
            nodes: Vec::new(),
            grains: n,
            heads: vec![NIL; ring + 1],
            // It starts as a plain heap of every grain (room for all of them
            // reserved at once, not doubled into), given back at the first
            // rebuild into buckets.
            heap: IndexedHeap::with_grains(n),
            len: 0,
            ring,
            heap_only: true,
            origin: 0.0,
            width: f64::INFINITY,
            current: 0,
            heap_end: 1.0,
            ring_end: ring as f64,
            next_lap: ring as u64,
            window_pops: 0,
            window_start: 0.0,
            pops_since_rebuild: 0,
            rebuilds: 0,
            pending_width: None,
        }
    }

    fn schedule(&mut self, grain: usize, time: EventTime) {
        self.note_update(grain);
        if self.nodes.is_empty() {
            // The start-up plain heap.
            if self.heap.time_of(grain).is_none() {
                self.len += 1;
            }
            self.heap.schedule(grain, time);
            self.settle();
            return;
        }
        let place = self.place_of(time.into_inner());
        let prev = self.nodes[grain].prev;
        self.nodes[grain].time = time;
        if prev == IN_HEAP && place == Place::Heap {
            self.heap.schedule(grain, time);
        } else {
            if prev == ABSENT {
                self.len += 1;
            } else {
                self.unlink(grain);
            }
            self.link(grain, place);
        }
        self.settle();
    }

    fn cancel(&mut self, grain: usize) {
        if self.nodes.is_empty() {
            // The start-up plain heap.
            if self.heap.time_of(grain).is_some() {
                self.note_update(grain);
                self.heap.cancel(grain);
                self.len -= 1;
                self.settle();
            }
            return;
        }
        if self.nodes[grain].prev == ABSENT {
            return;
        }
        self.note_update(grain);
        self.unlink(grain);
        self.nodes[grain].prev = ABSENT;
        self.len -= 1;
        self.settle();
    }

    fn peek(&self) -> Option<(usize, EventTime)> {
        self.heap.peek()
    }

    fn time_of(&self, grain: usize) -> Option<EventTime> {
        if self.nodes.is_empty() {
            return self.heap.time_of(grain);
        }
        let node = self.nodes[grain];
        (node.prev != ABSENT).then_some(node.time)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn at(t: f64) -> EventTime {
        EventTime::new(t).unwrap()
    }

    /// The order the calendar must give, found by brute force: the entry
    /// with the smallest time, then the smallest grain index.
    #[derive(Default)]
    struct Brute(Vec<Option<f64>>);

    impl Brute {
        fn schedule(&mut self, g: usize, t: f64) {
            if self.0.len() <= g {
                self.0.resize(g + 1, None);
            }
            self.0[g] = Some(t);
        }
        fn cancel(&mut self, g: usize) {
            if g < self.0.len() {
                self.0[g] = None;
            }
        }
        fn front(&self) -> Option<(usize, f64)> {
            let mut best: Option<(usize, f64)> = None;
            for (g, t) in self.0.iter().enumerate() {
                if let Some(t) = *t {
                    if best.is_none_or(|(_, b)| t < b) {
                        best = Some((g, t));
                    }
                }
            }
            best
        }
    }

    /// Schedules `g` at `t` in the calendar and in the brute force.
    fn schedule_both(cal: &mut CalendarQueue, brute: &mut Brute, g: usize, t: f64) {
        cal.schedule(g, at(t));
        brute.schedule(g, t);
    }

    /// The hold model: `pops` times, checks the front against the brute
    /// force and puts it back up to `longest` later.
    fn hold(
        cal: &mut CalendarQueue,
        brute: &mut Brute,
        rng: &mut rand_xoshiro::Xoshiro256PlusPlus,
        pops: usize,
        longest: f64,
    ) {
        for _ in 0..pops {
            let (g, t) = cal.peek().unwrap();
            assert_eq!(Some((g, t.into_inner())), brute.front());
            let later = t.into_inner() + rng.random_range(0.0..longest);
            schedule_both(cal, brute, g, later);
        }
    }

    /// Pops everything, returning `(grain, time)` in order.
    fn drain(cal: &mut CalendarQueue) -> Vec<(usize, f64)> {
        let mut out = Vec::new();
        while let Some((g, t)) = cal.peek() {
            out.push((g, t.into_inner()));
            cal.cancel(g);
        }
        out
    }

    /// Entries sorted by time, then grain: the order to expect.
    fn sorted(entries: &[(usize, f64)]) -> Vec<(usize, f64)> {
        let mut v = entries.to_vec();
        v.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        v
    }

    #[test]
    fn far_events_wait_in_the_overflow_and_come_out_in_order() {
        let n = 40;
        let mut cal = CalendarQueue::with_grains(n);
        // Times growing as g^3: most lie far beyond a ring of 64 buckets
        // of width 1; two are at infinity (they tie: by index).
        let entries: Vec<(usize, f64)> = (0..n)
            .map(|g| {
                let t = if g % 17 == 5 {
                    f64::INFINITY
                } else {
                    (g * g * g) as f64
                };
                (g, t)
            })
            .collect();
        for &(g, t) in &entries {
            cal.schedule(g, at(t));
        }
        cal.rebuild(1.0);
        assert_eq!(cal.ring, 64);
        let beyond = entries.iter().filter(|e| e.1 >= 64.0).count();
        assert_eq!(cal.overflow_len(), beyond);
        assert!(beyond > n / 2);
        assert_eq!(drain(&mut cal), sorted(&entries));
    }

    #[test]
    fn the_ring_turns_many_times_without_reordering() {
        // The classic hold model: pop the front, put it back a random
        // interval later, up to 2.5 turns of the ring ahead.
        let n = 16;
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let mut cal = CalendarQueue::with_grains(n);
        let mut brute = Brute::default();
        for g in 0..n {
            let t = rng.random_range(0.0..10.0);
            schedule_both(&mut cal, &mut brute, g, t);
        }
        cal.rebuild(1.0);
        let turns_before = cal.current / cal.ring as u64;
        hold(&mut cal, &mut brute, &mut rng, 20_000, 40.0);
        // The width follows the pop rate (n / 20 per unit time), so the
        // ring has turned many times.
        assert!(cal.current / cal.ring as u64 > turns_before + 10);
    }

    #[test]
    fn equal_times_come_out_by_grain_index_wherever_they_wait() {
        let n = 30;
        let mut cal = CalendarQueue::with_grains(n);
        let mut entries = Vec::new();
        // Ten grains at each of t = 0 (current bucket), 5 (the ring) and
        // 1000 (overflow), scheduled in a scrambled order.
        for k in 0..n {
            let g = (k * 7) % n;
            let t = [0.0, 5.0, 1000.0][g % 3];
            entries.push((g, t));
        }
        for &(g, t) in &entries {
            cal.schedule(g, at(t));
        }
        cal.rebuild(1.0);
        assert_eq!(cal.overflow_len(), 10);
        // An entry at the current time joins the front, ordered by index.
        cal.schedule(29, at(0.0));
        entries.retain(|e| e.0 != 29);
        entries.push((29, 0.0));
        assert_eq!(drain(&mut cal), sorted(&entries));
    }

    #[test]
    fn removal_from_every_place_keeps_the_rest_in_order() {
        let n = 50;
        let mut cal = CalendarQueue::with_grains(n);
        let entries: Vec<(usize, f64)> = (0..n).map(|g| (g, (g % 25) as f64 * 3.0)).collect();
        for &(g, t) in &entries {
            cal.schedule(g, at(t));
        }
        cal.rebuild(1.0);
        // Remove the front, a ring entry, an overflow entry, a grain
        // without an entry and the same grain twice.
        for g in [0, 10, 24, 24, 49] {
            cal.cancel(g);
        }
        assert_eq!(cal.time_of(24), None);
        assert_eq!(cal.time_of(23), Some(at(69.0)));
        let rest: Vec<(usize, f64)> = entries
            .iter()
            .copied()
            .filter(|e| ![0, 10, 24, 49].contains(&e.0))
            .collect();
        assert_eq!(drain(&mut cal), sorted(&rest));
        assert_eq!(cal.len, 0);
    }

    #[test]
    fn the_width_follows_the_measured_time_between_pops() {
        // Hold model with intervals uniform in [0, 2m): each of the n
        // grains pops every m on average, so pops are m / n apart and the
        // width should settle near POPS_PER_BUCKET m / n.
        let n = 200;
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
        let mut cal = CalendarQueue::with_grains(n);
        let mut brute = Brute::default();
        for g in 0..n {
            schedule_both(&mut cal, &mut brute, g, g as f64 * 1e-3);
        }
        assert!(cal.bucket_width().is_infinite(), "starts as a plain heap");
        for m in [1.0, 1e-3, 10.0] {
            // Every grain re-predicted at the change (as at a field change).
            let now = cal.peek().unwrap().1.into_inner();
            for g in 0..n {
                let t = now + rng.random_range(0.0..2.0 * m);
                schedule_both(&mut cal, &mut brute, g, t);
            }
            hold(&mut cal, &mut brute, &mut rng, 30_000, 2.0 * m);
            let expected = POPS_PER_BUCKET * m / n as f64;
            let ratio = cal.bucket_width() / expected;
            assert!(
                (0.5..=2.0).contains(&ratio),
                "mean interval {m}: width {} for {expected}",
                cal.bucket_width()
            );
        }
        assert!(cal.rebuilds() >= 3);
    }

    #[test]
    fn an_empty_ring_starts_again_from_the_earliest_entry() {
        let n = 20;
        let mut cal = CalendarQueue::with_grains(n);
        let entries: Vec<(usize, f64)> = (0..n).map(|g| (g, 1e6 + g as f64 * 1e3)).collect();
        cal.schedule(0, at(0.0));
        cal.rebuild(1.0);
        for &(g, t) in &entries[1..] {
            cal.schedule(g, at(t));
        }
        assert_eq!(cal.overflow_len(), n - 1);
        // Popping grain 0 leaves only overflow entries: the buckets are
        // rebuilt at 1e6 + 1e3, wide enough for half of them.
        cal.cancel(0);
        assert!(cal.overflow_len() < n / 2);
        assert_eq!(drain(&mut cal), sorted(&entries[1..]));
    }

    #[test]
    fn random_updates_match_brute_force() {
        let n = 64;
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        let mut cal = CalendarQueue::with_grains(n);
        let mut brute = Brute::default();
        let mut now = 0.0;
        for k in 0..50_000 {
            let g = rng.random_range(0..n);
            match rng.random_range(0..10) {
                // Coarse times make ties; some land at "now", some far off.
                0..=5 => {
                    let t = now + (rng.random_range(0..40) as f64) * 0.25;
                    schedule_both(&mut cal, &mut brute, g, t);
                }
                6 => {
                    let t = now + rng.random_range(0.0..1e4);
                    schedule_both(&mut cal, &mut brute, g, t);
                }
                7 => {
                    cal.cancel(g);
                    brute.cancel(g);
                }
                _ => {
                    if let Some((front, t)) = cal.peek() {
                        now = t.into_inner();
                        cal.cancel(front);
                        brute.cancel(front);
                    }
                }
            }
            let front = cal.peek().map(|(g, t)| (g, t.into_inner()));
            assert_eq!(front, brute.front(), "operation {k}");
        }
        assert!(cal.rebuilds() > 0);
    }
}
