//! Straight-line pair tests two at a time (lane = pair), for the list scan
//! of a hard-sphere gas.
//!
//! Owns nothing but the two-lane form of
//! [`time_of_impact_grain_grain_linear`]: each lane does the scalar
//! function's IEEE operations in its order (see [`crate::numerics::lanes`]), so each
//! lane's answer is the scalar answer to the bit. What differs is the
//! control flow: the branches of the scalar function become lane masks.

use super::pair::{PairImpact, PairStatus};
use crate::numerics::lanes::{F64x2, Mask2, Vec3x2};

#[cfg(doc)]
use super::pair::time_of_impact_grain_grain_linear;

/// The answers of [`time_of_impact_grain_grain_linear_x2`] for its two
/// pairs.
#[derive(Debug, Clone, Copy)]
pub struct PairImpactsX2 {
    /// The lanes whose pair touches, approaching, within the horizon
    /// ([`PairStatus::Impact`]); the others miss.
    pub impacts: Mask2,
    /// Each impact's time after now, s (meaningless in a missing lane).
    pub time: F64x2,
}

impl PairImpactsX2 {
    /// The answer of lane `k` (0 or 1), as the scalar function gives it.
    pub fn lane(&self, k: usize) -> PairImpact {
        if self.impacts.bits() >> k & 1 == 1 {
            PairImpact {
                status: PairStatus::Impact,
                time: self.time.to_array()[k],
            }
        } else {
            PairImpact {
                status: PairStatus::Miss,
                time: f64::INFINITY,
            }
        }
    }
}

/// [`time_of_impact_grain_grain_linear`] of two pairs at once (lane `k`:
/// separation `dr`, velocity difference `dv`, contact distance `sigma`),
/// both within `horizon`. Both lanes are computed to the end whatever they
/// hold: no branch, where the scalar function's first test (half of the
/// pairs recede) is a branch that the processor mispredicts about every
/// other time.
#[inline(always)]
pub fn time_of_impact_grain_grain_linear_x2(
    dr: Vec3x2,
    dv: Vec3x2,
    sigma: F64x2,
    horizon: f64,
) -> PairImpactsX2 {
    let zero = F64x2::splat(0.0);
    let b = dr.dot(&dv);
    // The scalar function returns a miss when `b >= 0`; a NaN goes on.
    let approaching = b.not_ge(zero);
    let vv = dv.norm_squared();
    let c = dr.norm_squared() - sigma * sigma;
    // Touching or overlapping by round-off and approaching: now.
    let touching = c.le(zero);
    let disc = b * b - vv * c;
    // `-b + sqrt(disc)` as `sqrt(disc) - b`: the same IEEE sum. Where
    // `disc < 0` the root is NaN and so is `t`, which then fails
    // `t <= horizon`: the scalar function's miss, with no test of its own.
    let t = c / (disc.sqrt() - b);
    let within = t.le(F64x2::splat(horizon));
    PairImpactsX2 {
        impacts: approaching & (touching | within),
        time: t.zero_where(touching),
    }
}

#[cfg(test)]
mod tests {
    use super::super::pair::time_of_impact_grain_grain_linear;
    use super::*;
    use nalgebra::Vector3;
    use rand::{RngExt, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// Both lanes against the scalar function, to the bit.
    fn check(pairs: [(Vector3<f64>, Vector3<f64>, f64); 2], horizon: f64) {
        let [(dr0, dv0, s0), (dr1, dv1, s1)] = pairs;
        let lanes = time_of_impact_grain_grain_linear_x2(
            Vec3x2::new(&dr0, &dr1),
            Vec3x2::new(&dv0, &dv1),
            F64x2::new(s0, s1),
            horizon,
        );
        for (k, (dr, dv, sigma)) in pairs.into_iter().enumerate() {
            let want = time_of_impact_grain_grain_linear(dr, dv, sigma, horizon);
            let got = lanes.lane(k);
            assert_eq!(got.status, want.status, "lane {k}: {dr:?} {dv:?} {sigma}");
            assert_eq!(
                got.time.to_bits(),
                want.time.to_bits(),
                "lane {k}: {dr:?} {dv:?} {sigma}"
            );
        }
    }

    fn random_vector(rng: &mut Xoshiro256PlusPlus, scale: f64) -> Vector3<f64> {
        Vector3::new(
            rng.random_range(-scale..scale),
            rng.random_range(-scale..scale),
            rng.random_range(-scale..scale),
        )
    }

    /// A pair of one kind: `kind` 0 random, 1 touching (|dr| = sigma up
    /// to round-off), 2 overlapping, 3 grazing (passing at about sigma),
    /// 4 receding, 5 at rest relative to each other, 6 head-on.
    fn random_pair(rng: &mut Xoshiro256PlusPlus, kind: u32) -> (Vector3<f64>, Vector3<f64>, f64) {
        let sigma = rng.random_range(0.5..2.0);
        let dv = random_vector(rng, 3.0);
        match kind {
            0 => (random_vector(rng, 3.0), dv, sigma),
            1 => (random_vector(rng, 1.0).normalize() * sigma, dv, sigma),
            2 => (
                random_vector(rng, 1.0).normalize() * (0.9 * sigma),
                dv,
                sigma,
            ),
            3 => {
                // Closest approach at `miss` from the centre, reached
                // after time 1: dr = p - dv with p perpendicular to dv.
                let side = random_vector(rng, 1.0).cross(&dv).normalize();
                let miss = sigma * (1.0 + rng.random_range(-1e-12..1e-12));
                (side * miss - dv, dv, sigma)
            }
            4 => {
                let dr = random_vector(rng, 3.0);
                (dr, dr * rng.random_range(0.0..1.0), sigma)
            }
            5 => (random_vector(rng, 3.0), Vector3::zeros(), sigma),
            _ => {
                let dr = random_vector(rng, 3.0);
                (dr, -dr * rng.random_range(0.1..2.0), sigma)
            }
        }
    }

    #[test]
    fn lanes_match_the_scalar_test_to_the_bit() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2000);
        for _ in 0..100_000 {
            let pairs = [0, 1].map(|_| {
                let kind = rng.random_range(0..7);
                random_pair(&mut rng, kind)
            });
            let horizon = [0.0, 0.5, 2.0, f64::INFINITY][rng.random_range(0..4)];
            check(pairs, horizon);
        }
    }

    #[test]
    fn lanes_match_the_scalar_test_in_edge_cases() {
        let x = Vector3::x();
        let zero = Vector3::zeros();
        let cases = [
            // Exactly touching and approaching: impact now.
            (x, -x, 1.0),
            // Exactly touching, receding; tangential (b = 0): misses.
            (x, x, 1.0),
            (x, Vector3::y(), 1.0),
            // Coincident centres, no motion.
            (zero, zero, 1.0),
            // Head-on from 3 apart at speed 2: t = 1 at sigma 1.
            (x * 3.0, -x * 2.0, 1.0),
            // Passing exactly at sigma (disc = 0) and just outside.
            (Vector3::new(4.0, 1.0, 0.0), -x, 1.0),
            (Vector3::new(4.0, 1.0 + 1e-15, 0.0), -x, 1.0),
            // A NaN separation: a miss in both.
            (Vector3::new(f64::NAN, 0.0, 0.0), -x, 1.0),
        ];
        for a in cases {
            for b in cases {
                for horizon in [0.0, 1.0, 1.0 - 1e-16, 10.0] {
                    check([a, b], horizon);
                }
            }
        }
    }
}
