//! Screening by resting neighbours (docs/model.md, "Screening in
//! clusters"; the dipole kernel of docs/model-extensions.md): the factor
//! `chi` of a grain touching the bottom plate, from its maintained count
//! (step kernel) or its kernel weight summed afresh (dipole kernel), and
//! the bookkeeping when a grain joins or leaves the resting ones.
//!
//! Owns the use of the resting grid and of each grain's neighbour count;
//! the law `chi(n)` itself is `model::charge`, the running sums that spare
//! most fresh sums are `screening_bound.rs`.

use crate::engine::world::World;
use crate::model::charge::{Screening, ScreeningKernel};

impl World {
    /// The screening factor of grain `i` touching the bottom plate: from its
    /// maintained count when it rests, counted now when it lands.
    #[inline]
    pub(in crate::engine) fn screening_factor(&self, i: usize) -> f64 {
        if self.resting.is_none() {
            return 1.0;
        }
        self.screening_factor_counted(i)
    }

    /// [`World::screening_factor`] when screening is on.
    pub(in crate::engine) fn screening_factor_counted(&self, i: usize) -> f64 {
        let Some(screening) = self
            .params
            .charging
            .screening
            .filter(|_| self.resting.is_some())
        else {
            return 1.0;
        };
        if let ScreeningKernel::Dipole { .. } = screening.kernel {
            if !self.grains[i].is_flying() {
                if let Some((chi, true)) = self.bounded_screening_factor(i) {
                    return chi;
                }
            }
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
    pub(in crate::engine) fn screening_weight(&self, i: usize, screening: &Screening) -> f64 {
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
    pub(in crate::engine) fn for_each_resting_neighbor(
        &self,
        i: usize,
        visit: impl FnMut(usize, f64, f64),
    ) {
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
    pub(in crate::engine) fn count_resting_neighbors(&self, i: usize) -> u32 {
        let mut n = 0;
        self.for_each_resting_neighbor(i, |_, _, _| n += 1);
        n
    }

    /// Grain `i` came to rest (`arrives`) or left the plate: it joins or
    /// leaves the resting grid, and its resting neighbours gain or lose a
    /// neighbour. Returns those neighbours, whose lift-off instants are to
    /// be predicted anew (in this order).
    pub(in crate::engine) fn update_resting_neighbors(
        &mut self,
        i: usize,
        arrives: bool,
    ) -> Vec<usize> {
        if self.resting.is_none() {
            return Vec::new();
        }
        let r = self.grains[i].flight.r0;
        let mut near = Vec::new();
        self.for_each_resting_neighbor(i, |k, d2, _| near.push((k, d2)));
        self.update_running_weights(i, arrives, &near);
        let around: Vec<usize> = near.iter().map(|&(k, _)| k).collect();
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
        around
    }
}
