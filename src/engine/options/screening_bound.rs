//! A certified bound on each resting grain's screening weight (the dipole
//! kernel, docs/model-extensions.md): a running sum, kept as neighbours
//! join and leave the plate, with a bound on its round-off, so that a
//! resting grain that cannot lift in this half-period is recognised
//! without summing its neighbours afresh.
//!
//! Why: with a kernel of range 8 a resting grain in a cluster has about
//! 200 neighbours. The engine sums them afresh (in grid order, so that a
//! run is reproducible and no round-off accumulates) whenever it decides
//! a lift-off; at every zero of the field for every resting grain, and
//! for the 200 neighbours of every grain that lands or lifts. Almost all
//! of these decisions are "cannot lift": the grain is screened to a
//! threshold far above the field. The running sum decides those in a few
//! operations and leaves the fresh sum to the grains that may lift, whose
//! instants are then computed exactly as before. The event stream is
//! unchanged to the bit: the bound only skips work whose outcome it
//! proves.
//!
//! Owns the running sums; the kernel is `model::charge`, the fresh sum and
//! the resting grid are `screening.rs`.

use crate::engine::world::World;

/// Each resting grain's summed kernel weight, kept incrementally in
/// single precision (8 bytes a grain: the tables stay under the design
/// bound of 300 bytes a grain), and a bound on how far it may lie from
/// the exact sum of the same terms. Single precision is enough for a
/// bound: it only decides the cases far from the threshold; the others
/// take the fresh sum in double precision.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(in crate::engine) struct RunningWeights {
    /// Per grain, the running sum of its resting neighbours' weights
    /// (meaningful while it rests).
    weight: Vec<f32>,
    /// Per grain, a bound on `|weight - S|`, `S` the exact (real) sum of
    /// the same terms.
    error: Vec<f32>,
}

/// The unit round-off of the running sums (`f32`), as an `f64`.
const EPS32: f64 = f32::EPSILON as f64;

impl RunningWeights {
    /// Running sums for `n` grains, all zero.
    pub(in crate::engine) fn new(n: usize) -> Self {
        RunningWeights {
            weight: vec![0.0; n],
            error: vec![0.0; n],
        }
    }

    /// Grain `k`'s sum is `weight`, its fresh sum of `terms` positive
    /// terms (recursive summation errs by at most `terms eps/2` of the
    /// sum), kept in single precision (rounding by at most `eps32/2`).
    fn set_fresh(&mut self, k: usize, weight: f64, terms: u32) {
        self.weight[k] = weight as f32;
        self.error[k] = as_bound((f64::from(terms) * f64::EPSILON + EPS32) * weight.abs());
    }

    /// Adds `term` (negative when a neighbour leaves) to grain `k`'s sum.
    /// The term is computed exactly as the fresh sum computes it; its
    /// rounding to single precision and the addition's, each at most
    /// `eps32/2` of the number rounded, join the bound.
    fn add(&mut self, k: usize, term: f64) {
        let w = self.weight[k] + term as f32;
        self.weight[k] = w;
        let rounding = EPS32 * (term.abs() + f64::from(w).abs());
        self.error[k] = as_bound(f64::from(self.error[k]) + rounding);
    }

    /// A number no larger than the fresh sum of grain `k`'s `terms` resting
    /// neighbours: the running sum less its own bound and the fresh sum's
    /// round-off (at most `(terms + 1) eps` of the sum).
    fn lower_bound(&self, k: usize, terms: u32) -> f64 {
        let (w, e) = (f64::from(self.weight[k]), f64::from(self.error[k]));
        let fresh = (f64::from(terms) + 2.0) * f64::EPSILON * (w.abs() + e);
        w - e - fresh
    }
}

/// `x` as an `f32` no smaller than `x` (a bound must not round down).
fn as_bound(x: f64) -> f32 {
    let y = x as f32;
    if f64::from(y) >= x {
        y
    } else {
        y.next_up()
    }
}

impl World {
    /// A screening factor no smaller than that of resting grain `i`'s
    /// fresh sum, and whether it is that factor exactly: every weight from
    /// `full_neighbors` up gives the least factor, so a grain whose bound
    /// lies there has its exact factor without a sum. `None` without the
    /// running sums.
    pub(in crate::engine) fn bounded_screening_factor(&self, i: usize) -> Option<(f64, bool)> {
        let weights = self.running_weights.as_ref()?;
        let screening = self.params.charging.screening?;
        let low = weights.lower_bound(i, self.grains[i].resting_neighbors);
        let saturated = low >= f64::from(screening.full_neighbors);
        Some((
            self.params.charging.screening_factor_of_weight(low),
            saturated,
        ))
    }

