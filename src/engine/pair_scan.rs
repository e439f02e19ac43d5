//! The pair tests of one prediction: a grain's state evaluated once, then
//! each neighbour (of the 27 cells, or of its list) tested against the best
//! collision found so far ([`PairScan`]); in a hard-sphere gas the list
//! scan that keeps the two earliest ([`StraightScan`]).
//!
//! Owns the scan loops and their shortcuts (straight-line pairs, the
//! planar prefilter of curved ones, two lanes at a time); the pair
//! predictions themselves are `predict/`. It reads the world and changes
//! nothing in it.

use super::pending::{PairCandidate, RunnerUp};
use super::world::World;
use crate::engine::grain::Grain;
use crate::engine::predict::{
    time_of_impact_grain_grain, time_of_impact_grain_grain_drifting,
    time_of_impact_grain_grain_linear, time_of_impact_grain_grain_linear_x2, PairStatus,
    RelativeMotion,
};
use crate::engine::spatial::cells::{CellGrid, NeighborCell};
use crate::engine::spatial::neighbor_list::{Neighbor, NeighborLists, IMAGES};
use crate::model::trajectory::Drive;
use crate::numerics::lanes::{F64x2, Vec3x2};
use nalgebra::Vector3;

/// The pair tests of one prediction of grain `i`: its state is evaluated
/// once, then each neighbour is tested against the current best.
pub(super) struct PairScan {
    pub(super) i: usize,
    pub(super) now: f64,
    pub(super) r: Vector3<f64>,
    pub(super) v: Vector3<f64>,
    pub(super) electric: f64,
    pub(super) gravity: f64,
    pub(super) radius: f64,
    /// `sin` and `cos` of the field phase now, once a curved search has
    /// asked for them (many scans make none).
    phase: Option<(f64, f64)>,
    pub(super) horizon: f64,
    pub(super) scanned_until: f64,
    pub(super) tests: u64,
    pub(super) undecided: Option<f64>,
    /// Grain `i` flies free of any force (no gravity, no charge): a
    /// neighbour in the same case moves on a straight line relative to it.
    pub(super) force_free: bool,
    /// The partner `i` has just collided with, if any: their contact now
    /// is resolved (see [`RelativeMotion::resolved`]).
    pub(super) resolved_partner: Option<usize>,
    /// A height grain `i`'s centre stays above until its own next event:
    /// the lower face of its image-force zone (`-inf` without zones). A
    /// resting grain lower than `floor` by a contact distance cannot be
    /// reached by a curved search, which stops at that event.
    pub(super) floor: f64,
    /// How far a curved search looks, at most: grain `i`'s own next
    /// event (plate hit or zone exit), past its cell exit, when the
    /// scan's knowledge is kept for the partial scans of the cells it
    /// enters before then; `-inf` to look no further than the scan's
    /// best event (a search stops there).
    pub(super) lookahead: f64,
}

impl PairScan {
    pub(super) fn new(world: &World, resolved_partner: Option<usize>, i: usize) -> Self {
        if world.all_force_free() {
            return Self::straight(world, resolved_partner, i);
        }
        Self::from_state(world, resolved_partner, i, world.raw_state(i, world.now))
    }

    /// [`PairScan::new`] from grain `i`'s state `(r, v)` now
    /// ([`World::raw_state`]), when the caller has it at hand.
    #[inline(always)]
    pub(super) fn from_state(
        world: &World,
        resolved_partner: Option<usize>,
        i: usize,
        (r, v): (Vector3<f64>, Vector3<f64>),
    ) -> Self {
        let (electric, gravity) = world.vertical_terms(i);
        PairScan {
            i,
            now: world.now,
            r,
            v,
            electric,
            gravity,
            radius: world.grains[i].radius,
            phase: None,
            horizon: world.horizon(),
            scanned_until: world.horizon(),
            tests: 0,
            undecided: None,
            force_free: world.grains[i].is_flying()
                && electric == 0.0
                && gravity == 0.0
                && world.drive.drag == 0.0,
            resolved_partner,
            floor: world.zone_floor(i),
            lookahead: f64::NEG_INFINITY,
        }
    }

    /// [`PairScan::new`] in a hard-sphere gas: no force, no field phase.
    #[inline(always)]
    pub(super) fn straight(world: &World, resolved_partner: Option<usize>, i: usize) -> Self {
        let g = &world.grains[i];
        let (r, v) = g.flight.straight_state_at(world.now);
        let horizon = world.horizon();
        PairScan {
            i,
            now: world.now,
            r,
            v,
            electric: 0.0,
            gravity: 0.0,
            radius: g.radius,
            phase: Some((0.0, 1.0)),
            horizon,
            scanned_until: horizon,
            tests: 0,
            undecided: None,
            force_free: true,
            resolved_partner,
            floor: f64::NEG_INFINITY,
            lookahead: f64::NEG_INFINITY,
        }
    }

