//! The grain contacts of a step: the Verlet list rebuilt from the cell
//! list when a grain has drifted half the skin, the pairs that overlap,
//! merged with those of the last step (a contact keeps its law; a new one
//! gets the elastic law under the TC model), and the contacts that ended.
//!
//! Owns `pairs` and `exits` of the stepper and the Verlet list; computes
//! springs of the contacts but no other force.

use super::body::Pair;
use super::{TimeStepper, MAX_PAIR_OVERLAP};
use crate::error::{Error, Result};
use nalgebra::Vector3;

impl TimeStepper {
    /// The grain contacts at the current positions, sorted, with their laws
    /// carried over from the previous step or chosen at onset (TC model);
    /// the contacts that ended go to `exits`.
    pub(super) fn find_pairs(&mut self, t: f64, initial: bool) -> Result<()> {
        let mut next = std::mem::take(&mut self.scratch_pairs);
        next.clear();
        if self.cells.is_some() && (initial || 2.0 * self.max_drift.sqrt() >= self.skin) {
            self.rebuild_neighbors();
        }
        let mut tests = 0u64;
        for &(i, j) in &self.neighbors {
            tests += 1;
            let (bi, bj) = (&self.bodies[i as usize], &self.bodies[j as usize]);
            let d = self.separation(&bi.r, &bj.r);
            let sigma = bi.radius + bj.radius;
            let dist2 = d.norm_squared();
            if dist2 < sigma * sigma {
                let dist = dist2.sqrt();
                next.push(Pair {
                    i,
                    j,
                    n: d / dist,
                    overlap: sigma - dist,
                    sigma,
                    reduced_mass: bi.mass * bj.mass / (bi.mass + bj.mass),
                    law: self.grain_law,
                    spring: 0.0,
                    lambda: 0.0,
                    force: 0.0,
                    new: !initial,
                });
            }
        }
        self.counters.pair_tests += tests;
        // Merge with the previous contacts.
        self.exits.clear();
        let tc = self.params.tc;
        let mut old = 0;
        for p in next.iter_mut() {
            while old < self.pairs.len() && (self.pairs[old].i, self.pairs[old].j) < (p.i, p.j) {
                self.exits.push(self.pairs[old]);
                old += 1;
            }
            if old < self.pairs.len() && (self.pairs[old].i, self.pairs[old].j) == (p.i, p.j) {
                p.law = self.pairs[old].law;
                p.new = false;
                old += 1;
            } else if p.new {
                let (bi, bj) = (&self.bodies[p.i as usize], &self.bodies[p.j as usize]);
                if tc > 0.0 && (t - bi.last_collision < tc || t - bj.last_collision < tc) {
                    p.law = self.elastic_law;
                }
            }
            // Overlaps as fractions of the radius (equal radii: sigma / 2).
            self.max_overlap = self.max_overlap.max(2.0 * p.overlap / p.sigma);
            if p.overlap > MAX_PAIR_OVERLAP * p.sigma {
                return Err(Error::Simulation {
                    time: t,
                    message: format!(
                        "grains {} and {} overlap by {:e} m, {:.0}% of their contact distance: \
                         the contacts are far too soft for these impacts; reduce --dt or --contact-steps",
                        p.i,
                        p.j,
                        p.overlap,
                        100.0 * p.overlap / p.sigma
                    ),
                });
            }
            p.spring = p.law.spring_force(p.reduced_mass, p.overlap);
        }
        self.exits.extend_from_slice(&self.pairs[old..]);
        self.scratch_pairs = std::mem::replace(&mut self.pairs, next);
        Ok(())
    }

    /// The Verlet list: every pair closer than the contact distance plus
    /// the skin, from the cell list at the current positions (sorted, so
    /// the contacts found from it come sorted too).
    fn rebuild_neighbors(&mut self) {
        let Some(cells) = self.cells.as_mut() else {
            return;
        };
        cells.rebuild(self.bodies.iter().map(|b| (&b.r, b.radius)));
        let mut list = std::mem::take(&mut self.neighbors);
        list.clear();
        let tests = cells.for_each_near_pair(self.skin, |i, j, _| {
            list.push((i as u32, j as u32));
        });
        list.sort_unstable();
        self.neighbors = list;
        self.counters.pair_tests += tests;
        self.drift.iter_mut().for_each(|d| *d = Vector3::zeros());
        self.max_drift = 0.0;
        self.rebuilds += 1;
    }
}