    /// Whether resting grain `i` can reach its lift-off threshold in this
    /// half-period at amplitude `e0`: decided from the running sum's bound
    /// when that suffices, else from the fresh sum. The answer is that of
    /// the fresh sum always: the factor, the mean threshold and the
    /// scattered threshold are each monotone in the weight, and so is
    /// their floating-point evaluation (rounding is monotone).
    ///
    /// A fresh sum made here restarts the grain's running sum, so that its
    /// bound stays tight.
    pub(in crate::engine) fn may_lift_at(&mut self, i: usize, e0: f64) -> bool {
        if let Some((chi, exact)) = self.bounded_screening_factor(i) {
            let lowest = self.liftoff_threshold(i, chi);
            if exact || lowest > e0 {
                return lowest <= e0;
            }
            self.refresh_running_weight(i);
        }
        let chi = self.screening_factor(i);
        self.liftoff_threshold(i, chi) <= e0
    }

    /// Sums resting grain `i`'s weight afresh and keeps it as its running
    /// sum.
    fn refresh_running_weight(&mut self, i: usize) {
        let Some(screening) = self.params.charging.screening else {
            return;
        };
        let weight = self.screening_weight(i, &screening);
        let terms = self.grains[i].resting_neighbors;
        if let Some(weights) = self.running_weights.as_mut() {
            weights.set_fresh(i, weight, terms);
        }
    }

    /// Every resting grain's running sum, from its fresh sum (at the
    /// start of a run).
    pub(in crate::engine) fn start_running_weights(&mut self) {
        if self.running_weights.is_none() {
            return;
        }
        for i in 0..self.grains.len() {
            if !self.grains[i].is_flying() {
                self.refresh_running_weight(i);
            }
        }
    }

    /// Grain `i` has just joined the resting grains (`arrives`) or left
    /// them: the running sums of `around` (its resting neighbours, with
    /// their squared planar distances, in grid order) gain or lose its
    /// weight, and an arriving grain's own sum is theirs, summed in the
    /// fresh sum's order (so it starts exact).
    pub(in crate::engine) fn update_running_weights(
        &mut self,
        i: usize,
        arrives: bool,
        around: &[(usize, f64)],
    ) {
        let Some(screening) = self.params.charging.screening else {
            return;
        };
        let Some(weights) = self.running_weights.as_mut() else {
            return;
        };
        let radius = self.grains[i].radius;
        let mut own = 0.0;
        for &(k, d2) in around {
            let rk = self.grains[k].radius;
            let term = screening.neighbor_weight(d2, rk, radius);
            weights.add(k, if arrives { term } else { -term });
            own += screening.neighbor_weight(d2, radius, rk);
        }
        if arrives {
            weights.set_fresh(i, own, around.len() as u32);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The recursive floating-point sum of `terms`, in their order (the
    /// fresh sum's arithmetic).
    fn fresh_sum(terms: &[f64]) -> f64 {
        terms.iter().fold(0.0, |s, &t| s + t)
    }

    proptest! {
        /// After any sequence of neighbours joining and leaving, the bound
        /// lies at or below the fresh sum of the neighbours that remain,
        /// in whatever order the grid visits them.
        #[test]
        fn lower_bound_never_exceeds_the_fresh_sum(
            start in proptest::collection::vec(1e-3f64..1.0, 0..300),
            changes in proptest::collection::vec((1e-3f64..1.0, any::<bool>()), 0..400),
            order_seed in any::<u64>(),
        ) {
            let mut present = start.clone();
            let mut weights = RunningWeights::new(1);
            weights.set_fresh(0, fresh_sum(&present), present.len() as u32);
            for (term, joins) in changes {
                if joins || present.is_empty() {
                    present.push(term);
                    weights.add(0, term);
                } else {
                    let k = (term * present.len() as f64) as usize % present.len();
                    let gone = present.swap_remove(k);
                    weights.add(0, -gone);
                }
            }
            // Another visiting order: a seeded shuffle.
            let mut state = order_seed | 1;
            for i in (1..present.len()).rev() {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                present.swap(i, (state % (i as u64 + 1)) as usize);
            }
            let fresh = fresh_sum(&present);
            let low = weights.lower_bound(0, present.len() as u32);
            prop_assert!(low <= fresh, "bound {low} above the fresh sum {fresh}");
            // And it is a useful bound: within 1e-3 of the sum (single
            // precision, after up to 700 terms and changes).
            prop_assert!(fresh - low <= 1e-3 * (1.0 + fresh));
        }
    }

    /// A bound rounds up, never down.
    #[test]
    fn a_bound_in_single_precision_rounds_up() {
        for x in [0.1, 1.0 / 3.0, 1e-30, 7.123456789] {
            assert!(f64::from(as_bound(x)) >= x, "{x}");
            assert!(f64::from(as_bound(x)) <= x * (1.0 + 2.0 * EPS32));
        }
    }
}
