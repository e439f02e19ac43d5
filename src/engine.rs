//! The event loop (DynamO's scheduler): pops the earliest pending event,
//! checks it is still valid, applies the physics, re-predicts.
//!
//! Owns the grains, their pending events, the calendar and the cell grid
//! or the neighbour lists (in a box periodic on all sides, of near-equal
//! grains).
//! What an event does to a grain is the physics of docs/model.md, applied here;
//! when events happen is asked of `predict`; output goes to an
//! [`EventHandler`]. Each grain has one pending event; a collision pending
//! on a grain records its partner's version, and is stale once the partner's
//! trajectory has changed (it is then re-predicted instead of applied).

use crate::calendar::{event_time, Calendar};
use crate::cells::{CellGrid, NeighborCell};

use crate::charge::{Screening, ScreeningKernel};
use crate::cohesion::Breakaway;
use crate::error::{Error, Result};
use crate::events::{EventHandler, EventKind, EventRecord};
use crate::grain::{Grain, Phase};
use crate::image_zones::{ImageZones, ZoneExitStatus};
use crate::lanes::{F64x2, Vec3x2};
use crate::neighbor_list::{Neighbor, NeighborLists, IMAGES};
use crate::neighbors::RestingGrid;
use crate::params::Parameters;
use crate::predict::{
    contact_status_grain_grain, time_of_exit_grain_cell, time_of_exit_grain_sphere,
    time_of_exit_grain_sphere_straight, time_of_impact_grain_grain,
    time_of_impact_grain_grain_linear, time_of_impact_grain_grain_linear_x2,
    time_of_impact_grain_plates, touch_gap, ContactStatus, PairStatus, PlateStatus, RelativeMotion,
};
use crate::prefetch::prefetch_read;
use crate::scatter::{charge_factor_at_threshold, next_zero_of_field, ThresholdScatter};
use crate::scene::{ChargeExchange, GrainInit, Scene};
use crate::trajectory::{Drive, Flight};
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::PI;

mod lone;

/// What a grain waits for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pending {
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
#[derive(Debug, Clone, Copy, PartialEq)]
struct PairCandidate {
    time: f64,
    partner: u32,
    version: u32,
    image: [i8; 3],
    /// Every scanned partner's collisions before this time are known.
    scanned_until: f64,
}

