//! The speed floor: a minimal, exact event-driven simulation of identical
//! elastic hard spheres in a cubic periodic box, written the way the
//! fastest published event-driven codes are (per-particle neighbour lists
//! with a skin, one event per particle in a calendar queue, collision
//! counters for invalidation; Donev, Torquato and Stillinger, J. Comput.
//! Phys. 202, 737 (2005); Smallenburg, Eur. Phys. J. E 45, 22 (2022), whose
//! "Single" code has the same structure).
//!
//! It owns nothing of edgran and uses none of its engine: it exists to
//! measure how fast the leanest correct hard-sphere loop runs on a given
//! machine (issue 3 point 8), so that edgran's own speed can be judged
//! against the host, not against a number. Only the initial state may come
//! from edgran ([`Floor::from_engine`]), so that both start alike.
//!
//! The design, in the order an event touches it:
//! - each particle's state is kept at its own time (`r` at `t`, velocity
//!   `v`), brought forward only when the particle takes part in an event
//!   (lazy update); one particle is one 64-byte cache line;
//! - each particle has one pending event, the earlier of its first
//!   collision with a listed neighbour and its skin exit, filed in a
//!   calendar queue (a ring of time buckets of about two events each, so
//!   that filing and popping cost a few operations, not `log2 N`
//!   compares; no stale entries pile up: a particle's new prediction
//!   replaces its entry);
//! - a collision prediction is valid while the partner's collision counter
//!   is what it was when predicted; a stale one is re-predicted when it
//!   comes up;
//! - neighbour lists hold, for each particle, the particles whose list
//!   centres lie within `sigma + skin`: two particles that each stay within
//!   `skin / 2` of their centres cannot touch unless listed. A particle that
//!   leaves its sphere (skin exit, an event like a collision) gets a new
//!   centre and a new list at once, from a cell grid of the centres (cells
//!   of at least `sigma + skin`), and is entered into its new neighbours'
//!   lists; nobody else is re-predicted, since the pairs that changed all
//!   contain the particle that just scanned them;
//! - a pair test brings the neighbour forward to the particle's time,
//!   takes the minimum image (only for particles near the box faces: the
//!   others and all their neighbours are in one image), rejects receding
//!   pairs (`b = dr . dv >= 0`), pairs whose contact cannot come before the
//!   best so far (the root is at least `c / (-2 b)`) and misses (negative
//!   discriminant), and only then takes the root
//!   `tau = c / (-b + sqrt(b^2 - dv^2 c))`, `c = dr^2 - sigma^2` (the
//!   cancellation-free form of the smaller root).
//!
//! Everything is `f64`; a collision exchanges the normal velocity
//! components along the actual separation, so the kinetic energy is kept
//! to round-off.

use std::f64::consts::PI;

/// The list skin, in `sigma`, that costs the fewest instructions per
/// collision at N = 4000 (callgrind, `examples/floor_cost_per_event.rs`;
/// skins 0.4-0.7 at eta = 0.45, 0.4-0.8 at eta = 0.26): a larger skin
/// means longer lists, a smaller one more list rebuilds.
pub fn skin_for(eta: f64) -> f64 {
    if eta >= 0.35 {
        0.5
    } else {
        0.8
    }
}

/// The partner of an event that is a skin exit, not a collision.
const SKIN_EXIT: u32 = u32::MAX;

/// Neighbour-list slots per particle (at `skin = sigma` and `eta = 0.45`
/// a list holds about 30 particles).
const LIST_SLOTS: usize = 64;

/// Slots per cell of the centre grid (at `eta = 0.45` a cell of side
/// `sigma + skin` holds `0.86 (1 + skin / sigma)^3` centres on average).
const CELL_SLOTS: usize = 24;

/// One particle, one cache line: what a pair test reads first.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(64))]
struct Particle {
    /// Position at `t` (brought into the box only at a list rebuild).
    r: [f64; 3],
    /// The particle's own time.
    t: f64,
    /// Velocity.
    v: [f64; 3],
    /// Collisions so far: a prediction against this particle made with an
    /// older count is stale.
    collisions: u32,
    /// Cell of the list centre.
    cell: u32,
}

/// A particle's pending event (its time is in the calendar).
#[derive(Clone, Copy, Debug)]
struct Event {
    /// The collision partner, or [`SKIN_EXIT`].
    partner: u32,
    /// The partner's collision count when predicted.
    partner_collisions: u32,
}