    /// True when a straight-line impact with `k` after `time` is the
    /// contact `i` and `k` have just resolved: touching, and approaching
    /// only by the round-off of that collision (in a straight line a pair
    /// touching without approaching leaves).
    #[inline]
    pub(super) fn resolved_now(&self, k: usize, time: f64) -> bool {
        time == 0.0 && self.resolved_partner == Some(k)
    }

    /// Tests every grain of the neighbouring cells `block`. One call per
    /// prediction: the set-up of the scan is paid once, not per cell.
    /// Never inlined, so that profiles show the pair tests as one stage.
    #[inline(never)]
    pub(super) fn cells(
        &mut self,
        world: &World,
        block: &[NeighborCell],
        best_time: &mut f64,
        pair: &mut PairCandidate,
    ) {
        let Some(cells) = &world.cells else { return };
        for &nc in block {
            self.cell(world, cells, nc, best_time, pair);
        }
    }

    /// Tests every grain of one neighbouring cell.
    #[inline(always)]
    pub(super) fn cell(
        &mut self,
        world: &World,
        cells: &CellGrid,
        nc: NeighborCell,
        best_time: &mut f64,
        pair: &mut PairCandidate,
    ) {
        // A third of the cells are empty: skip them before any set-up.
        if cells.is_empty_cell(nc.cell) {
            return;
        }
        let shift = world.image_shift(nc.image);
        cells.for_each_in_cell(nc.cell, |k| {
            if k != self.i {
                self.test(world, k, nc.image, shift, best_time, pair);
            }
        });
    }