impl PairCandidate {
    const NONE: PairCandidate = PairCandidate {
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
    fn offer(&mut self, t: f64, partner: usize, version: u32, image: [i8; 3], best_time: &mut f64) {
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
#[derive(Debug, Clone, Copy, PartialEq)]
struct RunnerUp {
    /// Its time; with no partner, the scan's horizon.
    time: f64,
    /// The partner's index and, above [`RunnerUp::INDEX_BITS`], its image
    /// code (as in the lists); or [`RunnerUp::HORIZON`], [`RunnerUp::SPENT`].
    /// Packed so that the record takes 16 bytes.
    entry: u32,
    /// The partner's version at the scan.
    version: u32,
}

impl RunnerUp {
    /// Bits of `entry` that hold the partner's index.
    const INDEX_BITS: u32 = 27;
    /// No second collision before `time`, the scan's horizon.
    const HORIZON: u32 = u32::MAX;
    /// Already used, or the last scan was not a hard-sphere list scan: a
    /// stale pop scans again.
    const SPENT: u32 = u32::MAX - 1;
    const NONE: RunnerUp = RunnerUp {
        time: f64::NEG_INFINITY,
        entry: RunnerUp::SPENT,
        version: 0,
    };

    /// The collision with `partner` (in the periodic image of code
    /// `image_code`, see [`IMAGES`], at its `version`) at `time`.
    #[inline(always)]
    fn collision(time: f64, partner: usize, image_code: usize, version: u32) -> Self {
        RunnerUp {
            time,
            entry: partner as u32 | (image_code as u32) << Self::INDEX_BITS,
            version,
        }
    }

    /// The partner and its image, when the runner-up is a collision.
    fn partner(&self) -> Option<(usize, [i8; 3])> {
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
#[derive(Debug, Clone, Copy, PartialEq)]
struct PlateCache {
    version: u32,
    t0: f64,
    status: PlateStatus,
    /// The hit's absolute time; with `Neither`, the horizon searched to.
    time: f64,
    /// Vertical velocity at the hit (the search's last sample).
    velocity: f64,
    /// `sin` and `cos` of the field phase at the hit (the search's, when
    /// it sampled the field).
    phase: (f64, f64),
    /// With image-force zones: the exit is a zone crossing, up or down.
    crossing: Option<bool>,
}

impl PlateCache {
    const NONE: PlateCache = PlateCache {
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
    fn pending(&self) -> Option<(f64, Pending)> {
        (self.status != PlateStatus::Neither).then_some(match self.crossing {
            Some(up) => (self.time, Pending::ZoneCrossing { up }),
            None => (self.time, Pending::Plate(self.status)),
        })
    }
}

/// What a plate contact did, for the event stream.
#[derive(Debug, Clone, Copy, PartialEq)]
struct PlateContact {
    /// `Bottom`, `Settle` or `Top`.
    kind: EventKind,
    /// Normal approach speed just before, m/s.
    normal_speed: f64,
    /// Normal momentum received, N s.
    impulse: f64,
    /// Charge delivered to the plate, C.
    charge_delivered: f64,
}

/// The pair tests of one prediction of grain `i`: its state is evaluated
/// once, then each neighbour is tested against the current best.
struct PairScan {
    i: usize,
    now: f64,
    r: Vector3<f64>,
    v: Vector3<f64>,
    electric: f64,
    gravity: f64,
    radius: f64,
    phase: (f64, f64),
    horizon: f64,
    scanned_until: f64,
    tests: u64,
    undecided: Option<f64>,
    /// Grain `i` flies free of any force (no gravity, no charge): a
    /// neighbour in the same case moves on a straight line relative to it.
    force_free: bool,
    /// The partner `i` has just collided with, if any: their contact now
    /// is resolved (see [`RelativeMotion::resolved`]).
    resolved_partner: Option<usize>,
}

impl PairScan {
    fn new(sim: &Simulation, i: usize) -> Self {
        if sim.all_force_free() {
            return Self::straight(sim, i);
        }
        let (r, v) = sim.raw_state(i, sim.now);
        let (electric, gravity) = sim.vertical_terms(i);
        PairScan {
            i,
            now: sim.now,
            r,
            v,
            electric,
            gravity,
            radius: sim.grains[i].radius,
            phase: sim.params.field.sin_cos_at(sim.now),
            horizon: sim.horizon(),
            scanned_until: sim.horizon(),
            tests: 0,
            undecided: None,
            force_free: sim.grains[i].is_flying() && electric == 0.0 && gravity == 0.0,
            resolved_partner: sim.resolved_partner(i),
        }
    }

    /// [`PairScan::new`] in a hard-sphere gas: no force, no field phase.
    #[inline(always)]
    fn straight(sim: &Simulation, i: usize) -> Self {
        let g = &sim.grains[i];
        let (r, v) = g.flight.straight_state_at(sim.now);
        let horizon = sim.horizon();
        PairScan {
            i,
            now: sim.now,
            r,
            v,
            electric: 0.0,
            gravity: 0.0,
            radius: g.radius,
            phase: (0.0, 1.0),
            horizon,
            scanned_until: horizon,
            tests: 0,
            undecided: None,
            force_free: true,
            resolved_partner: sim.resolved_partner(i),
        }
    }

    /// True when a straight-line impact with `k` after `time` is the
    /// contact `i` and `k` have just resolved: touching, and approaching
    /// only by the round-off of that collision (in a straight line a pair
    /// touching without approaching leaves).
    #[inline]
    fn resolved_now(&self, k: usize, time: f64) -> bool {
        time == 0.0 && self.resolved_partner == Some(k)
    }

    /// Tests every grain of the neighbouring cells `block`. One call per
    /// prediction: the set-up of the scan is paid once, not per cell.
    /// Never inlined, so that profiles show the pair tests as one stage.
    #[inline(never)]
    fn cells(
        &mut self,
        sim: &Simulation,
        block: &[NeighborCell],
        best_time: &mut f64,
        pair: &mut PairCandidate,
    ) {
        let Some(cells) = &sim.cells else { return };
        for &nc in block {
            self.cell(sim, cells, nc, best_time, pair);
        }
    }

    /// Tests every grain of one neighbouring cell.
    #[inline(always)]
    fn cell(
        &mut self,
        sim: &Simulation,
        cells: &CellGrid,
        nc: NeighborCell,
        best_time: &mut f64,
        pair: &mut PairCandidate,
    ) {
        // A third of the cells are empty: skip them before any set-up.
        if cells.is_empty_cell(nc.cell) {
            return;
        }
        let shift = sim.image_shift(nc.image);
        cells.for_each_in_cell(nc.cell, |k| {
            if k != self.i {
                self.test(sim, k, nc.image, shift, best_time, pair);
            }
        });
    }

    /// Tests every grain of grain `i`'s neighbour list. One call per
    /// prediction; never inlined, so that profiles show the pair tests as
    /// one stage.
    #[inline(never)]
    fn listed(
        &mut self,
        sim: &Simulation,
        lists: &NeighborLists,
        best_time: &mut f64,
        pair: &mut PairCandidate,
    ) {
        if !self.force_free {
            for nb in lists.of(self.i) {
                let shift = lists.shift(nb.image_code);
                self.test(sim, nb.grain, IMAGES[nb.image_code], shift, best_time, pair);
            }
            return;
        }
        // Grain i flies free of any force, and so do most of its
        // neighbours: the pair moves on a straight line, and this loop is
        // `test` for that case alone, with the same numbers. (A
        // hard-sphere gas, where all do, scans in `StraightScan`.)
        let span = self.horizon - self.now;
        for nb in lists.of(self.i) {
            let k = nb.grain;
            let gk = &sim.grains[k];
            let shift = lists.shift(nb.image_code);
            if !gk.is_flying() || gk.flight.electric != 0.0 {
                self.test(sim, k, IMAGES[nb.image_code], shift, best_time, pair);
                continue;
            }
            self.tests += 1;
            let (rk, vk) = gk.flight.straight_state_at(self.now);
            let hit = time_of_impact_grain_grain_linear(
                rk + shift - self.r,
                vk - self.v,
                self.radius + gk.radius,
                span,
            );
            if hit.status == PairStatus::Impact && !self.resolved_now(k, hit.time) {
                pair.offer(
                    self.now + hit.time,
                    k,
                    gk.version,
                    IMAGES[nb.image_code],
                    best_time,
                );
            }
        }
    }

    /// Tests grain `k`, in the periodic image `image` (displaced by
    /// `shift`), against the best found so far.
    #[inline(always)]
    fn test(
        &mut self,
        sim: &Simulation,
        k: usize,
        image: [i8; 3],
        shift: Vector3<f64>,
        best_time: &mut f64,
        pair: &mut PairCandidate,
    ) {
        self.tests += 1;
        let gk = &sim.grains[k];
        let (ek, gravity_k) = sim.vertical_terms(k);
        let sigma = self.radius + gk.radius;
        if ek == self.electric && gravity_k == self.gravity {
            // A straight line relative to i: the closed form costs less
            // than any prefilter, and most pairs fail its first test.
            // It costs the same whatever its horizon, so it looks to the
            // global horizon and the result stays useful after cell
            // exits.
            let (rk, vk) = if !gk.is_flying() {
                (gk.flight.r0, Vector3::zeros())
            } else if self.force_free {
                // Both force-free: the vertical terms of `state_at`
                // vanish, and skipping them gives the same numbers.
                gk.flight.straight_state_at(self.now)
            } else {
                gk.flight.state_at(&sim.drive, self.now)
            };
            let hit = time_of_impact_grain_grain_linear(
                rk + shift - self.r,
                vk - self.v,
                sigma,
                self.horizon - self.now,
            );
            if hit.status == PairStatus::Impact && !self.resolved_now(k, hit.time) {
                pair.offer(self.now + hit.time, k, gk.version, image, best_time);
            }
            return;
        }
        // A curved search stops at the current best.
        self.scanned_until = self.scanned_until.min(*best_time);
        let limit = *best_time;
        // In the plane both move in straight lines: a planar closest
        // approach beyond sigma rules the pair out before its height
        // (the costly part) is evaluated.
        let dt_k = self.now - gk.flight.t0;
        let (vkx, vky) = if gk.is_flying() {
            (gk.flight.v0.x, gk.flight.v0.y)
        } else {
            (0.0, 0.0)
        };
        let dx = gk.flight.r0.x + vkx * dt_k + shift.x - self.r.x;
        let dy = gk.flight.r0.y + vky * dt_k + shift.y - self.r.y;
        let (dvx, dvy) = (vkx - self.v.x, vky - self.v.y);
        let span = limit - self.now;
        let vv = dvx * dvx + dvy * dvy;
        let s_min = if vv > 0.0 {
            (-(dx * dvx + dy * dvy) / vv).clamp(0.0, span.max(0.0))
        } else {
            0.0
        };
        let (px, py) = (dx + dvx * s_min, dy + dvy * s_min);
        if px * px + py * py > sigma * sigma * (1.0 + 1e-12) {
            return;
        }
        let (rk, vk) = if gk.is_flying() {
            gk.flight.state_at(&sim.drive, self.now)
        } else {
            (gk.flight.r0, Vector3::zeros())
        };
        let dr = rk + shift - self.r;
        let dv = vk - self.v;
        let rel = RelativeMotion::new(
            dr,
            dv,
            ek - self.electric,
            gravity_k - self.gravity,
            sim.drive.omega,
            self.phase,
        )
        .resolved(self.resolved_partner == Some(k));
        let hit = time_of_impact_grain_grain(&rel, sigma, limit - self.now);
        let t = self.now + hit.time;
        match hit.status {
            PairStatus::Impact => pair.offer(t, k, gk.version, image, best_time),
            PairStatus::Undecided if t < *best_time => {
                *best_time = t;
                self.undecided = Some(t);
            }
            _ => {}
        }
    }
}

/// The list scan of one prediction in a hard-sphere gas (no gravity, no
/// field, no plates: every pair flies on a straight line): the earliest
/// and second-earliest collisions of grain `i` with its listed
/// neighbours, from the numbers of `PairScan::test`. Nothing of a
/// neighbour but its flight and radius is read in the loop, the first
/// cache line of its record; the versions of the two partners found are
/// read after it (no version changes during a scan).
struct StraightScan {
    /// The earliest collision ([`PairCandidate::NONE`] when none).
    pair: PairCandidate,
    /// The second-earliest, or the horizon.
    runner_up: RunnerUp,
    /// Pair tests made.
    tests: u64,
}

impl StraightScan {
    /// Scans grain `i`'s list from `now` to `horizon`. Never inlined, so
    /// that profiles show the pair tests as one stage.
    #[inline(never)]
    fn run(grains: &[Grain], lists: &NeighborLists, i: usize, now: f64, horizon: f64) -> Self {
        let g = &grains[i];
        let (r, v) = g.flight.straight_state_at(now);
        let (radius, span) = (g.radius, horizon - now);
        let mut best = TwoEarliest {
            first: RunnerUp {
                time: f64::INFINITY,
                entry: RunnerUp::HORIZON,
                version: 0,
            },
            second: RunnerUp {
                time: horizon,
                entry: RunnerUp::HORIZON,
                version: 0,
            },
        };
        let (pairs, last) = lists.of_in_pairs(i);
        let tests = (2 * pairs.len() + last.is_some() as usize) as u64;
        // Two neighbours at a time, lane = neighbour (`crate::lanes`): the
        // numbers of `Flight::straight_state_at` and of the scalar test
        // below, to the bit, with a branch only where a lane may change
        // `best` (about a pair in three).
        let (r2, v2) = (Vec3x2::splat(&r), Vec3x2::splat(&v));
        let (now2, radius2) = (F64x2::splat(now), F64x2::splat(radius));
        // No time at or above `bound` can change `best`.
        let mut bound = F64x2::splat(best.bound());
        for [a, b] in pairs {
            let (ga, gb) = (&grains[a.grain], &grains[b.grain]);
            let dt = now2 - F64x2::new(ga.flight.t0, gb.flight.t0);
            let vk = Vec3x2::new(&ga.flight.v0, &gb.flight.v0);
            let rk = Vec3x2::new(&ga.flight.r0, &gb.flight.r0) + vk * dt;
            let shift = Vec3x2::new(&lists.shift(a.image_code), &lists.shift(b.image_code));
            let sigma = radius2 + F64x2::new(ga.radius, gb.radius);
            let hits = time_of_impact_grain_grain_linear_x2(rk + shift - r2, vk - v2, sigma, span);
            let t = now2 + hits.time;
            let taken = (hits.impacts & t.lt(bound)).bits();
            if taken == 0 {
                continue;
            }
            let t = t.to_array();
            if taken & 1 != 0 {
                best.offer(t[0], a);
            }
            if taken & 2 != 0 {
                best.offer(t[1], b);
            }
            bound = F64x2::splat(best.bound());
        }
        // The odd neighbour out.
        if let Some(nb) = last {
            let gk = &grains[nb.grain];
            let (rk, vk) = gk.flight.straight_state_at(now);
            let hit = time_of_impact_grain_grain_linear(
                rk + lists.shift(nb.image_code) - r,
                vk - v,
                radius + gk.radius,
                span,
            );
            if hit.status == PairStatus::Impact {
                best.offer(now + hit.time, nb);
            }
        }
        let TwoEarliest { first, mut second } = best;
        // The versions (0 above) of the partners found.
        let pair = match first.partner() {
            Some((k, image)) => PairCandidate {
                time: first.time,
                partner: k as u32,
                version: grains[k].version,
                image,
                scanned_until: PairCandidate::NONE.scanned_until,
            },
            None => PairCandidate::NONE,
        };
        if let Some((k, _)) = second.partner() {
            second.version = grains[k].version;
        }
        StraightScan {
            pair,
            runner_up: second,
            tests,
        }
    }
}

/// The earliest and second-earliest collisions of a [`StraightScan`],
/// their partners packed with their image codes as in [`RunnerUp`]
/// (versions 0 until the scan ends).
struct TwoEarliest {
    /// The earliest collision, or none at infinity.
    first: RunnerUp,
    /// The second-earliest, or none at the horizon.
    second: RunnerUp,
}

impl TwoEarliest {
    /// Takes the collision with neighbour `nb` at `t` if it comes before
    /// one of the two (the first on a tie).
    #[inline(always)]
    fn offer(&mut self, t: f64, nb: Neighbor) {
        if t < self.first.time {
            if self.first.time < self.second.time {
                self.second = self.first;
            }
            self.first = RunnerUp::collision(t, nb.grain, nb.image_code, 0);
        } else if t < self.second.time {
            self.second = RunnerUp::collision(t, nb.grain, nb.image_code, 0);
        }
    }

    /// The time from which on `offer` takes nothing (neither time is NaN).
    #[inline(always)]
    fn bound(&self) -> f64 {
        self.first.time.max(self.second.time)
    }
}

/// A collision of two free grains with restitution `e`: `n` the unit
/// vector from `j` to `i`, `vn` the approach speed. Returns the velocities
/// after it and the impulse.
fn free_collision(
    gi: &Grain,
    gj: &Grain,
    vi: Vector3<f64>,
    vj: Vector3<f64>,
    n: Vector3<f64>,
    vn: f64,
    e: f64,
) -> (Vector3<f64>, Vector3<f64>, f64) {
    let mu = gi.mass * gj.mass / (gi.mass + gj.mass);
    let impulse = (1.0 + e) * vn.max(0.0) * mu;
    (
        vi + n * (impulse / gi.mass),
        vj - n * (impulse / gj.mass),
        impulse,
    )
}

/// Per-stage counters of a run (rapier's counters).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counters {
    /// Stream events by kind (collisions counted once per pair), indexed by
    /// [`EventKind::index`].
    pub events: [u64; 5],
    /// Cell exits processed.
    pub cell_exits: u64,
    /// Stale collision predictions discarded.
    pub stale: u64,
    /// Horizon rechecks.
    pub rechecks: u64,
    /// Grain predictions made.
    pub predictions: u64,
    /// Pair searches made.
    pub pair_tests: u64,
    /// Predictions that scanned all 27 neighbouring cells (the rest
    /// scanned only the layer a cell exit brought into reach).
    pub full_scans: u64,
    /// Plate-hit searches made (the rest were answered from the cache).
    pub plate_searches: u64,
    /// Calendar entries set or replaced.
    pub calendar_updates: u64,
    /// Calendar entries processed by the event loop.
    pub calendar_pops: u64,
    /// Neighbour lists rebuilt (skin-sphere exits).
    pub list_rebuilds: u64,
    /// Resting grains dislodged by impacts (`contact.dislodge`).
    pub dislodged: u64,
    /// Image-force zone crossings (`image_force`; bookkeeping).
    pub zone_crossings: u64,
    /// Stale collisions followed by the runner-up of the grain's last
    /// scan instead of a new scan (hard-sphere gas with lists).
    pub runner_ups: u64,
    /// Zeros of the field at which the resting grains drew new threshold
    /// offsets (`screening.threshold_scatter`; system events).
    pub field_zeros: u64,
}

impl Counters {
    /// All stream events (collisions once per pair).
    pub fn physical_events(&self) -> u64 {
        self.events.iter().sum()
    }
}

/// Consulted during a run: progress display and interruption.
pub trait RunMonitor {
    /// Called every few thousand events; returning false stops the run.
    fn tick(&mut self, time: f64, counters: &Counters) -> bool;
}

/// A monitor that never stops a run.
#[derive(Debug, Default, Clone, Copy)]
pub struct Unmonitored;

impl RunMonitor for Unmonitored {
    fn tick(&mut self, _time: f64, _counters: &Counters) -> bool {
        true
    }
}

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunEnd {
    /// The duration was reached (or nothing was left to happen).
    Completed,
    /// The monitor asked to stop (Ctrl-C).
    Interrupted,
}

/// Largest stretch of simulated time one search looks ahead before it
/// asks again, in field periods (bounds the work of a search that finds
/// nothing, e.g. without gravity).
const LOOKAHEAD_PERIODS: f64 = 1000.0;
/// The same bound, in seconds.
const LOOKAHEAD_SECONDS: f64 = 1.0;

/// The search look-ahead of a field, s.
fn lookahead(field: &crate::field::Field) -> f64 {
    if field.is_dc() || field.is_off() {
        LOOKAHEAD_SECONDS
    } else {
        LOOKAHEAD_SECONDS.min(LOOKAHEAD_PERIODS / field.frequency)
    }
}

/// The largest radius ratio for which neighbour lists are used: a small
/// grain among large ones would list too many.
const LISTED_RADIUS_RATIO: f64 = 1.25;

/// Whether pairs are found by neighbour lists rather than by cells: in a
/// box periodic on all sides (between plates grains rest and gather on
/// the bottom plate; there the cells are kept) of grains of nearly one
/// size.
fn use_neighbor_lists(params: &Parameters, grains: &[Grain]) -> bool {
    let (small, large) = grains.iter().fold((f64::INFINITY, 0.0f64), |(s, l), g| {
        (s.min(g.radius), l.max(g.radius))
    });
    grains.len() > 1 && !params.has_plates() && large <= LISTED_RADIUS_RATIO * small
}

/// From this many grains on a collision prefetches what it will read
/// (`Simulation::prefetch_neighbors`): at about 300 bytes per grain the
/// tables then outgrow a 2 MiB cache, and below they stay in it, where the
/// prefetches would only add instructions (about 6% per event).
const PREFETCH_FROM_GRAINS: usize = 8000;

/// The dynamics' random stream: the seed's generator jumped 2^128 steps
/// ahead, so it never overlaps the placement stream of the same seed.
fn dynamics_rng(seed: u64) -> Xoshiro256PlusPlus {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    rng.jump();
    rng
}

/// `x` wrapped into `[0, length)`: `rem_euclid`, which costs a division,
/// only for coordinates outside the box.
#[inline]
fn wrap(x: f64, length: f64) -> f64 {
    if (0.0..length).contains(&x) {
        x
    } else {
        x.rem_euclid(length)
    }
}

/// A running simulation.
pub struct Simulation {
    params: Parameters,
    drive: Drive,
    grains: Vec<Grain>,
    pending: Vec<Pending>,
    pair_best: Vec<PairCandidate>,
    /// Per grain, the runner-up of its last scan (with the lists only;
    /// empty, every stale pop scans again).
    runner_up: Vec<RunnerUp>,
    plate_cache: Vec<PlateCache>,
    calendar: Calendar,
    /// The cell grid of the grains' positions, when the pairs are found by
    /// cells (`None` with neighbour lists).
    cells: Option<CellGrid>,
    /// The neighbour lists, where they pay (see [`use_neighbor_lists`]).
    lists: Option<NeighborLists>,
    /// Resting grains by planar cell, when screening is on.
    resting: Option<RestingGrid>,
    /// Each grain's image-force zone, when `image_force` is on.
    image_zones: Option<ImageZones>,
    /// Each resting grain's threshold offset of the current half-period,
    /// when `screening.threshold_scatter` is on.
    scatter: Option<ThresholdScatter>,
    rng: Xoshiro256PlusPlus,
    now: f64,
    end: f64,
    lookahead: f64,
    counters: Counters,
    /// The next change of the field schedule, s (infinite when none is
    /// left), and its index in `params.schedule.changes`.
    next_change: f64,
    change_index: usize,
    audit: bool,
    audit_countdown: usize,
    box_length: Vector3<f64>,
    /// The tables are larger than the caches: a collision prefetches what
    /// it will read (see [`PREFETCH_FROM_GRAINS`]).
    prefetch: bool,
    /// A lone grain between plates: its plate contacts take the loop of
    /// `lone.rs`.
    lone: bool,
    /// The pair whose collision is being applied now: its approach is
    /// resolved, so its predictions do not find it again at this instant.
    resolved_pair: Option<(usize, usize)>,
}

impl Simulation {
    /// Builds the simulation of a validated scene at `t = 0`.
    pub fn new(scene: &Scene) -> Result<Self> {
        let init = scene.initial_grains()?;
        Self::from_grains(Parameters::from_scene(scene), &init)
    }

    /// Builds a simulation from parameters and initial grains.
    pub fn from_grains(params: Parameters, init: &[GrainInit]) -> Result<Self> {
        let n = init.len();
        let drive = params.drive();
        let field = params.field;
        let (sin0, cos0) = field.sin_cos_at(0.0);
        let mut grains = Vec::with_capacity(n);
        for g in init {
            let mass = 4.0 / 3.0 * PI * g.radius.powi(3) * g.density;
            let resting =
                params.has_plates() && g.velocity == Vector3::zeros() && g.position.z == g.radius;
            let charge = g.charge.unwrap_or(0.0);
            let flight = if resting {
                Flight::at_rest(0.0, g.position)
            } else {
                Flight {
                    t0: 0.0,
                    r0: g.position,
                    v0: g.velocity,
                    electric: charge * field.amplitude / mass,
                    sin0,
                    cos0,
                }
            };
            grains.push(Grain {
                radius: g.radius,
                mass,
                charge,
                phase: if resting {
                    Phase::Resting
                } else {
                    Phase::Flying
                },
                flight,
                last_collision: f64::NEG_INFINITY,
                version: 0,
                resting_neighbors: 0,
            });
        }
        let box_length = Vector3::new(params.size[0], params.size[1], params.gap);
        let lists = use_neighbor_lists(&params, &grains).then(|| {
            let max_radius = grains.iter().map(|g| g.radius).fold(0.0, f64::max);
            let centres: Vec<_> = grains.iter().map(|g| g.flight.r0).collect();
            let volume = box_length.x * box_length.y * box_length.z;
            let filled: f64 = grains
                .iter()
                .map(|g| 4.0 / 3.0 * PI * g.radius.powi(3))
                .sum();
            let skin = crate::neighbor_list::skin_factor(filled / volume) * 2.0 * max_radius;
            NeighborLists::new(
                box_length,
                !params.has_plates(),
                skin,
                2.0 * max_radius,
                &centres,
            )
        });
        let cells = (n > 1 && lists.is_none()).then(|| {
            let max_radius = grains.iter().map(|g| g.radius).fold(0.0, f64::max);
            let volume = box_length.x * box_length.y * box_length.z;
            // About one grain per cell. Between plates grains gather on the
            // bottom plate, so the planar spacing counts there.
            let mut spacing = (volume / n as f64).cbrt();
            if params.has_plates() {
                spacing = spacing.min((box_length.x * box_length.y / n as f64).sqrt());
            }
            let mut grid = CellGrid::new(
                box_length,
                !params.has_plates(),
                2.0 * max_radius,
                spacing,
                n,
            );
            for (i, g) in grains.iter().enumerate() {
                let cell = grid.cell_at(&g.flight.r0);
                grid.insert(i, cell);
            }
            grid
        });
        let lookahead = lookahead(&field);
        let next_change = params
            .schedule
            .changes
            .first()
            .map_or(f64::INFINITY, |c| c.start);
        let resting = match params.charging.screening {
            Some(s) if params.has_plates() => {
                let max_radius = grains.iter().map(|g| g.radius).fold(0.0, f64::max);
                let mut grid = RestingGrid::new(params.size, max_radius, s.search_reach(), n);
                for (i, g) in grains.iter().enumerate() {
                    if !g.is_flying() {
                        grid.insert(i, &g.flight.r0);
                    }
                }
                Some(grid)
            }
            _ => None,
        };
        let plates = params.has_plates();
        let image_zones = params.image_force.clone().map(|law| {
            let at = grains.iter().map(|g| (g.radius, g.flight.r0.z));
            ImageZones::new(law, at, params.gap)
        });
        if let Some(zones) = &image_zones {
            for (i, g) in grains.iter_mut().enumerate() {
                g.flight.electric *= zones.factor(i);
            }
        }
        let scatter = (params.threshold_scatter > 0.0 && resting.is_some())
            .then(|| ThresholdScatter::new(params.threshold_scatter, n, &field));
        let mut sim = Simulation {
            resting,
            image_zones,
            scatter,
            rng: dynamics_rng(params.seed),
            calendar: Calendar::new(params.calendar, n),
            end: params.duration,
            params,
            drive,
            pending: vec![Pending::Idle; n],
            // Only partial cell scans read the best pair of a grain's last
            // scan, and only plate searches their cache.
            pair_best: vec![PairCandidate::NONE; if lists.is_none() { n } else { 0 }],
            runner_up: vec![RunnerUp::NONE; if lists.is_some() { n } else { 0 }],
            plate_cache: vec![PlateCache::NONE; if plates { n } else { 0 }],
            grains,
            cells,
            lists,
            now: 0.0,
            lookahead,
            counters: Counters::default(),
            next_change,
            change_index: 0,
            audit: false,
            audit_countdown: 0,
            box_length,
            prefetch: n >= PREFETCH_FROM_GRAINS,
            lone: false,
            resolved_pair: None,
        };
        sim.lone = sim.is_lone_flier_run();
        for i in 0..n {
            if !sim.grains[i].is_flying() {
                sim.grains[i].resting_neighbors = sim.count_resting_neighbors(i);
            }
        }
        sim.draw_threshold_offsets();
        for i in 0..n {
            sim.predict(i)?;
        }
        Ok(sim)
    }

    /// Turns on the audit: after every event, overlaps and grains outside
    /// the gap are errors.
    pub fn set_audit(&mut self, on: bool) {
        self.audit = on;
    }

    /// Changes the simulated time at which the run stops.
    pub fn set_end(&mut self, end: f64) {
        self.end = end;
    }

    /// Current simulated time, s.
    pub fn time(&self) -> f64 {
        self.now
    }

    /// The run's parameters.
    pub fn params(&self) -> &Parameters {
        &self.params
    }

    /// The grains.
    pub fn grains(&self) -> &[Grain] {
        &self.grains
    }

    /// Counters so far.
    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// Memory held per grain by the engine's tables, bytes: grain states,
    /// pending events, caches, calendar and cell lists (the cell heads
    /// shared out over the grains).
    pub fn bytes_per_grain(&self) -> f64 {
        use std::mem::size_of;
        let n = self.grains.len().max(1) as f64;
        let per_grain = size_of::<Grain>()
            + size_of::<Pending>()
            // cell lists: next, prev, cell_of
            + if self.cells.is_some() { 3 * size_of::<u32>() } else { 0 }
            + if self.resting.is_some() { 3 * size_of::<u32>() } else { 0 }
            // threshold offsets, image-force zones
            + if self.scatter.is_some() { size_of::<f64>() } else { 0 }
            + if self.image_zones.is_some() { size_of::<u8>() } else { 0 };
        let tables = self.pair_best.len() * size_of::<PairCandidate>()
            + self.runner_up.len() * size_of::<RunnerUp>()
            + self.plate_cache.len() * size_of::<PlateCache>()
            + self
                .cells
                .as_ref()
                .map_or(0, |c| c.len() * size_of::<u32>());
        let lists = self.lists.as_ref().map_or(0.0, |l| l.bytes_per_grain());
        per_grain as f64 + tables as f64 / n + lists + self.calendar.bytes_per_grain()
    }

    /// Position (wrapped into the box) and velocity of grain `i` at `t`.
    pub fn state_of(&self, i: usize, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let (mut r, v) = self.raw_state(i, t);
        r.x = r.x.rem_euclid(self.box_length.x);
        r.y = r.y.rem_euclid(self.box_length.y);
        if !self.params.has_plates() {
            r.z = r.z.rem_euclid(self.box_length.z);
        }
        (r, v)
    }

    /// Total kinetic energy at `t`, J.
    pub fn kinetic_energy(&self, t: f64) -> f64 {
        (0..self.grains.len())
            .map(|i| 0.5 * self.grains[i].mass * self.raw_state(i, t).1.norm_squared())
            .sum()
    }

    #[inline]
    fn raw_state(&self, i: usize, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let g = &self.grains[i];
        match g.phase {
            Phase::Resting => (g.flight.r0, Vector3::zeros()),
            // No vertical force (a hard-sphere gas): the same numbers.
            Phase::Flying if g.flight.electric == 0.0 && self.drive.gravity == 0.0 => {
                g.flight.straight_state_at(t)
            }
            Phase::Flying => g.flight.state_at(&self.drive, t),
        }
    }

    /// Runs until the end time, feeding every event to `handler`.
    pub fn run(
        &mut self,
        handler: &mut dyn EventHandler,
        monitor: &mut dyn RunMonitor,
    ) -> Result<RunEnd> {
        const TICK_EVERY: u32 = 4096;
        let mut ticks = 0u32;
        loop {
            // A lone grain's plate contacts go back to back (lone.rs);
            // every other calendar entry through `step`.
            let contacts = self.lone_plate_contacts(handler, TICK_EVERY - ticks)?;
            if contacts > 0 {
                ticks += contacts;
            } else if self.step(handler)? {
                ticks += 1;
            } else {
                break;
            }
            if ticks == TICK_EVERY {
                ticks = 0;
                if !monitor.tick(self.now, &self.counters) {
                    return Ok(RunEnd::Interrupted);
                }
            }
        }
        if self.now < self.end {
            self.now = self.end;
        }
        Ok(RunEnd::Completed)
    }

    /// Processes the next calendar entry; false when the run is over.
    pub fn step(&mut self, handler: &mut dyn EventHandler) -> Result<bool> {
        let next = self.calendar.peek();
        // A field change comes before every event at or after its instant.
        if self.next_change <= self.end
            && next.is_none_or(|(_, t)| t.into_inner() >= self.next_change)
        {
            self.change_field()?;
            return Ok(true);
        }
        if let Some(zero) = self.scatter.as_ref().map(|s| s.next_zero) {
            if zero <= self.end && next.is_none_or(|(_, t)| t.into_inner() >= zero) {
                self.field_zero(zero)?;
                return Ok(true);
            }
        }
        let (i, t) = match next {
            Some((i, t)) if t.into_inner() <= self.end => (i, t.into_inner()),
            _ => return Ok(false),
        };
        if t < self.now {
            return Err(Error::Simulation {
                time: self.now,
                message: format!("grain {i}: event at {t:?} s is in the past"),
            });
        }
        self.now = t;
        self.counters.calendar_pops += 1;
        match self.pending[i] {
            Pending::Idle => {
                self.calendar.cancel(i);
            }
            Pending::Liftoff => self.liftoff(i, handler)?,
            Pending::Plate(PlateStatus::Bottom) => self.bottom_hit(i, handler)?,
            Pending::Plate(PlateStatus::Top) => self.top_hit(i, handler)?,
            Pending::Plate(PlateStatus::Neither) | Pending::Recheck => {
                self.counters.rechecks += 1;
                self.reanchor(i);
                self.predict(i)?;
            }
            Pending::Collision {
                partner,
                version,
                image,
            } => {
                let j = partner as usize;
                if self.grains[j].version != version {
                    self.counters.stale += 1;
                    self.predict_after_stale(i)?;
                } else {
                    self.collide(i, j, image, handler)?;
                }
            }
            Pending::CellExit { axis, step } => self.cross_cell(i, axis as usize, step as i32)?,
            Pending::SkinExit => self.leave_skin(i)?,
            Pending::ZoneCrossing { up } => self.cross_zone(i, up)?,
        }
        Ok(true)
    }

    /// The next change of the field schedule (a system event, not in the
    /// stream): at its instant every flier is re-based on the new field
    /// (position and velocity from the old closed form, the new electric
    /// term and phase), and every grain's next event is predicted anew.
    fn change_field(&mut self) -> Result<()> {
        let change = self.params.schedule.changes[self.change_index];
        self.now = change.start;
        self.lookahead = lookahead(&change.field);
        self.change_index += 1;
        self.next_change = self
            .params
            .schedule
            .changes
            .get(self.change_index)
            .map_or(f64::INFINITY, |c| c.start);
        // Position and velocity at the change from the old closed form...
        for i in 0..self.grains.len() {
            self.reanchor(i);
        }
        // ...then the new field's electric term and phase.
        self.params.field = change.field;
        self.drive = self.params.drive();
        if let Some(scatter) = &mut self.scatter {
            scatter.next_zero = next_zero_of_field(&change.field, self.now);
        }
        let (sin0, cos0) = change.field.sin_cos_at(self.now);
        for i in 0..self.grains.len() {
            if !self.grains[i].is_flying() {
                continue;
            }
            let electric = self.electric_term(i, self.grains[i].charge);
            let g = &mut self.grains[i];
            g.flight.electric = electric;
            g.flight.sin0 = sin0;
            g.flight.cos0 = cos0;
            g.version = g.version.wrapping_add(1);
        }
        for i in 0..self.grains.len() {
            self.predict(i)?;
        }
        Ok(())
    }

    /// A zero of the field with `screening.threshold_scatter` on (a system
    /// event, not in the stream): every resting grain draws its threshold
    /// offset for the half-period that starts, and its lift-off is
    /// predicted anew.
    fn field_zero(&mut self, zero: f64) -> Result<()> {
        self.now = zero;
        self.counters.field_zeros += 1;
        let scatter = self
            .scatter
            .as_mut()
            .expect("a zero event needs the scatter");
        scatter.next_zero = next_zero_of_field(&self.params.field, zero);
        self.draw_threshold_offsets();
        let e0 = self.params.field.amplitude.abs();
        for i in 0..self.grains.len() {
            if self.grains[i].is_flying() {
                continue;
            }
            // A grain that waits for nothing and cannot reach its new
            // threshold keeps waiting: no calendar work.
            if self.pending[i] == Pending::Idle {
                let chi = self.screening_factor(i);
                if self.liftoff_threshold(i, chi) > e0 {
                    continue;
                }
            }
            self.predict(i)?;
        }
        Ok(())
    }

    /// Draws the threshold offset of every resting grain, in grain order
    /// (reproducible), when the scatter is on.
    fn draw_threshold_offsets(&mut self) {
        let Some(scatter) = &mut self.scatter else {
            return;
        };
        for (i, g) in self.grains.iter().enumerate() {
            if !g.is_flying() {
                scatter.draw(i, &mut self.rng);
            }
        }
    }

    /// The field at which resting grain `i` with screening factor `chi`
    /// lifts in the current half-period: `E1 / sqrt(chi)`, plus its
    /// offset when the threshold scatters.
    fn liftoff_threshold(&self, i: usize, chi: f64) -> f64 {
        let mean = self.mean_liftoff_field(i, chi);
        match &self.scatter {
            None => mean,
            Some(scatter) => scatter.threshold(i, mean, self.mean_liftoff_field(i, 1.0)),
        }
    }

    /// The field `E1 / sqrt(chi)` at which resting grain `i` with
    /// screening factor `chi` lifts without scatter.
    fn mean_liftoff_field(&self, i: usize, chi: f64) -> f64 {
        let g = &self.grains[i];
        self.params
            .charging
            .liftoff_field(g.radius, g.mass, self.params.gravity, chi)
    }

    /// The screening factor whose contact charge makes resting grain `i`
    /// lift at its scattered threshold (`chi` itself without scatter).
    fn liftoff_charge_factor(&self, i: usize, chi: f64) -> f64 {
        if self.scatter.is_none() {
            return chi;
        }
        let threshold = self.liftoff_threshold(i, chi);
        charge_factor_at_threshold(chi, self.mean_liftoff_field(i, chi), threshold)
    }

    /// Re-anchors grain `i` at the current time (its trajectory unchanged).
    fn reanchor(&mut self, i: usize) {
        if !self.grains[i].is_flying() {
            return;
        }
        let t = self.now;
        let (mut r, v) = self.raw_state(i, t);
        if self.cells.is_none() && self.lists.is_none() {
            r.x = r.x.rem_euclid(self.box_length.x);
            r.y = r.y.rem_euclid(self.box_length.y);
            if !self.params.has_plates() {
                r.z = r.z.rem_euclid(self.box_length.z);
            }
        }
        let (sin0, cos0) = self.params.field.sin_cos_at(t);
        let g = &mut self.grains[i];
        g.flight = Flight {
            t0: t,
            r0: r,
            v0: v,
            sin0,
            cos0,
            ..g.flight
        };
    }

    /// Sets a new velocity and charge of flier `i` at the current time.
    fn relaunch(&mut self, i: usize, r: Vector3<f64>, v: Vector3<f64>, charge: f64) {
        let phase = self.params.field.sin_cos_at(self.now);
        let electric = self.electric_term(i, charge);
        self.relaunch_at_phase(i, r, v, charge, electric, phase);
    }

    /// The electric term `q E0 / m` of grain `i`'s flight with charge
    /// `charge` in the current field, times its image-force zone's factor
    /// when zones are on.
    #[inline]
    fn electric_term(&self, i: usize, charge: f64) -> f64 {
        // (The quotient first: it does not wait for the charge.)
        let electric = charge * (self.params.field.amplitude / self.grains[i].mass);
        match &self.image_zones {
            Some(zones) => electric * zones.factor(i),
            None => electric,
        }
    }

    /// [`Simulation::electric_term`] of a contact charge `charge_at(E)`,
    /// linear in the field, taken at a phase of sine `sin_phase`: that of
    /// the charge at the field's crest (`E0`; DC, whose sine is 1: its
    /// value) times the sine. One product from the sine instead of three
    /// (field, charge, term): the next plate search waits for this term,
    /// not for the charge (the same value to round-off).
    #[inline(always)]
    fn electric_term_at_phase(
        &self,
        i: usize,
        charge_at: impl Fn(f64) -> f64,
        sin_phase: f64,
    ) -> f64 {
        let crest = self.params.field.value_at_phase(1.0);
        self.electric_term(i, charge_at(crest)) * sin_phase
    }

    /// [`Simulation::relaunch`] with the field phase of now and the
    /// flight's electric term already known.
    #[inline]
    fn relaunch_at_phase(
        &mut self,
        i: usize,
        r: Vector3<f64>,
        v: Vector3<f64>,
        charge: f64,
        electric: f64,
        (sin0, cos0): (f64, f64),
    ) {
        let t = self.now;
        let g = &mut self.grains[i];
        g.charge = charge;
        g.phase = Phase::Flying;
        g.flight = Flight {
            t0: t,
            r0: r,
            v0: v,
            electric,
            sin0,
            cos0,
        };
        g.version = g.version.wrapping_add(1);
    }

    #[inline]
    fn record(
        &self,
        i: usize,
        kind: EventKind,
        partner: Option<usize>,
        normal_speed: f64,
        impulse: f64,
    ) -> EventRecord {
        // Every event re-anchors the grains it records: the anchor is the
        // state just after it.
        let g = &self.grains[i];
        let (mut position, velocity) = if g.is_flying() && g.flight.t0 == self.now {
            (g.flight.r0, g.flight.v0)
        } else {
            self.raw_state(i, self.now)
        };
        position.x = wrap(position.x, self.box_length.x);
        position.y = wrap(position.y, self.box_length.y);
        if !self.params.has_plates() {
            position.z = wrap(position.z, self.box_length.z);
        }
        EventRecord {
            time: self.now,
            kind,
            grain: i,
            partner,
            position,
            velocity,
            charge: g.charge,
            normal_speed,
            impulse,
            charge_delivered: 0.0,
            mass: g.mass,
            contact_distance: 0.0,
        }
    }

    /// The screening factor of grain `i` touching the bottom plate: from its
    /// maintained count when it rests, counted now when it lands.
    #[inline]
    fn screening_factor(&self, i: usize) -> f64 {
        if self.resting.is_none() {
            return 1.0;
        }
        self.screening_factor_counted(i)
    }

    /// [`Simulation::screening_factor`] when screening is on.
    fn screening_factor_counted(&self, i: usize) -> f64 {
        let Some(screening) = self
            .params
            .charging
            .screening
            .filter(|_| self.resting.is_some())
        else {
            return 1.0;
        };
        if let ScreeningKernel::Dipole { .. } = screening.kernel {
            return self
                .params
                .charging
                .screening_factor_of_weight(self.screening_weight(i, &screening));
        }
        let n = if self.grains[i].is_flying() {
            self.count_resting_neighbors(i)
        } else {
            self.grains[i].resting_neighbors
        };
        self.params.charging.screening_factor(n)
    }

    /// The summed kernel weight of the resting neighbours of grain `i` at
    /// its current position, summed afresh (in grid order, so a run is
    /// reproducible) rather than kept incrementally, so that no round-off
    /// accumulates over a long run.
    fn screening_weight(&self, i: usize, screening: &Screening) -> f64 {
        let mut weight = 0.0;
        let radius = self.grains[i].radius;
        self.for_each_resting_neighbor(i, |k, d2, _| {
            weight += screening.neighbor_weight(d2, radius, self.grains[k].radius)
        });
        weight
    }

    /// Calls `visit(k, d2, sigma)` for every resting grain `k` within the
    /// resting grid's reach of grain `i` (squared planar distance `d2`,
    /// contact distance `sigma`).
    fn for_each_resting_neighbor(&self, i: usize, visit: impl FnMut(usize, f64, f64)) {
        let Some(grid) = &self.resting else {
            return;
        };
        let (r, _) = self.raw_state(i, self.now);
        grid.for_each_neighbor(
            i,
            &r,
            self.grains[i].radius,
            |k| (self.grains[k].flight.r0, self.grains[k].radius),
            visit,
        );
    }

    /// Resting neighbours of grain `i` at its current position.
    fn count_resting_neighbors(&self, i: usize) -> u32 {
        let mut n = 0;
        self.for_each_resting_neighbor(i, |_, _, _| n += 1);
        n
    }

    /// Grain `i` came to rest (`arrives`) or left the plate: its resting
    /// neighbours gain or lose a neighbour, and their lift-off instants are
    /// predicted anew.
    fn update_resting_neighbors(&mut self, i: usize, arrives: bool) -> Result<()> {
        if self.resting.is_none() {
            return Ok(());
        }
        let r = self.grains[i].flight.r0;
        let mut around = Vec::new();
        self.for_each_resting_neighbor(i, |k, _, _| around.push(k));
        let grid = self.resting.as_mut().expect("checked above");
        if arrives {
            grid.insert(i, &r);
            self.grains[i].resting_neighbors = around.len() as u32;
        } else {
            grid.remove(i);
            self.grains[i].resting_neighbors = 0;
        }
        for &k in &around {
            let g = &mut self.grains[k];
            g.resting_neighbors = if arrives {
                g.resting_neighbors + 1
            } else {
                g.resting_neighbors.saturating_sub(1)
            };
        }
        for k in around {
            self.predict(k)?;
        }
        Ok(())
    }

    fn liftoff(&mut self, i: usize, handler: &mut dyn EventHandler) -> Result<()> {
        let t = self.now;
        let chi = self.screening_factor(i);
        let chi = self.liftoff_charge_factor(i, chi);
        let g = self.grains[i];
        let e = self.params.field.value(t);
        let q = self.params.charging.bottom_charge(g.radius, e, chi);
        let mut r = g.flight.r0;
        r.z = g.radius;
        self.update_resting_neighbors(i, false)?;
        self.relaunch(i, r, Vector3::zeros(), q);
        self.counters.events[EventKind::Liftoff.index()] += 1;
        let mut rec = self.record(i, EventKind::Liftoff, None, 0.0, 0.0);
        rec.charge_delivered = g.charge - q;
        handler.on_event(&rec)?;
        self.predict(i)?;
        self.after_event(&[i])
    }

    /// Tangential kick of a rough plate for a rebound at speed `rebound`.
    #[inline]
    fn roughness_kick(&mut self, rebound: f64) -> (f64, f64) {
        let r = self.params.plate_roughness;
        if r == 0.0 {
            return (0.0, 0.0);
        }
        self.random_kick(r * rebound)
    }

    /// Two independent normal kicks of standard deviation `scale`.
    #[cold]
    fn random_kick(&mut self, scale: f64) -> (f64, f64) {
        let xi_x: f64 = StandardNormal.sample(&mut self.rng);
        let xi_y: f64 = StandardNormal.sample(&mut self.rng);
        (scale * xi_x, scale * xi_y)
    }

    /// Tangential velocity after a plate rebound at speed `rebound`: the
    /// incoming one times the tangential restitution `e_t`, plus the
    /// roughness kick.
    #[inline(always)]
    fn rebound_tangential(&mut self, vx: f64, vy: f64, rebound: f64) -> (f64, f64) {
        let et = self.params.plate_tangential_restitution;
        let (vx, vy) = if et == 1.0 {
            (vx, vy)
        } else {
            (et * vx, et * vy)
        };
        let (kx, ky) = self.roughness_kick(rebound);
        (vx + kx, vy + ky)
    }

    /// With `contact.min_separation_speed = s > 0`: after a collision the
    /// grains separate along `n` at least at `s`, the extra impulse shared
    /// so that momentum is kept (all of it to a flier against a resting
    /// grain). Two grains pressed together by the field (a grain perched on
    /// one that lifts off from the plate) otherwise collide again and again
    /// at vanishing speeds: a Zeno stall of the event loop. The settle
    /// speed plays the same part at the plate.
    fn floor_separation(
        &self,
        gi: &Grain,
        gj: &Grain,
        vi: Vector3<f64>,
        vj: Vector3<f64>,
        n: Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let floor = self.params.min_separation_speed;
        if floor == 0.0 {
            return (vi, vj);
        }
        let deficit = floor - (vi - vj).dot(&n);
        if deficit <= 0.0 {
            return (vi, vj);
        }
        match (gi.phase, gj.phase) {
            (Phase::Flying, Phase::Flying) => {
                let total = gi.mass + gj.mass;
                (
                    vi + n * (deficit * gj.mass / total),
                    vj - n * (deficit * gi.mass / total),
                )
            }
            (Phase::Flying, Phase::Resting) => (vi + n * deficit, vj),
            (Phase::Resting, Phase::Flying) => (vi, vj - n * deficit),
            (Phase::Resting, Phase::Resting) => (vi, vj),
        }
    }

    /// With `contact.dislodge`: the speed at which a resting grain that
    /// took velocity `vt` from a two-body impact leaves the plate, if it
    /// does (docs/model-extensions.md). The impulse on it points into the
    /// plate (the flier is above its centre), and the plate returns the
    /// normal part with restitution `e_w`. Below the settle speed the grain
    /// would settle at once, and below `contact.dislodge_speed` its
    /// contacts hold it (cohesion), so it stays, and the impact is the
    /// fixed-sphere reflection of docs/model.md.
    /// With `contact.dislodge_cohesion` the grain must also pay for its
    /// bonds to its touching resting neighbours, and leaves slower
    /// (docs/model-extensions.md section 6).
    fn dislodge_speed(&self, target: usize, vt: Vector3<f64>) -> Option<f64> {
        let rebound = self.params.plate_restitution * (-vt.z).max(0.0);
        let least = self.params.settle_speed.max(self.params.dislodge_speed);
        let Some(cohesion) = self.params.cohesion else {
            return (rebound > 0.0 && rebound >= least).then_some(rebound);
        };
        let mut bonds = 0;
        self.for_each_resting_neighbor(target, |_, d2, sigma| {
            bonds += u32::from(cohesion.bonded(d2, sigma))
        });
        match cohesion.breakaway(rebound, least, bonds) {
            Breakaway::Leaves(speed) => Some(speed),
            Breakaway::Held => None,
        }
    }

    /// Position (at height `level`), velocity and field phase `(sin, cos)`
    /// of flier `i` at its plate hit now. The vertical velocity and the
    /// phase are the plate search's, when the search was for this flight
    /// and this instant.
    #[inline(always)]
    fn plate_hit_state(&self, i: usize, level: f64) -> (Vector3<f64>, Vector3<f64>, (f64, f64)) {
        let g = &self.grains[i];
        let hit = &self.plate_cache[i];
        let ((mut r, v), phase) = if hit.version == g.version
            && hit.t0 == g.flight.t0
            && hit.status != PlateStatus::Neither
            && hit.time == self.now
        {
            let f = &g.flight;
            let dt = self.now - f.t0;
            (
                (
                    Vector3::new(f.r0.x + f.v0.x * dt, f.r0.y + f.v0.y * dt, level),
                    Vector3::new(f.v0.x, f.v0.y, hit.velocity),
                ),
                hit.phase,
            )
        } else {
            (
                self.raw_state(i, self.now),
                self.params.field.sin_cos_at(self.now),
            )
        };
        r.z = level;
        (r, v, phase)
    }

    fn bottom_hit(&mut self, i: usize, handler: &mut dyn EventHandler) -> Result<()> {
        let state = self.plate_hit_state(i, self.grains[i].radius);
        let contact = self.bottom_contact(i, state);
        let wants_records = handler.wants_records();
        self.report_contact(i, &contact, handler, wants_records)?;
        self.after_bottom_contact(i, contact.kind == EventKind::Settle)
    }

    fn top_hit(&mut self, i: usize, handler: &mut dyn EventHandler) -> Result<()> {
        let state = self.plate_hit_state(i, self.params.gap - self.grains[i].radius);
        let contact = self.top_contact(i, state);
        let wants_records = handler.wants_records();
        self.report_contact(i, &contact, handler, wants_records)?;
        self.predict(i)?;
        self.after_event(&[i])
    }

    /// Flier `i` touches the bottom plate now in the state `(r, v, phase)`
    /// of [`Simulation::plate_hit_state`]: it takes the contact charge,
    /// then settles or rebounds (docs/model.md, "Plate hits").
    #[inline(always)]
    fn bottom_contact(
        &mut self,
        i: usize,
        (r, mut v, phase): (Vector3<f64>, Vector3<f64>, (f64, f64)),
    ) -> PlateContact {
        let t = self.now;
        let g = &self.grains[i];
        let (radius, mass, charge_before) = (g.radius, g.mass, g.charge);
        let vn = v.z.abs();
        let chi = self.screening_factor(i);
        let charging = self.params.charging;
        let e = self.params.field.value_at_phase(phase.0);
        let q = charging.bottom_charge(radius, e, chi);
        let rebound = self.params.plate_restitution * vn;
        let mut lifts = charging.lifts(radius, mass, self.params.gravity, chi, e);
        // With a scattered threshold, a grain slow enough to settle draws
        // its offset and stays unless the field already exceeds it.
        if rebound < self.params.settle_speed {
            if let Some(scatter) = &mut self.scatter {
                scatter.draw(i, &mut self.rng);
                lifts = e.abs() >= self.liftoff_threshold(i, chi);
            }
        }
        // At its lift-off instant the condition holds exactly; round-off
        // of E(t) must not settle the grain for it to lift again at this
        // same instant, for ever (a grain knocked back onto the plate as
        // it lifts off).
        let settles = rebound < self.params.settle_speed
            && !lifts
            && self
                .params
                .field
                .first_time_at_least(t, self.liftoff_threshold(i, chi))
                != Some(t);
        let (kind, kept) = if settles {
            let gr = &mut self.grains[i];
            gr.charge = q;
            gr.phase = Phase::Resting;
            gr.flight = Flight::at_rest(t, r);
            gr.version = gr.version.wrapping_add(1);
            (EventKind::Settle, 0.0)
        } else {
            (v.x, v.y) = self.rebound_tangential(v.x, v.y, rebound);
            v.z = rebound;
            let electric =
                self.electric_term_at_phase(i, |e| charging.bottom_charge(radius, e, chi), phase.0);
            self.relaunch_at_phase(i, r, v, q, electric, phase);
            (EventKind::Bottom, rebound)
        };
        PlateContact {
            kind,
            normal_speed: vn,
            impulse: mass * (vn + kept),
            charge_delivered: charge_before - q,
        }
    }

    /// Flier `i` touches the top plate now in the state `(r, v, phase)` of
    /// [`Simulation::plate_hit_state`]: it takes the contact charge and
    /// rebounds (docs/model.md, "Plate hits").
    #[inline(always)]
    fn top_contact(
        &mut self,
        i: usize,
        (r, mut v, phase): (Vector3<f64>, Vector3<f64>, (f64, f64)),
    ) -> PlateContact {
        let g = &self.grains[i];
        let (radius, mass, charge_before) = (g.radius, g.mass, g.charge);
        let vn = v.z.abs();
        let charging = self.params.charging;
        let e = self.params.field.value_at_phase(phase.0);
        let q = charging.top_charge(radius, e);
        let rebound = self.params.plate_restitution * vn;
        (v.x, v.y) = self.rebound_tangential(v.x, v.y, rebound);
        v.z = -rebound;
        let electric = self.electric_term_at_phase(i, |e| charging.top_charge(radius, e), phase.0);
        self.relaunch_at_phase(i, r, v, q, electric, phase);
        PlateContact {
            kind: EventKind::Top,
            normal_speed: vn,
            impulse: mass * (vn + rebound),
            charge_delivered: charge_before - q,
        }
    }

    /// Counts a plate contact of grain `i` and, when the handler wants
    /// records (`wants_records`, asked once by the caller), reports it.
    #[inline(always)]
    fn report_contact(
        &mut self,
        i: usize,
        contact: &PlateContact,
        handler: &mut dyn EventHandler,
        wants_records: bool,
    ) -> Result<()> {
        self.counters.events[contact.kind.index()] += 1;
        if wants_records {
            let mut rec = self.record(i, contact.kind, None, contact.normal_speed, contact.impulse);
            rec.charge_delivered = contact.charge_delivered;
            handler.on_event(&rec)?;
        }
        Ok(())
    }

    /// What follows a contact of grain `i` with the bottom plate: a grain
    /// that `settles` joins the resting ones (and the fliers that may now
    /// hit it are told); its next event is predicted.
    fn after_bottom_contact(&mut self, i: usize, settles: bool) -> Result<()> {
        if settles {
            self.update_resting_neighbors(i, true)?;
        }
        self.predict(i)?;
        if settles {
            self.notify_fliers(i)?;
        }
        self.after_event(&[i])
    }

    /// The cell grid whose 27 cells around a grain's cell hold every grain
    /// it can touch now: of the positions, or of the skin spheres' centres.
    fn grid(&self) -> Option<&CellGrid> {
        self.cells
            .as_ref()
            .or(self.lists.as_ref().map(NeighborLists::grid))
    }

    fn image_shift(&self, image: [i8; 3]) -> Vector3<f64> {
        Vector3::new(
            image[0] as f64 * self.box_length.x,
            image[1] as f64 * self.box_length.y,
            image[2] as f64 * self.box_length.z,
        )
    }

    fn collide(
        &mut self,
        i: usize,
        j: usize,
        image: [i8; 3],
        handler: &mut dyn EventHandler,
    ) -> Result<()> {
        // Both grains scan their lists and are rescheduled at the end:
        // with large tables, their neighbours' records, their pending
        // events and calendar entries load while the collision is worked
        // out.
        if self.prefetch {
            for k in [i, j] {
                self.prefetch_neighbors(k);
                prefetch_read(&self.pending[k]);
                if let Some(second) = self.runner_up.get(k) {
                    prefetch_read(second);
                }
                self.calendar.prefetch(k);
            }
        }
        let t = self.now;
        let shift = self.image_shift(image);
        let (ri, vi) = self.raw_state(i, t);
        let (rj, vj) = self.raw_state(j, t);
        let rj = rj + shift;
        let d = ri - rj;
        let dist = d.norm();
        let n = d / dist;
        let vn = -(vi - vj).dot(&n);
        let (gi, gj) = (self.grains[i], self.grains[j]);
        let tc = self.params.tc;
        let e = if tc > 0.0 && (t - gi.last_collision < tc || t - gj.last_collision < tc) {
            1.0
        } else {
            self.params.grain_restitution
        };
        // A resting partner that the impact dislodges (contact.dislodge):
        // which one, and the speed it leaves the plate with.
        let free = free_collision(&gi, &gj, vi, vj, n, vn, e);
        let mut dislodged = None;
        let rebound = match (gi.phase, gj.phase) {
            (Phase::Flying, Phase::Resting) if self.params.dislodge => {
                self.dislodge_speed(j, free.1).map(|s| (j, s))
            }
            (Phase::Resting, Phase::Flying) if self.params.dislodge => {
                self.dislodge_speed(i, free.0).map(|s| (i, s))
            }
            _ => None,
        };
        let (vi2, vj2, impulse) = match (gi.phase, gj.phase, rebound) {
            (Phase::Flying, Phase::Flying, _) => free,
            (_, _, Some((target, speed))) => {
                let (vi2, vj2, impulse) = free;
                let vt = if target == j { vj2 } else { vi2 };
                let (vx, vy) = self.rebound_tangential(vt.x, vt.y, speed);
                let vt = Vector3::new(vx, vy, speed);
                dislodged = Some(target);
                if target == j {
                    (vi2, vt, impulse)
                } else {
                    (vt, vj2, impulse)
                }
            }
            (Phase::Flying, Phase::Resting, None) => {
                let dv = (1.0 + e) * vn.max(0.0);
                (vi + n * dv, vj, gi.mass * dv)
            }
            (Phase::Resting, Phase::Flying, None) => {
                let dv = (1.0 + e) * vn.max(0.0);
                (vi, vj - n * dv, gj.mass * dv)
            }
            (Phase::Resting, Phase::Resting, _) => {
                return Err(Error::Simulation {
                    time: t,
                    message: format!("collision predicted between resting grains {i} and {j}"),
                })
            }
        };
        let (vi2, vj2) = self.floor_separation(&gi, &gj, vi2, vj2, n);
        let (qi, qj) = match self.params.charge_exchange {
            ChargeExchange::None => (gi.charge, gj.charge),
            ChargeExchange::Conductor => {
                let a = 0.5 * (gi.radius + gj.radius);
                let polar = self.params.charging.kq * a * a * self.params.field.value(t) * n.z;
                let mean = 0.5 * (gi.charge + gj.charge);
                (mean + polar, mean - polar)
            }
        };
        for (k, mut r, v, q) in [(i, ri, vi2, qi), (j, rj - shift, vj2, qj)] {
            self.grains[k].last_collision = t;
            if self.grains[k].is_flying() {
                self.relaunch(k, r, v, q);
            } else if dislodged == Some(k) {
                // It leaves the plate as at a lift-off: with the contact
                // charge of this instant, from where it rested.
                let chi = self.screening_factor(k);
                let radius = self.grains[k].radius;
                let q = self
                    .params
                    .charging
                    .bottom_charge(radius, self.params.field.value(t), chi);
                r.z = radius;
                self.update_resting_neighbors(k, false)?;
                self.relaunch(k, r, v, q);
                self.counters.dislodged += 1;
            } else {
                self.grains[k].charge = q;
            }
        }
        self.counters.events[EventKind::Collision.index()] += 1;
        if self.params.min_separation_speed == 0.0 && !self.all_force_free() {
            self.check_not_pressed(i, j, shift)?;
        }
        if handler.wants_records() {
            let sigma = gi.radius + gj.radius;
            for (k, partner) in [(i, j), (j, i)] {
                let mut rec = self.record(k, EventKind::Collision, Some(partner), vn, impulse);
                rec.contact_distance = sigma;
                handler.on_event(&rec)?;
            }
        }
        // Resolved unless the plate has just sent a dislodged grain back
        // up (into the flier, perhaps: a real approach at this instant).
        self.resolved_pair = dislodged.is_none().then_some((i, j));
        self.predict(i)?;
        if self.grains[j].is_flying() {
            self.predict(j)?;
        }
        self.resolved_pair = None;
        self.after_event(&[i, j])
    }

    /// The partner grain `i` is colliding with now, if any.
    #[inline]
    fn resolved_partner(&self, i: usize) -> Option<usize> {
        match self.resolved_pair {
            Some((a, b)) if a == i => Some(b),
            Some((a, b)) if b == i => Some(a),
            _ => None,
        }
    }

    /// After the collision of `i` and `j` (`j` shifted by `shift`): an
    /// error if they are still pressed together (see
    /// [`ContactStatus::Pressed`]). Without a separation floor the next
    /// collision would come at this same instant, and the next, for ever.
    fn check_not_pressed(&self, i: usize, j: usize, shift: Vector3<f64>) -> Result<()> {
        let phase = self.params.field.sin_cos_at(self.now);
        let rel = self.relative_motion(i, j, shift, phase);
        let sigma = self.grains[i].radius + self.grains[j].radius;
        let status = contact_status_grain_grain(
            rel.dr,
            rel.dv,
            rel.vertical.acceleration(0.0),
            touch_gap(sigma),
            true,
        );
        if status != ContactStatus::Pressed {
            return Ok(());
        }
        Err(Error::Simulation {
            time: self.now,
            message: format!(
                "grains {i} and {j} are pressed together by the field or gravity with no speed to \
                 separate: hard spheres would collide again and again at this instant (a Zeno \
                 stall); set contact.min_separation_speed > 0"
            ),
        })
    }

    fn cross_cell(&mut self, i: usize, axis: usize, step: i32) -> Result<()> {
        self.counters.cell_exits += 1;
        let mut wrapped = false;
        if let Some(cells) = self.cells.as_mut() {
            let cell = cells.cell_of(i);
            let (next, shift) = cells.step(cell, axis, step);
            cells.remove(i);
            cells.insert(i, next);
            if shift != 0.0 {
                // The anchor moves by a box length: predictions made with the
                // old coordinates are stale.
                let g = &mut self.grains[i];
                g.flight.r0[axis] += shift;
                g.version = g.version.wrapping_add(1);
                wrapped = true;
            }
        }
        if wrapped {
            self.predict(i)
        } else {
            self.predict_scanning(i, Some((axis, step)))
        }
    }

    /// Grain `i` may leave its skin sphere: the sphere moves to where it
    /// is, wrapped into the box (which moves its anchor by a box length,
    /// making predictions against it stale), and its list is rebuilt. Its
    /// new neighbours are tested in its new prediction, which tells the
    /// partner it finds.
    fn leave_skin(&mut self, i: usize) -> Result<()> {
        self.counters.list_rebuilds += 1;
        let (mut r, _) = self.raw_state(i, self.now);
        let periodic_z = !self.params.has_plates();
        let mut wrapped = false;
        for axis in 0..3 {
            if axis == 2 && !periodic_z {
                continue;
            }
            let length = self.box_length[axis];
            let shift = if r[axis] < 0.0 {
                length
            } else if r[axis] >= length {
                -length
            } else {
                continue;
            };
            self.grains[i].flight.r0[axis] += shift;
            wrapped = true;
        }
        if wrapped {
            let g = &mut self.grains[i];
            g.version = g.version.wrapping_add(1);
            r = self.raw_state(i, self.now).0;
        }
        let lists = self.lists.as_mut().expect("skin exits come with lists");
        lists.rebuild(i, r, wrapped);
        self.predict(i)
    }

    /// The latest time a search looks to from now. It does not depend on
    /// the end of the run, so that a shorter run is an exact prefix of a
    /// longer one (the polished roots do not depend on the run length).
    /// No search looks past the next change of the field.
    fn horizon(&self) -> f64 {
        (self.now + self.lookahead).min(self.next_change)
    }

    /// True when every grain flies free of any force, now and until the
    /// next field change: no gravity, no field, no plates to rest on (the
    /// hard-sphere gas), so every pair moves on a straight line.
    #[inline]
    fn all_force_free(&self) -> bool {
        self.drive.gravity == 0.0 && self.params.field.is_off() && !self.params.has_plates()
    }

    /// Vertical relative-acceleration terms of a grain: (electric, gravity).
    #[inline]
    fn vertical_terms(&self, i: usize) -> (f64, f64) {
        let g = &self.grains[i];
        if g.is_flying() {
            (g.flight.electric, self.drive.gravity)
        } else {
            (0.0, 0.0)
        }
    }

    /// The motion of `k` (shifted by `shift`) relative to `i`, from now.
    #[inline]
    fn relative_motion(
        &self,
        i: usize,
        k: usize,
        shift: Vector3<f64>,
        phase: (f64, f64),
    ) -> RelativeMotion {
        let (ri, vi) = self.raw_state(i, self.now);
        let (rk, vk) = self.raw_state(k, self.now);
        let dr = rk + shift - ri;
        let dv = vk - vi;
        let (ei, gi) = self.vertical_terms(i);
        let (ek, gk) = self.vertical_terms(k);
        RelativeMotion::new(dr, dv, ek - ei, gk - gi, self.drive.omega, phase)
    }

    /// Time of grain `k`'s pending event (infinite when idle): the
    /// calendar's entry, the one copy of it.
    #[inline]
    fn pending_time(&self, k: usize) -> f64 {
        self.calendar
            .time_of(k)
            .map_or(f64::INFINITY, |t| t.into_inner())
    }

    #[inline(always)]
    fn set_pending(&mut self, i: usize, what: Pending, time: f64) -> Result<()> {
        self.pending[i] = what;
        if what == Pending::Idle {
            self.calendar.cancel(i);
        } else {
            self.counters.calendar_updates += 1;
            self.calendar.schedule(i, event_time(time, i)?);
        }
        Ok(())
    }

    /// Starts loading the records of grain `i`'s listed neighbours (with
    /// the lists): the first cache line of each, all that a straight-line
    /// pair test reads. At large `N` they are scattered over a table far
    /// larger than the caches; loaded together, their misses overlap.
    #[inline(always)]
    fn prefetch_neighbors(&self, i: usize) {
        if let Some(lists) = &self.lists {
            for nb in lists.of(i) {
                prefetch_read(&self.grains[nb.grain]);
            }
        }
    }

    /// The next event of grain `i` after its pending collision went stale
    /// (the partner's trajectory changed; its own did not), from the
    /// runner-up of its last scan: that collision if its partner is
    /// unchanged, else a recheck at its time; its skin exit if that comes
    /// first. A new scan when there is no runner-up (already used, or not
    /// a hard-sphere gas).
    fn predict_after_stale(&mut self, i: usize) -> Result<()> {
        let second = self.runner_up.get(i).copied().unwrap_or(RunnerUp::NONE);
        if second.entry == RunnerUp::SPENT || !self.all_force_free() {
            return self.predict(i);
        }
        self.counters.runner_ups += 1;
        self.runner_up[i].entry = RunnerUp::SPENT;
        let lists = self.lists.as_ref().expect("runner-ups come with lists");
        let exit = time_of_exit_grain_sphere_straight(
            &self.grains[i].flight,
            self.now,
            lists.centre(i),
            lists.reach(),
            second.time,
        );
        let (what, time) = match second.partner() {
            _ if exit < second.time => (Pending::SkinExit, exit),
            Some((k, image)) if self.grains[k].version == second.version => {
                let what = Pending::Collision {
                    partner: k as u32,
                    version: second.version,
                    image,
                };
                (what, second.time)
            }
            // No second collision, or its partner changed too: every pair
            // i holds comes no earlier, so a new scan can wait till then.
            _ => (Pending::Recheck, second.time),
        };
        self.set_pending(i, what, time.max(self.now))
    }

    /// Predicts the next event of grain `i` from now, scanning all its
    /// neighbours, and schedules it.
    fn predict(&mut self, i: usize) -> Result<()> {
        self.predict_scanning(i, None)
    }

    /// The next plate hit of flier `i` (absolute time), or with image-force
    /// zones its next zone exit, cached per trajectory version: cell exits
    /// and rechecks do not repeat the search. (Inline: the lone grain's
    /// loop then keeps the hit it finds in registers.)
    #[inline]
    fn plate_event(&mut self, i: usize, horizon: f64) -> Option<(f64, Pending)> {
        if !self.params.has_plates() {
            return None;
        }
        let g = &self.grains[i];
        let cached = self.plate_cache[i];
        if cached.version == g.version
            && cached.t0 == g.flight.t0
            && (cached.status != PlateStatus::Neither || cached.time >= horizon)
        {
            return cached.pending();
        }
        self.counters.plate_searches += 1;
        let motion = g.flight.vertical(&self.drive);
        let (span, t0, tol) = (horizon - g.flight.t0, g.flight.t0, self.params.tolerance);
        // With image-force zones the search is for the first exit from the
        // grain's zone: a plate hit or a crossing (up or down).
        let (dt, status, velocity, crossing, phase) = match &self.image_zones {
            None => {
                let hit =
                    time_of_impact_grain_plates(&motion, g.radius, self.params.gap, span, t0, tol);
                (hit.time, hit.status, hit.velocity, None, hit.phase)
            }
            Some(zones) => {
                let exit = zones.time_of_exit_grain_zone(
                    i,
                    &motion,
                    g.radius,
                    self.params.gap,
                    span,
                    t0,
                    tol,
                );
                // A crossing is cached as a found exit (status not `Neither`).
                let (time, velocity) = (exit.time, exit.velocity);
                match exit.status {
                    ZoneExitStatus::Plate(status) => (time, status, velocity, None, None),
                    ZoneExitStatus::Up => (time, PlateStatus::Top, velocity, Some(true), None),
                    ZoneExitStatus::Down => {
                        (time, PlateStatus::Bottom, velocity, Some(false), None)
                    }
                    ZoneExitStatus::Neither => (time, PlateStatus::Neither, velocity, None, None),
                }
            }
        };
        let (time, phase) = if status == PlateStatus::Neither {
            (horizon, (0.0, 1.0))
        } else {
            let time = (t0 + dt).max(self.now);
            // The search's phase is that of t0 + dt.
            let known = phase.filter(|_| time == t0 + dt);
            (
                time,
                known.unwrap_or_else(|| self.params.field.sin_cos_at(time)),
            )
        };
        self.plate_cache[i] = PlateCache {
            version: g.version,
            t0,
            status,
            time,
            velocity,
            phase,
            crossing,
        };
        self.plate_cache[i].pending()
    }

    /// Flier `i` crosses a face between image-force zones (bookkeeping,
    /// not an event of the stream): re-anchored on the face with its
    /// velocity from the old closed form, it flies on with the new zone's
    /// force factor, and its next event is predicted anew.
    fn cross_zone(&mut self, i: usize, up: bool) -> Result<()> {
        self.counters.zone_crossings += 1;
        self.reanchor(i);
        let (radius, gap) = (self.grains[i].radius, self.params.gap);
        let zones = self
            .image_zones
            .as_mut()
            .expect("zone crossing without zones");
        let face = zones.cross(i, up, radius, gap);
        let electric = self.electric_term(i, self.grains[i].charge);
        let g = &mut self.grains[i];
        g.flight.r0.z = face;
        g.flight.electric = electric;
        g.version = g.version.wrapping_add(1);
        self.predict(i)
    }

    /// The next event of flier `i` on its own, before any pair is looked
    /// at: its plate hit (or zone crossing) if it comes by the horizon,
    /// else a recheck there.
    #[inline(always)]
    fn next_own_event(&mut self, i: usize) -> (Pending, f64) {
        let horizon = self.horizon();
        match self.plate_event(i, horizon) {
            Some((t, what)) if t <= horizon => (what, t),
            _ => (Pending::Recheck, horizon),
        }
    }

    /// Predicts the next event of grain `i`. After a cell exit
    /// (`entered = Some((axis, step))`) only the newly neighbouring layer of
    /// cells is scanned, the best pair found before being still valid;
    /// otherwise all 27 cells are.
    fn predict_scanning(&mut self, i: usize, entered: Option<(usize, i32)>) -> Result<()> {
        self.counters.predictions += 1;
        let now = self.now;
        if !self.grains[i].is_flying() {
            let chi = self.screening_factor(i);
            let threshold = self.liftoff_threshold(i, chi);
            // A lift-off after the next field change is predicted again at
            // the change; with a scattered threshold, one after the next
            // zero of the field at the zero, with the new offset.
            let until = self
                .scatter
                .as_ref()
                .map_or(self.next_change, |s| s.next_zero.min(self.next_change));
            return match self.params.field.first_time_at_least(now, threshold) {
                Some(t) if t < until => self.set_pending(i, Pending::Liftoff, t),
                _ => self.set_pending(i, Pending::Idle, f64::INFINITY),
            };
        }
        if self.lists.is_some() && self.all_force_free() {
            return self.predict_straight(i);
        }
        let (mut best, mut best_time) = self.next_own_event(i);
        if let Some(lists) = &self.lists {
            let exit = time_of_exit_grain_sphere(
                &self.grains[i].flight,
                &self.drive,
                now,
                lists.centre(i),
                lists.reach(),
                best_time,
            );
            if exit < best_time {
                best_time = exit;
                best = Pending::SkinExit;
            }
            let mut pair = PairCandidate::NONE;
            self.counters.full_scans += 1;
            let mut scan = PairScan::new(self, i);
            scan.listed(self, lists, &mut best_time, &mut pair);
            self.counters.pair_tests += scan.tests;
            // Only a hard-sphere scan keeps a runner-up.
            if let Some(slot) = self.runner_up.get_mut(i) {
                *slot = RunnerUp::NONE;
            }
            return self.schedule_best(i, best, best_time, &pair, scan.undecided);
        }
        let Some(cells) = &self.cells else {
            return self.set_pending(i, best, best_time);
        };
        let cell = cells.cell_of(i);
        let (lo, hi) = cells.bounds(cell);
        let exit = time_of_exit_grain_cell(
            &self.grains[i].flight,
            &self.drive,
            now,
            lo,
            hi,
            cells.closed_z(cell),
            best_time,
            self.params.tolerance,
        );
        if exit.time < best_time {
            best_time = exit.time;
            best = Pending::CellExit {
                axis: exit.axis as u8,
                step: exit.step as i8,
            };
        }
        // The best pair already known, if the scan is partial and that
        // knowledge covers what the new layer could still beat.
        let prior = self.pair_best[i];
        let partial = entered.filter(|_| {
            best_time <= prior.scanned_until
                && (prior.time == f64::INFINITY
                    || (prior.time >= now
                        && self.grains[prior.partner as usize].version == prior.version))
        });
        let mut pair = if partial.is_some() {
            prior
        } else {
            PairCandidate::NONE
        };
        best_time = best_time.min(pair.time);
        let mut block = [NeighborCell {
            cell: 0,
            image: [0; 3],
        }; 27];
        let mut count = 0;
        let mut collect = |nc| {
            block[count] = nc;
            count += 1;
        };
        match partial {
            Some((axis, step)) => cells.for_each_entered_layer_cell(cell, axis, step, collect),
            None => {
                self.counters.full_scans += 1;
                cells.for_each_neighbor_cell(cell, &mut collect)
            }
        }
        let mut scan = PairScan::new(self, i);
        scan.cells(self, &block[..count], &mut best_time, &mut pair);
        self.counters.pair_tests += scan.tests;
        pair.scanned_until = if partial.is_some() {
            prior.scanned_until.min(scan.scanned_until)
        } else {
            scan.scanned_until
        };
        self.pair_best[i] = pair;
        self.schedule_best(i, best, best_time, &pair, scan.undecided)
    }

    /// [`Simulation::predict_scanning`] of flier `i` in a hard-sphere gas
    /// with the lists: the same event from the same numbers, without the
    /// steps that cannot apply there (plates, fields, curved pairs,
    /// undecided searches, telling the partner).
    fn predict_straight(&mut self, i: usize) -> Result<()> {
        self.counters.full_scans += 1;
        let lists = self
            .lists
            .as_ref()
            .expect("straight predictions come with lists");
        let (now, horizon) = (self.now, self.horizon());
        let exit = time_of_exit_grain_sphere_straight(
            &self.grains[i].flight,
            now,
            lists.centre(i),
            lists.reach(),
            horizon,
        );
        let scan = StraightScan::run(&self.grains, lists, i, now, horizon);
        self.counters.pair_tests += scan.tests;
        if let Some(slot) = self.runner_up.get_mut(i) {
            *slot = scan.runner_up;
        }
        let pair = scan.pair;
        // A collision at the skin exit's instant comes first (as in
        // `schedule_best`); no event before the horizon: a recheck then.
        let (what, time) = if pair.time <= exit.min(horizon) && pair.time < f64::INFINITY {
            let what = Pending::Collision {
                partner: pair.partner,
                version: pair.version,
                image: pair.image,
            };
            (what, pair.time)
        } else if exit < horizon {
            (Pending::SkinExit, exit)
        } else {
            (Pending::Recheck, horizon)
        };
        self.set_pending(i, what, time)
    }

    /// Schedules grain `i`'s next event: the best single-grain event
    /// `best` at `best_time`, unless its scan gave up undecided earlier or
    /// found the collision `pair` first, which its partner is told of.
    fn schedule_best(
        &mut self,
        i: usize,
        mut best: Pending,
        mut best_time: f64,
        pair: &PairCandidate,
        undecided: Option<f64>,
    ) -> Result<()> {
        if let Some(t) = undecided.filter(|&t| t <= best_time) {
            return self.set_pending(i, Pending::Recheck, t);
        }
        if pair.time <= best_time && pair.time < f64::INFINITY {
            let k = pair.partner as usize;
            best = Pending::Collision {
                partner: pair.partner,
                version: pair.version,
                image: pair.image,
            };
            // Between plates the partner is told (it pops the pair first
            // if its index is lower: the order of the event stream). With
            // the lists it need not be: its own pending event comes later,
            // and the collision re-predicts it anyway.
            if self.lists.is_none()
                && self.grains[k].is_flying()
                && pair.time < self.pending_time(k)
            {
                let back = Pending::Collision {
                    partner: i as u32,
                    version: self.grains[i].version,
                    image: pair.image.map(|c| -c),
                };
                self.set_pending(k, back, pair.time)?;
            }
            best_time = pair.time;
        }
        self.set_pending(i, best, best_time)
    }

    /// After grain `i` came to rest: fliers that will now hit it sooner
    /// than their pending event are told.
    fn notify_fliers(&mut self, i: usize) -> Result<()> {
        let Some(cells) = self.grid() else {
            return Ok(());
        };
        let now = self.now;
        let cell = cells.cell_of(i);
        let phase = self.params.field.sin_cos_at(now);
        let mut updates = Vec::new();
        let mut nearby = Vec::new();
        cells.for_each_neighbor_cell(cell, |nc| {
            let shift = self.image_shift(nc.image);
            cells.for_each_in_cell(nc.cell, |k| {
                if k == i || !self.grains[k].is_flying() {
                    return;
                }
                nearby.push(k);
                // Seen from k, i sits at -shift.
                let rel = self.relative_motion(k, i, -shift, phase);
                let sigma = self.grains[i].radius + self.grains[k].radius;
                let hit = time_of_impact_grain_grain(&rel, sigma, self.pending_time(k) - now);
                let t = now + hit.time;
                if t < self.pending_time(k) {
                    match hit.status {
                        PairStatus::Impact => updates.push((
                            k,
                            Pending::Collision {
                                partner: i as u32,
                                version: self.grains[i].version,
                                image: nc.image.map(|c| -c),
                            },
                            t,
                        )),
                        PairStatus::Undecided => updates.push((k, Pending::Recheck, t)),
                        PairStatus::Miss => {}
                    }
                }
            });
        });
        self.counters.pair_tests += updates.len() as u64;
        // What these fliers knew of i's pairs was about its flight: their
        // next cell exit must scan everything again.
        for k in nearby {
            if let Some(prior) = self.pair_best.get_mut(k) {
                prior.scanned_until = f64::NEG_INFINITY;
            }
        }
        for (k, what, t) in updates {
            self.set_pending(k, what, t)?;
        }
        Ok(())
    }

    /// Audit after an event that involved `involved`.
    fn after_event(&mut self, involved: &[usize]) -> Result<()> {
        if !self.audit {
            return Ok(());
        }
        for &i in involved {
            self.audit_grain(i)?;
        }
        if self.audit_countdown == 0 {
            self.audit_countdown = self.grains.len().max(1);
            for i in 0..self.grains.len() {
                self.audit_grain(i)?;
            }
        }
        self.audit_countdown -= 1;
        Ok(())
    }

    /// Checks grain `i` against the gap and its neighbours.
    pub fn audit_grain(&self, i: usize) -> Result<()> {
        let t = self.now;
        let (ri, _) = self.raw_state(i, t);
        let g = &self.grains[i];
        let fail = |message: String| Error::Simulation { time: t, message };
        if !ri.iter().all(|c| c.is_finite()) {
            return Err(fail(format!("audit: grain {i} has a non-finite position")));
        }
        if self.params.has_plates() {
            let slack = 1e-9 * g.radius;
            if ri.z < g.radius - slack || ri.z > self.params.gap - g.radius + slack {
                return Err(fail(format!(
                    "audit: grain {i} outside the gap at z = {:?} m",
                    ri.z
                )));
            }
        }
        if let Some(lists) = &self.lists {
            let off = (ri - lists.centre(i)).norm();
            if off > lists.reach() + 1e-9 * g.radius {
                return Err(fail(format!(
                    "audit: grain {i} left its skin sphere ({off:?} m from its centre, reach {:?} m)",
                    lists.reach()
                )));
            }
            if let Some(wrong) = lists.check(i) {
                return Err(fail(format!("audit: neighbour lists: {wrong}")));
            }
        }
        if let (Some(zones), true) = (&self.image_zones, g.is_flying()) {
            let (lo, hi) = zones.faces(i, g.radius, self.params.gap);
            let slack = 1e-9 * g.radius;
            if ri.z < lo - slack || ri.z > hi + slack {
                return Err(fail(format!(
                    "audit: grain {i} outside its image-force zone at z = {:?} m ({lo:?} to {hi:?})",
                    ri.z
                )));
            }
        }
        if let Some(cells) = &self.cells {
            let (lo, hi) = cells.bounds(cells.cell_of(i));
            let slack = 1e-9 * g.radius;
            for axis in 0..3 {
                if ri[axis] < lo[axis] - slack || ri[axis] > hi[axis] + slack {
                    return Err(fail(format!(
                        "audit: grain {i} left its cell along axis {axis} ({:?} not in [{:?}, {:?}])",
                        ri[axis], lo[axis], hi[axis]
                    )));
                }
            }
        }
        if let Some(cells) = self.grid() {
            let mut bad = None;
            cells.for_each_neighbor_cell(cells.cell_of(i), |nc| {
                cells.for_each_in_cell(nc.cell, |k| {
                    if k == i || bad.is_some() {
                        return;
                    }
                    let (rk, _) = self.raw_state(k, t);
                    let sigma = g.radius + self.grains[k].radius;
                    let dist = (rk + self.image_shift(nc.image) - ri).norm();
                    if dist < sigma * (1.0 - 1e-9) {
                        bad = Some((k, dist / sigma));
                    }
                });
            });
            if let Some((k, ratio)) = bad {
                return Err(fail(format!(
                    "audit: grains {i} and {k} overlap (distance {ratio:?} of contact)"
                )));
            }
        }
        Ok(())
    }
}