/// A list centre in the centre grid.
#[derive(Clone, Copy, Debug, Default)]
struct CellEntry {
    centre: [f64; 3],
    particle: u32,
}

/// No particle (end of a bucket list).
const NONE: u32 = u32::MAX;

/// The bucket of a particle not in the calendar.
const UNLISTED: u64 = u64::MAX;

/// A particle's entry in the calendar.
#[derive(Clone, Copy, Debug)]
struct Entry {
    /// Event time.
    time: f64,
    /// Absolute bucket `floor(time / width)` (or [`UNLISTED`]).
    bucket: u64,
    /// Neighbours in the bucket's doubly linked list.
    next: u32,
    prev: u32,
}

/// A calendar queue over the particles' event times (Brown, Commun. ACM
/// 31, 1220 (1988); the "event calendar" of the fast hard-sphere codes): a
/// ring of buckets of equal width, each an unsorted doubly linked list of
/// the particles whose event falls in it; the next event is the earliest
/// of the first non-empty bucket. With about two events per bucket a set
/// and a pop cost a few operations each, not `log2 N` compares; an event
/// beyond the ring's span waits in its bucket for its lap.
struct Calendar {
    inv_width: f64,
    /// Buckets in the ring minus one (a power of two minus one).
    mask: u64,
    heads: Vec<u32>,
    entries: Vec<Entry>,
    /// The absolute bucket being served.
    current: u64,
}

impl Calendar {
    /// A calendar of `2N` (rounded up to a power of two) buckets of
    /// `width`, all particles unlisted.
    fn new(n: usize, width: f64) -> Self {
        let buckets = (2 * n).next_power_of_two();
        let unlisted = Entry {
            time: f64::INFINITY,
            bucket: UNLISTED,
            next: NONE,
            prev: NONE,
        };
        Calendar {
            inv_width: 1.0 / width,
            mask: buckets as u64 - 1,
            heads: vec![NONE; buckets],
            entries: vec![unlisted; n],
            current: 0,
        }
    }

    /// The next event: its time and particle (the earliest of the first
    /// bucket holding an event of its own lap).
    #[inline]
    fn first(&mut self) -> (f64, usize) {
        loop {
            let mut e = self.heads[(self.current & self.mask) as usize];
            let (mut time, mut first) = (f64::INFINITY, NONE);
            while e != NONE {
                let entry = &self.entries[e as usize];
                if entry.bucket == self.current && entry.time < time {
                    (time, first) = (entry.time, e);
                }
                e = entry.next;
            }
            if first != NONE {
                return (time, first as usize);
            }
            self.current += 1;
        }
    }

    /// Sets particle `i`'s event time: out of its old bucket, into the new
    /// one's list (never a bucket already served).
    #[inline]
    fn set(&mut self, i: usize, time: f64) {
        let Entry {
            bucket, next, prev, ..
        } = self.entries[i];
        if bucket != UNLISTED {
            if prev == NONE {
                self.heads[(bucket & self.mask) as usize] = next;
            } else {
                self.entries[prev as usize].next = next;
            }
            if next != NONE {
                self.entries[next as usize].prev = prev;
            }
        }
        // Through i64: one conversion instruction (times are far below 2^63 widths).
        let bucket = ((time * self.inv_width) as i64 as u64).clamp(self.current, UNLISTED - 1);
        let head = &mut self.heads[(bucket & self.mask) as usize];
        let next = *head;
        *head = i as u32;
        if next != NONE {
            self.entries[next as usize].prev = i as u32;
        }
        self.entries[i] = Entry {
            time,
            bucket,
            next,
            prev: NONE,
        };
    }
}

/// Operation counts since the start (one integer add each).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FloorCounters {
    /// Collisions (physical events, once per pair).
    pub collisions: u64,
    /// Stale collisions popped and re-predicted.
    pub stale: u64,
    /// Skin exits (one list rebuilt each).
    pub rebuilds: u64,
    /// Particle predictions.
    pub predictions: u64,
    /// Pair tests (list entries scanned by predictions).
    pub pair_tests: u64,
}