    /// Tests every grain of grain `i`'s neighbour list. One call per
    /// prediction; never inlined, so that profiles show the pair tests as
    /// one stage.
    #[inline(never)]
    pub(super) fn listed(
        &mut self,
        world: &World,
        lists: &NeighborLists,
        best_time: &mut f64,
        pair: &mut PairCandidate,
    ) {
        if !self.force_free {
            for nb in lists.of(self.i) {
                let shift = lists.shift(nb.image_code);
                self.test(
                    world,
                    nb.grain,
                    IMAGES[nb.image_code],
                    shift,
                    best_time,
                    pair,
                );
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
            let gk = &world.grains[k];
            let shift = lists.shift(nb.image_code);
            if !gk.is_flying() || gk.flight.electric != 0.0 {
                self.test(world, k, IMAGES[nb.image_code], shift, best_time, pair);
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
    pub(super) fn test(
        &mut self,
        world: &World,
        k: usize,
        image: [i8; 3],
        shift: Vector3<f64>,
        best_time: &mut f64,
        pair: &mut PairCandidate,
    ) {
        self.tests += 1;
        let gk = &world.grains[k];
        let (ek, gravity_k) = world.vertical_terms(k);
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
                gk.flight.state_at(&world.drive, self.now)
            };
            // (Under drag: a straight line in the stretched time.)
            let hit = time_of_impact_grain_grain_drifting(
                rk + shift - self.r,
                vk - self.v,
                sigma,
                self.horizon - self.now,
                world.drive.drag,
            );
            if hit.status == PairStatus::Impact && !self.resolved_now(k, hit.time) {
                pair.offer(self.now + hit.time, k, gk.version, image, best_time);
            }
            return;
        }
        self.test_curved(world, k, image, shift, (ek, gravity_k), best_time, pair);
    }

    /// [`PairScan::test`] of grain `k` on a curved path relative to `i`
    /// (their vertical terms `vertical_k` differ): the planar prefilter,
    /// then the certified curved search up to the current best.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn test_curved(
        &mut self,
        world: &World,
        k: usize,
        image: [i8; 3],
        shift: Vector3<f64>,
        (ek, gravity_k): (f64, f64),
        best_time: &mut f64,
        pair: &mut PairCandidate,
    ) {
        let gk = &world.grains[k];
        let sigma = self.radius + gk.radius;
        // A curved search stops at the current best, or looks further
        // ahead (up to `lookahead` or the best pair) so that what it finds
        // serves the partial scans after the grain's next cell exits.
        let limit = (*best_time).max(self.lookahead.min(pair.time));
        self.scanned_until = self.scanned_until.min(limit);
        // Grain i stays in its zone until then, above `floor`: a resting
        // grain a contact distance below is out of reach (the margin
        // covers the round-off of the zone exit's instant).
        if !gk.is_flying() && self.floor - gk.flight.r0.z >= sigma * (1.0 + 1e-9) {
            return;
        }
        if self.planar_miss(world, gk, shift, sigma, limit - self.now) {
            return;
        }
        let (rk, vk) = if gk.is_flying() {
            gk.flight.state_at(&world.drive, self.now)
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
            &world.drive,
            *self
                .phase
                .get_or_insert_with(|| world.params.field.sin_cos_at(world.now)),
        )
        .resolved(self.resolved_partner == Some(k));
        let hit = time_of_impact_grain_grain(&rel, sigma, limit - self.now);
        let t = self.now + hit.time;
        match hit.status {
            PairStatus::Impact => pair.offer(t, k, gk.version, image, best_time),
            PairStatus::Undecided => {
                // Nothing is known of this pair past `t`.
                self.scanned_until = self.scanned_until.min(t);
                if t < *best_time {
                    *best_time = t;
                    self.undecided = Some(t);
                }
            }
            PairStatus::Miss => {}
        }
    }

    /// True when grain `k` (record `gk`, in the image displaced by
    /// `shift`) stays farther than `sigma` from grain `i` in the plane for
    /// `span` from now. In the plane both move in straight lines, so the
    /// planar closest approach rules a pair out before its height (the
    /// costly part) is evaluated. (Under drag the pair covers only part of
    /// the line in the same time: the test stays safe.)
    #[inline(always)]
    fn planar_miss(
        &self,
        world: &World,
        gk: &Grain,
        shift: Vector3<f64>,
        sigma: f64,
        span: f64,
    ) -> bool {
        let [kx, ky, vkx, vky] = planar_state(gk, &world.drive, self.now);
        let dx = kx + shift.x - self.r.x;
        let dy = ky + shift.y - self.r.y;
        let (dvx, dvy) = (vkx - self.v.x, vky - self.v.y);
        let vv = dvx * dvx + dvy * dvy;
        let s_min = if vv > 0.0 {
            (-(dx * dvx + dy * dvy) / vv).clamp(0.0, span.max(0.0))
        } else {
            0.0
        };
        let (px, py) = (dx + dvx * s_min, dy + dvy * s_min);
        px * px + py * py > sigma * sigma * (1.0 + 1e-12)
    }
}

/// Position and velocity in the plane of grain `g` at `now`: `[x, y, vx,
/// vy]`.
#[inline(always)]
fn planar_state(g: &Grain, drive: &Drive, now: f64) -> [f64; 4] {
    let f = &g.flight;
    if g.is_flying() {
        f.planar_state_at(drive, now)
    } else {
        // (What the vacuum line gives for a grain at rest.)
        let dt = now - f.t0;
        [f.r0.x + 0.0 * dt, f.r0.y + 0.0 * dt, 0.0, 0.0]
    }
}

/// The list scan of one prediction in a hard-sphere gas (no gravity, no
/// field, no plates: every pair flies on a straight line): the earliest
/// and second-earliest collisions of grain `i` with its listed
/// neighbours, from the numbers of `PairScan::test`. Nothing of a
/// neighbour but its flight and radius is read in the loop, the first
/// cache line of its record; the versions of the two partners found are
/// read after it (no version changes during a scan).
pub(super) struct StraightScan {
    /// The earliest collision ([`PairCandidate::NONE`] when none).
    pub(super) pair: PairCandidate,
    /// The second-earliest, or the horizon.
    pub(super) runner_up: RunnerUp,
    /// Pair tests made.
    pub(super) tests: u64,
}

impl StraightScan {
    /// Scans grain `i`'s list from `now` to `horizon`. Never inlined, so
    /// that profiles show the pair tests as one stage.
    #[inline(never)]
    pub(super) fn run(
        grains: &[Grain],
        lists: &NeighborLists,
        i: usize,
        now: f64,
        horizon: f64,
    ) -> Self {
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
        // Two neighbours at a time, lane = neighbour (`crate::numerics::lanes`): the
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
        best.into_scan(grains, tests)
    }
}

/// The earliest and second-earliest collisions of a [`StraightScan`],
/// their partners packed with their image codes as in [`RunnerUp`]
/// (versions 0 until the scan ends).
pub(super) struct TwoEarliest {
    /// The earliest collision, or none at infinity.
    pub(super) first: RunnerUp,
    /// The second-earliest, or none at the horizon.
    pub(super) second: RunnerUp,
}

impl TwoEarliest {
    /// Takes the collision with neighbour `nb` at `t` if it comes before
    /// one of the two (the first on a tie).
    #[inline(always)]
    pub(super) fn offer(&mut self, t: f64, nb: Neighbor) {
        if t < self.first.time {
            if self.first.time < self.second.time {
                self.second = self.first;
            }
            self.first = RunnerUp::collision(t, nb.grain, nb.image_code, 0);
        } else if t < self.second.time {
            self.second = RunnerUp::collision(t, nb.grain, nb.image_code, 0);
        }
    }

    /// The scan's result, with the versions (0 until now) of the partners
    /// found read from `grains`.
    #[inline(always)]
    fn into_scan(self, grains: &[Grain], tests: u64) -> StraightScan {
        let TwoEarliest { first, mut second } = self;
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

    /// The time from which on `offer` takes nothing (neither time is NaN).
    #[inline(always)]
    pub(super) fn bound(&self) -> f64 {
        self.first.time.max(self.second.time)
    }
}
