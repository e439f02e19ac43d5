//! Two `f64` lanes computed at once, for pair tests made two neighbours at
//! a time (lane = neighbour).
//!
//! Owns the lane arithmetic and nothing of the physics. Every operation is
//! the IEEE operation of its scalar twin, lane by lane: no fused
//! multiply-add, no reassociation. A formula written with these types, in
//! the order of its scalar version, therefore gives in each lane the
//! scalar number to the bit. The lanes are the `wide` crate's `f64x2`: an
//! SSE2 register on x86_64 (part of the x86_64 baseline: no detection at
//! run time), NEON on aarch64, a pair of `f64` elsewhere. This module
//! names the few operations the pair tests use, so that no other one (a
//! fused multiply-add, a fast reciprocal) can slip into them.
//!
//! # Why `wide`
//!
//! `wide` 1.7 (already a dependency of nalgebra's `simba`) was weighed
//! against the same lanes written with the SSE2 intrinsics of
//! `std::arch` (this module at commit 8c55591). Callgrind (`valgrind
//! --tool=callgrind`; x86_64, rustc 1.95, December 2026):
//!
//! - The straight-line pair test
//!   ([`crate::engine::predict::time_of_impact_grain_grain_linear_x2`]) in a
//!   function of its own, 10^6 calls on random pairs (one component in
//!   twenty a signed zero, an infinity, a NaN, a subnormal or 1e300):
//!   the masks and times of all calls are the same to the bit; 54
//!   instructions per call with `wide`, 55 with the intrinsics.
//! - The engine, `edgran run tests/scenes/stream_bidisperse.toml
//!   --duration 0.005 --events e.csv` (73 966 events): the same events
//!   to the byte; 1.3555e9 instructions against 1.3457e9 (+0.7%). The
//!   list scan (`StraightScan::run`) takes 678 instructions per call
//!   against 670: its lane arithmetic 8% fewer, the neighbour-list
//!   lookups around it, compiled differently, more.
//!
//! The event streams of `scripts/event-streams.sh` are byte-identical
//! (`cmp`) with either. So the lanes are `wide`'s: no `unsafe` here, NEON
//! on aarch64, for under 1% more instructions per event in a hard-sphere
//! gas. The tests below hold each operation to its scalar twin.

use nalgebra::Vector3;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Sub};
use wide::f64x2;

/// Two `f64`, lane 0 and lane 1.
#[derive(Debug, Clone, Copy)]
pub struct F64x2(f64x2);

/// The outcome of a comparison in each lane: all bits set in a lane
/// where it holds.
#[derive(Debug, Clone, Copy)]
pub struct Mask2(f64x2);

/// The lane-wise operator `$op` of two `F64x2`.
macro_rules! lane_op {
    ($trait:ident, $method:ident) => {
        impl $trait for F64x2 {
            type Output = F64x2;
            #[inline(always)]
            fn $method(self, rhs: F64x2) -> F64x2 {
                F64x2(self.0.$method(rhs.0))
            }
        }
    };
}

lane_op!(Add, add);
lane_op!(Sub, sub);
lane_op!(Mul, mul);
lane_op!(Div, div);

impl F64x2 {
    /// Lane 0 `a`, lane 1 `b`.
    #[inline(always)]
    pub fn new(a: f64, b: f64) -> Self {
        F64x2(f64x2::new([a, b]))
    }

    /// `x` in both lanes.
    #[inline(always)]
    pub fn splat(x: f64) -> Self {
        F64x2(f64x2::splat(x))
    }

    /// The two lanes.
    #[inline(always)]
    pub fn to_array(self) -> [f64; 2] {
        self.0.to_array()
    }

    /// The square root of each lane (correctly rounded, as `f64::sqrt`).
    #[inline(always)]
    pub fn sqrt(self) -> Self {
        F64x2(self.0.sqrt())
    }

    /// Each lane, or `+0.0` where `mask` holds.
    #[inline(always)]
    pub fn zero_where(self, mask: Mask2) -> Self {
        F64x2(!mask.0 & self.0)
    }