/// The floor simulation: `N` identical elastic hard spheres of diameter
/// `sigma` in a periodic cube of side `side`.
pub struct Floor {
    particles: Vec<Particle>,
    events: Vec<Event>,
    calendar: Calendar,
    /// List centres (inside the box).
    centres: Vec<[f64; 3]>,
    /// Neighbour lists, [`LIST_SLOTS`] per particle.
    lists: Vec<u32>,
    list_len: Vec<u32>,
    /// Centre grid: [`CELL_SLOTS`] per cell, the centres stored in the
    /// cell so that a rebuild reads them in sequence.
    cell_members: Vec<CellEntry>,
    cell_len: Vec<u32>,
    /// Whether a particle's centre cell is off the grid's boundary (then
    /// it and its listed neighbours are in one periodic image).
    interior: Vec<bool>,
    /// The 27 cells around each cell (itself included).
    stencils: Vec<[u32; 27]>,
    /// Cells per side.
    cells: usize,
    cell_side: f64,
    side: f64,
    inv_side: f64,
    sigma: f64,
    /// `(sigma + skin)^2`: centres closer than this are listed.
    list_range2: f64,
    /// `(skin / 2)^2`: the squared radius of a particle's sphere.
    half_skin2: f64,
    /// Time of the last event processed.
    now: f64,
    counters: FloorCounters,
    /// Whether a collision first prefetches its two particles' listed
    /// neighbours ([`Floor::set_prefetch`]).
    prefetch: bool,
}

impl Floor {
    /// A floor simulation of the particles at `positions` (inside or
    /// outside the box) with `velocities`, all at time 0, in a periodic
    /// cube of side `side`, diameter `sigma`, list skin `skin`.
    ///
    /// Panics if the box is too small for the cell grid (3 cells per
    /// side) or a list or cell overflows.
    pub fn new(
        positions: &[[f64; 3]],
        velocities: &[[f64; 3]],
        side: f64,
        sigma: f64,
        skin: f64,
    ) -> Self {
        let n = positions.len();
        assert_eq!(n, velocities.len(), "one velocity per position");
        let cells = (side / (sigma + skin)).floor() as usize;
        assert!(cells >= 3, "box too small for a 3x3x3 cell stencil");
        let mut floor = Floor {
            particles: Vec::with_capacity(n),
            events: vec![
                Event {
                    partner: SKIN_EXIT,
                    partner_collisions: 0,
                };
                n
            ],
            calendar: Calendar::new(n, 1.0),
            centres: vec![[0.0; 3]; n],
            lists: vec![0; n * LIST_SLOTS],
            list_len: vec![0; n],
            cell_members: vec![CellEntry::default(); cells * cells * cells * CELL_SLOTS],
            cell_len: vec![0; cells * cells * cells],
            stencils: stencils(cells),
            interior: vec![false; n],
            cells,
            cell_side: side / cells as f64,
            side,
            inv_side: 1.0 / side,
            sigma,
            list_range2: (sigma + skin) * (sigma + skin),
            half_skin2: 0.25 * skin * skin,
            now: 0.0,
            counters: FloorCounters::default(),
            prefetch: false,
        };
        for (r, v) in positions.iter().zip(velocities) {
            floor.particles.push(Particle {
                r: *r,
                t: 0.0,
                v: *v,
                collisions: 0,
                cell: u32::MAX,
            });
        }
        for i in 0..n {
            floor.wrap_and_centre(i);
            let cell = floor.cell_of(floor.centres[i]);
            floor.enter_cell(i, cell);
        }
        for i in 0..n {
            floor.build_list(i, false);
        }
        // About two events per bucket: the events come at about 1.6 per
        // collision, N omega_E / 2 collisions per unit time.
        floor.calendar = Calendar::new(n, 2.5 / (n as f64 * floor.enskog_frequency()));
        for i in 0..n {
            floor.predict(i);
        }
        floor
    }

    /// The same start as edgran's hard-sphere bench box
    /// ([`edgran::experiments::perf::hard_sphere_box`]: FCC lattice, seed 1), read from
    /// the engine's state at time 0.
    pub fn from_engine(n: usize, eta: f64, skin_in_sigma: f64) -> Self {
        let sim = edgran::experiments::perf::hard_sphere_box(n, eta).expect("the bench box builds");
        let sigma = 2.0 * sim.grains()[0].radius;
        let side = sim.params().size[0];
        let (positions, velocities): (Vec<[f64; 3]>, Vec<[f64; 3]>) = (0..n)
            .map(|i| {
                let (r, v) = sim.state_of(i, 0.0);
                ([r.x, r.y, r.z], [v.x, v.y, v.z])
            })
            .unzip();
        Floor::new(&positions, &velocities, side, sigma, skin_in_sigma * sigma)
    }

    /// With `on`, a collision first asks the memory system for the lines
    /// of both particles' listed neighbours (`edgran::platform::prefetch`, as the
    /// engine does from 8 000 grains on), so that their misses overlap the
    /// collision and each other; off by default, the published codes'
    /// loop. A hint only: the trajectories are the same.
    #[allow(dead_code)] // the benches run the published loop; the example sets it
    pub fn set_prefetch(&mut self, on: bool) {
        self.prefetch = on;
    }

    /// Starts loading the neighbours of `i`'s list.
    fn prefetch_neighbours(&self, i: usize) {
        let len = self.list_len[i] as usize;
        for &j in &self.lists[i * LIST_SLOTS..i * LIST_SLOTS + len] {
            edgran::platform::prefetch::prefetch_read(&self.particles[j as usize]);
        }
    }

    /// Processes events until `collisions` more collisions have happened.
    pub fn run(&mut self, collisions: u64) {
        let target = self.counters.collisions + collisions;
        while self.counters.collisions < target {
            self.step();
        }
    }

    /// Processes the next event.
    #[inline]
    fn step(&mut self) {
        let (time, i) = self.calendar.first();
        self.now = time;
        let event = self.events[i];
        self.advance(i, time);
        if event.partner == SKIN_EXIT {
            self.counters.rebuilds += 1;
            self.build_list(i, true);
            self.predict(i);
            return;
        }
        let j = event.partner as usize;
        if self.particles[j].collisions != event.partner_collisions {
            self.counters.stale += 1;
            self.predict(i);
            return;
        }
        if self.prefetch {
            self.prefetch_neighbours(i);
            self.prefetch_neighbours(j);
        }
        self.advance(j, time);
        self.collide(i, j);
        self.predict(i);
        self.predict(j);
    }

    /// Brings particle `i` forward to `t` on its straight line.
    #[inline]
    fn advance(&mut self, i: usize, t: f64) {
        let p = &mut self.particles[i];
        let dt = t - p.t;
        for k in 0..3 {
            p.r[k] += p.v[k] * dt;
        }
        p.t = t;
    }

    /// The minimum image of a separation ([`image`]).
    #[inline]
    fn image(&self, d: f64) -> f64 {
        image(d, self.side, self.inv_side)
    }

    /// A separation, as its minimum image if `WRAP`.
    #[inline]
    fn separation<const WRAP: bool>(&self, d: f64) -> f64 {
        separation::<WRAP>(d, self.side, self.inv_side)
    }

    /// Elastic collision of `i` and `j`, both at the same time and in
    /// contact: the velocity components along the separation are swapped.
    fn collide(&mut self, i: usize, j: usize) {
        self.counters.collisions += 1;
        let (pi, pj) = (self.particles[i], self.particles[j]);
        let dr: [f64; 3] = std::array::from_fn(|k| self.image(pj.r[k] - pi.r[k]));
        let b: f64 = (0..3).map(|k| dr[k] * (pj.v[k] - pi.v[k])).sum();
        let dr2: f64 = dr.iter().map(|d| d * d).sum();
        let kick = b / dr2;
        for (k, d) in dr.iter().enumerate() {
            self.particles[i].v[k] += kick * d;
            self.particles[j].v[k] -= kick * d;
        }
        self.particles[i].collisions += 1;
        self.particles[j].collisions += 1;
    }

    /// Predicts particle `i`'s next event (it is at the current time) and
    /// files it in the calendar.
    #[inline]
    fn predict(&mut self, i: usize) {
        if self.interior[i] {
            self.predict_with::<false>(i)
        } else {
            self.predict_with::<true>(i)
        }
    }