    /// `self < rhs` in each lane.
    #[inline(always)]
    pub fn lt(self, rhs: F64x2) -> Mask2 {
        Mask2(self.0.simd_lt(rhs.0))
    }

    /// `self <= rhs` in each lane.
    #[inline(always)]
    pub fn le(self, rhs: F64x2) -> Mask2 {
        Mask2(self.0.simd_le(rhs.0))
    }

    /// `!(self >= rhs)` in each lane: true for a NaN too.
    #[inline(always)]
    pub fn not_ge(self, rhs: F64x2) -> Mask2 {
        Mask2(!self.0.simd_ge(rhs.0))
    }
}

impl Mask2 {
    /// Bit `k` set when the mask holds in lane `k`.
    #[inline(always)]
    pub fn bits(self) -> u32 {
        self.0.to_bitmask()
    }
}

impl BitAnd for Mask2 {
    type Output = Mask2;
    #[inline(always)]
    fn bitand(self, rhs: Mask2) -> Mask2 {
        Mask2(self.0 & rhs.0)
    }
}

impl BitOr for Mask2 {
    type Output = Mask2;
    #[inline(always)]
    fn bitor(self, rhs: Mask2) -> Mask2 {
        Mask2(self.0 | rhs.0)
    }
}

/// Two 3-vectors, lane 0 and lane 1 of each component.
#[derive(Debug, Clone, Copy)]
pub struct Vec3x2 {
    /// The x components.
    pub x: F64x2,
    /// The y components.
    pub y: F64x2,
    /// The z components.
    pub z: F64x2,
}

impl Vec3x2 {
    /// Lane 0 `a`, lane 1 `b`.
    #[inline(always)]
    pub fn new(a: &Vector3<f64>, b: &Vector3<f64>) -> Self {
        Vec3x2 {
            x: F64x2::new(a.x, b.x),
            y: F64x2::new(a.y, b.y),
            z: F64x2::new(a.z, b.z),
        }
    }

    /// `v` in both lanes.
    #[inline(always)]
    pub fn splat(v: &Vector3<f64>) -> Self {
        Vec3x2 {
            x: F64x2::splat(v.x),
            y: F64x2::splat(v.y),
            z: F64x2::splat(v.z),
        }
    }

    /// The dot product in each lane, summed as nalgebra's
    /// `Vector3::dot`: `(x x' + y y') + z z'`.
    #[inline(always)]
    pub fn dot(&self, rhs: &Vec3x2) -> F64x2 {
        self.x * rhs.x + self.y * rhs.y + self.z * rhs.z
    }

    /// The squared norm in each lane, as nalgebra's
    /// `Vector3::norm_squared` (its leading `0 +` changes no sum of
    /// squares).
    #[inline(always)]
    pub fn norm_squared(&self) -> F64x2 {
        self.dot(self)
    }
}

impl Add for Vec3x2 {
    type Output = Vec3x2;
    #[inline(always)]
    fn add(self, rhs: Vec3x2) -> Vec3x2 {
        Vec3x2 {
            x: self.x + rhs.x,
            y: self.y + rhs.y,
            z: self.z + rhs.z,
        }
    }
}

impl Sub for Vec3x2 {
    type Output = Vec3x2;
    #[inline(always)]
    fn sub(self, rhs: Vec3x2) -> Vec3x2 {
        Vec3x2 {
            x: self.x - rhs.x,
            y: self.y - rhs.y,
            z: self.z - rhs.z,
        }
    }
}