    /// [`Floor::predict`], with minimum images (`WRAP`) or without: a
    /// particle whose centre cell is not on the grid's boundary has all its
    /// listed neighbours in its own image (their centres are within one
    /// cell of its own, and each position within `skin / 2` of its centre,
    /// unwrapped since).
    #[inline]
    fn predict_with<const WRAP: bool>(&mut self, i: usize) {
        self.counters.predictions += 1;
        let pi = self.particles[i];
        let t = pi.t;
        let mut best_delay = self.skin_exit_delay(i);
        let mut event = Event {
            partner: SKIN_EXIT,
            partner_collisions: 0,
        };
        let s2 = self.sigma * self.sigma;
        let len = self.list_len[i] as usize;
        self.counters.pair_tests += len as u64;
        for &j in &self.lists[i * LIST_SLOTS..i * LIST_SLOTS + len] {
            let pj = &self.particles[j as usize];
            let dt = t - pj.t;
            let dx = self.separation::<WRAP>(pj.r[0] + pj.v[0] * dt - pi.r[0]);
            let dy = self.separation::<WRAP>(pj.r[1] + pj.v[1] * dt - pi.r[1]);
            let dz = self.separation::<WRAP>(pj.r[2] + pj.v[2] * dt - pi.r[2]);
            let (ux, uy, uz) = (pj.v[0] - pi.v[0], pj.v[1] - pi.v[1], pj.v[2] - pi.v[2]);
            let b = dx * ux + dy * uy + dz * uz;
            if b >= 0.0 {
                continue; // receding
            }
            let c = dx * dx + dy * dy + dz * dz - s2;
            // The root is at least c / (-2 b) (as sqrt(disc) <= -b for
            // c >= 0): a pair that cannot beat the best so far is dropped
            // before the square root.
            if c > -2.0 * b * best_delay {
                continue;
            }
            let u2 = ux * ux + uy * uy + uz * uz;
            let disc = b * b - u2 * c;
            if disc < 0.0 {
                continue; // passes by
            }
            // Contact at t + tau; an overlap from round-off (c < 0)
            // collides at once.
            let tau = (c / (disc.sqrt() - b)).max(0.0);
            if tau < best_delay {
                best_delay = tau;
                event = Event {
                    partner: j,
                    partner_collisions: pj.collisions,
                };
            }
        }
        self.events[i] = event;
        self.calendar.set(i, t + best_delay);
    }

    /// Time until particle `i` leaves the sphere of radius `skin / 2`
    /// around its list centre (the larger root; `r` and the centre are in
    /// the same image, both set at the rebuild).
    #[inline]
    fn skin_exit_delay(&self, i: usize) -> f64 {
        let p = &self.particles[i];
        let c = &self.centres[i];
        let d = [p.r[0] - c[0], p.r[1] - c[1], p.r[2] - c[2]];
        let v2 = p.v[0] * p.v[0] + p.v[1] * p.v[1] + p.v[2] * p.v[2];
        let b = d[0] * p.v[0] + d[1] * p.v[1] + d[2] * p.v[2];
        let c = d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - self.half_skin2;
        let root = (b * b - v2 * c).max(0.0).sqrt();
        // Cancellation-free: c <= 0 inside the sphere.
        if b > 0.0 {
            (-c / (b + root)).max(0.0)
        } else {
            (root - b) / v2
        }
    }

    /// Moves particle `i`'s position into the box and makes it the list
    /// centre.
    fn wrap_and_centre(&mut self, i: usize) {
        let p = &mut self.particles[i];
        for k in 0..3 {
            p.r[k] -= self.side * (p.r[k] * self.inv_side).floor();
            if p.r[k] >= self.side {
                p.r[k] -= self.side; // -tiny wrapped to side
            }
        }
        self.centres[i] = p.r;
    }

    /// The cell holding a centre inside the box.
    fn cell_of(&self, c: [f64; 3]) -> u32 {
        let m = self.cells;
        let index = |x: f64| ((x / self.cell_side) as usize).min(m - 1);
        ((index(c[0]) * m + index(c[1])) * m + index(c[2])) as u32
    }

    fn enter_cell(&mut self, i: usize, cell: u32) {
        let c = cell as usize;
        let len = self.cell_len[c] as usize;
        assert!(len < CELL_SLOTS, "cell {c} overflows");
        self.cell_members[c * CELL_SLOTS + len] = CellEntry {
            centre: self.centres[i],
            particle: i as u32,
        };
        self.cell_len[c] += 1;
        self.particles[i].cell = cell;
        let m = self.cells;
        let inner = |x: usize| x >= 1 && x + 2 <= m;
        self.interior[i] = inner(c / (m * m)) && inner(c / m % m) && inner(c % m);
    }

    fn leave_cell(&mut self, i: usize) {
        let c = self.particles[i].cell as usize;
        let members = &mut self.cell_members[c * CELL_SLOTS..];
        let len = self.cell_len[c] as usize;
        let k = members[..len]
            .iter()
            .position(|m| m.particle as usize == i)
            .expect("a particle is in its cell");
        members[k] = members[len - 1];
        self.cell_len[c] -= 1;
    }

    /// Removes `i` from `j`'s list.
    fn unlist(&mut self, j: usize, i: u32) {
        let list = &mut self.lists[j * LIST_SLOTS..];
        let len = self.list_len[j] as usize;
        if let Some(k) = list[..len].iter().position(|&m| m == i) {
            list[k] = list[len - 1];
            self.list_len[j] -= 1;
        }
    }

    /// Appends `j` to `i`'s list.
    fn list(&mut self, i: usize, j: u32) {
        let len = self.list_len[i] as usize;
        assert!(len < LIST_SLOTS, "neighbour list of {i} overflows");
        self.lists[i * LIST_SLOTS + len] = j;
        self.list_len[i] += 1;
    }

    /// Rebuilds `i`'s neighbour list around a new centre (its present
    /// position). With `symmetric`, `i` also leaves its old neighbours'
    /// lists and enters its new ones' (at the start every list is built
    /// whole, so each pair is found from both sides).
    fn build_list(&mut self, i: usize, symmetric: bool) {
        if symmetric {
            for k in 0..self.list_len[i] as usize {
                let j = self.lists[i * LIST_SLOTS + k] as usize;
                self.unlist(j, i as u32);
            }
            self.leave_cell(i);
            self.wrap_and_centre(i);
            let cell = self.cell_of(self.centres[i]);
            self.enter_cell(i, cell);
        }
        if self.interior[i] {
            self.scan_cells::<false>(i, symmetric)
        } else {
            self.scan_cells::<true>(i, symmetric)
        }
    }

    /// The cell scan of [`Floor::build_list`], with minimum images
    /// (`WRAP`) or without (see [`Floor::predict_with`]). Reads the
    /// tables through slices (no bounds check per entry).
    fn scan_cells<const WRAP: bool>(&mut self, i: usize, symmetric: bool) {
        let ci = self.centres[i];
        let (side, inv_side, range2) = (self.side, self.inv_side, self.list_range2);
        let list = &mut self.lists[i * LIST_SLOTS..(i + 1) * LIST_SLOTS];
        let mut len = 0;
        for &c in &self.stencils[self.particles[i].cell as usize] {
            let c = c as usize;
            let members = &self.cell_members[c * CELL_SLOTS..][..self.cell_len[c] as usize];
            for entry in members {
                let d = |k: usize| separation::<WRAP>(entry.centre[k] - ci[k], side, inv_side);
                let (dx, dy, dz) = (d(0), d(1), d(2));
                if dx * dx + dy * dy + dz * dz < range2 && entry.particle as usize != i {
                    assert!(len < LIST_SLOTS, "neighbour list of {i} overflows");
                    list[len] = entry.particle;
                    len += 1;
                }
            }
        }
        self.list_len[i] = len as u32;
        if symmetric {
            for k in 0..len {
                let j = self.lists[i * LIST_SLOTS + k];
                self.list(j as usize, i as u32);
            }
        }
    }

    /// Operation counts so far.
    pub fn counters(&self) -> FloorCounters {
        self.counters
    }

    /// Time of the last event processed.
    pub fn time(&self) -> f64 {
        self.now
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.particles.len()
    }

    /// Sum of the squared velocities (kinetic energy over m / 2).
    pub fn sum_v2(&self) -> f64 {
        self.particles
            .iter()
            .map(|p| p.v.iter().map(|v| v * v).sum::<f64>())
            .sum()
    }

    /// Total velocity (momentum over m).
    pub fn sum_v(&self) -> [f64; 3] {
        let mut s = [0.0; 3];
        for p in &self.particles {
            for (s, v) in s.iter_mut().zip(p.v) {
                *s += v;
            }
        }
        s
    }