impl Mul<F64x2> for Vec3x2 {
    type Output = Vec3x2;
    /// Each component times the scalar of its lane.
    #[inline(always)]
    fn mul(self, s: F64x2) -> Vec3x2 {
        Vec3x2 {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn lanes_follow_the_scalar_operations() {
        let (a, b) = (F64x2::new(1.5, -2.0), F64x2::new(0.25, 3.0));
        assert_eq!((a + b).to_array(), [1.75, 1.0]);
        assert_eq!((a - b).to_array(), [1.25, -5.0]);
        assert_eq!((a * b).to_array(), [0.375, -6.0]);
        assert_eq!((a / b).to_array(), [6.0, -2.0 / 3.0]);
        assert_eq!(F64x2::new(2.0, 9.0).sqrt().to_array(), [2f64.sqrt(), 3.0]);
        assert_eq!(a.lt(b).bits(), 0b10);
        assert_eq!(a.le(F64x2::new(1.5, -3.0)).bits(), 0b01);
        let nan = F64x2::new(f64::NAN, 1.0);
        assert_eq!(nan.not_ge(F64x2::splat(0.0)).bits(), 0b01);
        assert_eq!((a.lt(b) | nan.not_ge(b)).bits(), 0b11);
        assert_eq!((a.lt(b) & nan.not_ge(b)).bits(), 0b10);
        assert_eq!((a.lt(b) & nan.not_ge(F64x2::splat(0.0))).bits(), 0b00);
        assert_eq!(a.zero_where(a.lt(b)).to_array(), [1.5, 0.0]);
        assert!(a.zero_where(a.lt(b)).to_array()[1].is_sign_positive());
    }

    /// Each lane against its scalar operation, to the bit, on values of
    /// every kind (signed zeros, infinities, NaN, subnormals).
    #[test]
    fn lanes_match_their_scalar_twins_to_the_bit() {
        let special = [
            0.0,
            -0.0,
            1.0,
            -2.5,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            f64::MIN_POSITIVE / 3.0,
            1e300,
        ];
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        let pick = |rng: &mut rand_xoshiro::Xoshiro256PlusPlus| {
            if rng.random_range(0..3) == 0 {
                special[rng.random_range(0..special.len())]
            } else {
                rng.random_range(-10.0..10.0)
            }
        };
        let same = |x: f64, y: f64| x.to_bits() == y.to_bits() || x.is_nan() && y.is_nan();
        // The bits of a scalar predicate in lanes 0 and 1.
        let bits = |p: [bool; 2]| p[0] as u32 | (p[1] as u32) << 1;
        type Op = fn(f64, f64) -> f64;
        type Cmp = fn(f64, f64) -> bool;
        for _ in 0..20_000 {
            let (x, y) = (
                [pick(&mut rng), pick(&mut rng)],
                [pick(&mut rng), pick(&mut rng)],
            );
            let (a, b) = (F64x2::new(x[0], x[1]), F64x2::new(y[0], y[1]));
            let ops: [(F64x2, Op); 5] = [
                (a + b, |p, q| p + q),
                (a - b, |p, q| p - q),
                (a * b, |p, q| p * q),
                (a / b, |p, q| p / q),
                (a.sqrt(), |p, _| p.sqrt()),
            ];
            for (k, (lanes, scalar)) in ops.into_iter().enumerate() {
                let got = lanes.to_array();
                for l in 0..2 {
                    let want = scalar(x[l], y[l]);
                    assert!(same(got[l], want), "op {k}, {x:?} {y:?}: {got:?}");
                }
            }
            let cmps: [(Mask2, Cmp); 3] = [
                (a.lt(b), |p, q| p < q),
                (a.le(b), |p, q| p <= q),
                (a.not_ge(b), |p, q| p < q || p.is_nan() || q.is_nan()),
            ];
            let reverse = bits([y[0] < x[0], y[1] < x[1]]);
            for (k, (mask, scalar)) in cmps.into_iter().enumerate() {
                let want = bits([scalar(x[0], y[0]), scalar(x[1], y[1])]);
                assert_eq!(mask.bits(), want, "comparison {k}, {x:?} {y:?}");
                let zeroed = a.zero_where(mask).to_array();
                for l in 0..2 {
                    let keep = if want >> l & 1 == 1 { 0.0 } else { x[l] };
                    assert!(same(zeroed[l], keep), "zero_where {k}, {x:?} {y:?}");
                }
                assert_eq!((mask & b.lt(a)).bits(), want & reverse);
                assert_eq!((mask | b.lt(a)).bits(), want | reverse);
            }
        }
    }
}