    /// The smallest pair distance over all pairs at the time of the next
    /// event, in units of `sigma` (a brute-force check, `O(N^2)`,
    /// independent of the lists and cells). Brings every particle to that
    /// time, which leaves the trajectories unchanged.
    pub fn min_distance_in_sigma(&mut self) -> f64 {
        let t = self.calendar.first().0;
        for i in 0..self.particles.len() {
            self.advance(i, t);
        }
        let mut min2 = f64::INFINITY;
        for (i, pi) in self.particles.iter().enumerate() {
            for pj in &self.particles[i + 1..] {
                let d2: f64 = (0..3).map(|k| self.image(pj.r[k] - pi.r[k]).powi(2)).sum();
                min2 = min2.min(d2);
            }
        }
        min2.sqrt() / self.sigma
    }

    /// Enskog's collision frequency per particle,
    /// `omega_E = 4 sqrt(pi) n sigma^2 g(sigma) sqrt(kT / m)`, with the
    /// Carnahan-Starling contact value `g = (1 - eta/2) / (1 - eta)^3` and
    /// `kT / m = <|v - <v>|^2> / 3` from the present velocities.
    pub fn enskog_frequency(&self) -> f64 {
        let n = self.len() as f64;
        let density = n / self.side.powi(3);
        let eta = density * PI / 6.0 * self.sigma.powi(3);
        let g = (1.0 - 0.5 * eta) / (1.0 - eta).powi(3);
        let mean = self.sum_v().map(|s| s / n);
        let kt_over_m = (self.sum_v2() / n - mean.iter().map(|m| m * m).sum::<f64>()) / 3.0;
        4.0 * PI.sqrt() * density * self.sigma.powi(2) * g * kt_over_m.sqrt()
    }
}

/// `d - side * round(d / side)`: the minimum image of a separation
/// (`inv_side = 1 / side`).
#[inline]
fn image(d: f64, side: f64, inv_side: f64) -> f64 {
    d - side * (d * inv_side).round_ties_even()
}

/// A separation, as its minimum image if `WRAP`.
#[inline]
fn separation<const WRAP: bool>(d: f64, side: f64, inv_side: f64) -> f64 {
    if WRAP {
        image(d, side, inv_side)
    } else {
        d
    }
}

/// The 27 cells around each cell of an `m^3` periodic grid.
fn stencils(m: usize) -> Vec<[u32; 27]> {
    let m = m as isize;
    let index = |x: isize, y: isize, z: isize| {
        ((x.rem_euclid(m) * m + y.rem_euclid(m)) * m + z.rem_euclid(m)) as u32
    };
    let mut out = Vec::with_capacity((m * m * m) as usize);
    for x in 0..m {
        for y in 0..m {
            for z in 0..m {
                let mut s = [0; 27];
                let mut k = 0;
                for ox in -1..=1 {
                    for oy in -1..=1 {
                        for oz in -1..=1 {
                            s[k] = index(x + ox, y + oy, z + oz);
                            k += 1;
                        }
                    }
                }
                out.push(s);
            }
        }
    }
    out
}

/// What [`check`] measured.
#[derive(Clone, Copy, Debug)]
pub struct FloorCheck {
    /// Relative change of the kinetic energy over the whole run.
    pub energy_drift: f64,
    /// Smallest pair distance at the end, in `sigma`.
    pub min_distance: f64,
    /// Collisions per particle per unit time over the measured part.
    pub frequency: f64,
    /// Enskog's frequency ([`Floor::enskog_frequency`]).
    pub enskog: f64,
}

/// Runs `melt` collisions, then `measure` more while timing the collision
/// frequency, and returns the checks of a real simulation: energy drift,
/// smallest distance (brute force), frequency against Enskog.
pub fn check(floor: &mut Floor, melt: u64, measure: u64) -> FloorCheck {
    let e0 = floor.sum_v2();
    floor.run(melt);
    let (t0, c0) = (floor.time(), floor.counters().collisions);
    floor.run(measure);
    let (t1, c1) = (floor.time(), floor.counters().collisions);
    let frequency = 2.0 * (c1 - c0) as f64 / (floor.len() as f64 * (t1 - t0));
    FloorCheck {
        energy_drift: (floor.sum_v2() - e0).abs() / e0,
        min_distance: floor.min_distance_in_sigma(),
        frequency,
        enskog: floor.enskog_frequency(),
    }
}
