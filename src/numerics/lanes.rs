//! Two `f64` lanes computed at once, for pair tests made two neighbours at
//! a time (lane = neighbour).
//!
//! Owns the lane arithmetic and nothing of the physics. Every operation is
//! the IEEE operation of its scalar twin, lane by lane: no fused
//! multiply-add, no reassociation. A formula written with these types, in
//! the order of its scalar version, therefore gives in each lane the
//! scalar number to the bit. On x86_64 the lanes are an SSE2 register
//! (part of the x86_64 baseline: no detection at run time); elsewhere they
//! are a pair of `f64` doing the same operations one after the other.
//!
//! The only `unsafe` is the call of the SSE2 intrinsics (module `sse2`):
//! they touch no memory, and every x86_64 CPU has them.

use nalgebra::Vector3;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Sub};

#[cfg(not(target_arch = "x86_64"))]
use portable as imp;
#[cfg(target_arch = "x86_64")]
use sse2 as imp;

/// The lanes in an SSE2 register.
#[cfg(target_arch = "x86_64")]
mod sse2 {
    use std::arch::x86_64::{
        __m128d, _mm_add_pd, _mm_and_pd, _mm_andnot_pd, _mm_cmple_pd, _mm_cmplt_pd, _mm_cmpnge_pd,
        _mm_cvtsd_f64, _mm_div_pd, _mm_movemask_pd, _mm_mul_pd, _mm_or_pd, _mm_set1_pd, _mm_set_pd,
        _mm_sqrt_pd, _mm_sub_pd, _mm_unpackhi_pd,
    };

    /// Two lanes.
    pub type Lanes = __m128d;
    /// A mask: all bits set in a lane where it holds.
    pub type Mask = __m128d;

    /// Calls an SSE2 intrinsic.
    macro_rules! sse2 {
        ($e:expr) => {
            // SAFETY: SSE2 is part of the x86_64 baseline, so every
            // x86_64 CPU has these instructions; the intrinsics called
            // here compute on registers and touch no memory.
            unsafe { $e }
        };
    }

    #[inline(always)]
    pub fn new(a: f64, b: f64) -> Lanes {
        sse2!(_mm_set_pd(b, a))
    }
    #[inline(always)]
    pub fn splat(x: f64) -> Lanes {
        sse2!(_mm_set1_pd(x))
    }
    #[inline(always)]
    pub fn to_array(a: Lanes) -> [f64; 2] {
        sse2!([_mm_cvtsd_f64(a), _mm_cvtsd_f64(_mm_unpackhi_pd(a, a))])
    }
    /// Lane-wise binary functions, each one intrinsic.
    macro_rules! binary {
        ($($name:ident: $intrinsic:ident, ($a:ty, $b:ty) -> $out:ty;)*) => {$(
            #[inline(always)]
            pub fn $name(a: $a, b: $b) -> $out {
                sse2!($intrinsic(a, b))
            }
        )*};
    }

    binary! {
        add: _mm_add_pd, (Lanes, Lanes) -> Lanes;
        sub: _mm_sub_pd, (Lanes, Lanes) -> Lanes;
        mul: _mm_mul_pd, (Lanes, Lanes) -> Lanes;
        div: _mm_div_pd, (Lanes, Lanes) -> Lanes;
        lt: _mm_cmplt_pd, (Lanes, Lanes) -> Mask;
        le: _mm_cmple_pd, (Lanes, Lanes) -> Mask;
        not_ge: _mm_cmpnge_pd, (Lanes, Lanes) -> Mask;
        and: _mm_and_pd, (Mask, Mask) -> Mask;
        or: _mm_or_pd, (Mask, Mask) -> Mask;
    }

    #[inline(always)]
    pub fn sqrt(a: Lanes) -> Lanes {
        sse2!(_mm_sqrt_pd(a))
    }
    #[inline(always)]
    pub fn zero_where(a: Lanes, m: Mask) -> Lanes {
        sse2!(_mm_andnot_pd(m, a))
    }
    #[inline(always)]
    pub fn bits(m: Mask) -> u32 {
        sse2!(_mm_movemask_pd(m) as u32)
    }
}

/// The lanes as two `f64`, one operation after the other (other targets;
/// on x86_64 only in the tests, against the SSE2 lanes).
#[cfg(any(test, not(target_arch = "x86_64")))]
#[cfg_attr(target_arch = "x86_64", allow(dead_code))]
mod portable {
    /// Two lanes.
    pub type Lanes = [f64; 2];
    /// A mask: true in a lane where it holds.
    pub type Mask = [bool; 2];

    pub fn new(a: f64, b: f64) -> Lanes {
        [a, b]
    }
    pub fn splat(x: f64) -> Lanes {
        [x, x]
    }
    pub fn to_array(a: Lanes) -> [f64; 2] {
        a
    }
    /// Lane-wise binary functions, each one scalar operator.
    macro_rules! binary {
        ($($name:ident: ($a:ty, $b:ty) -> $out:ty, |$x:ident, $y:ident| $e:expr;)*) => {$(
            pub fn $name(a: $a, b: $b) -> $out {
                let f = |$x, $y| $e;
                [f(a[0], b[0]), f(a[1], b[1])]
            }
        )*};
    }

    binary! {
        add: (Lanes, Lanes) -> Lanes, |x, y| x + y;
        sub: (Lanes, Lanes) -> Lanes, |x, y| x - y;
        mul: (Lanes, Lanes) -> Lanes, |x, y| x * y;
        div: (Lanes, Lanes) -> Lanes, |x, y| x / y;
        lt: (Lanes, Lanes) -> Mask, |x, y| x < y;
        le: (Lanes, Lanes) -> Mask, |x, y| x <= y;
        not_ge: (Lanes, Lanes) -> Mask, |x, y| x < y || f64::is_nan(x) || f64::is_nan(y);
        and: (Mask, Mask) -> Mask, |x, y| x & y;
        or: (Mask, Mask) -> Mask, |x, y| x | y;
    }

    pub fn sqrt(a: Lanes) -> Lanes {
        a.map(f64::sqrt)
    }
    pub fn zero_where(a: Lanes, m: Mask) -> Lanes {
        [0, 1].map(|k| if m[k] { 0.0 } else { a[k] })
    }
    pub fn bits(m: Mask) -> u32 {
        m[0] as u32 | (m[1] as u32) << 1
    }
}

/// Two `f64`, lane 0 and lane 1.
#[derive(Debug, Clone, Copy)]
pub struct F64x2(imp::Lanes);

/// The outcome of a comparison in each lane.
#[derive(Debug, Clone, Copy)]
pub struct Mask2(imp::Mask);

/// The lane-wise operator `$op` of two `F64x2`.
macro_rules! lane_op {
    ($trait:ident, $method:ident) => {
        impl $trait for F64x2 {
            type Output = F64x2;
            #[inline(always)]
            fn $method(self, rhs: F64x2) -> F64x2 {
                F64x2(imp::$method(self.0, rhs.0))
            }
        }
    };
}

/// Lane-wise comparisons of two `F64x2`, methods of the same names.
macro_rules! lane_cmp {
    ($($(#[$doc:meta])* $name:ident;)*) => {$(
        $(#[$doc])*
        #[inline(always)]
        pub fn $name(self, rhs: F64x2) -> Mask2 {
            Mask2(imp::$name(self.0, rhs.0))
        }
    )*};
}

lane_op!(Add, add);
lane_op!(Sub, sub);
lane_op!(Mul, mul);
lane_op!(Div, div);

impl F64x2 {
    /// Lane 0 `a`, lane 1 `b`.
    #[inline(always)]
    pub fn new(a: f64, b: f64) -> Self {
        F64x2(imp::new(a, b))
    }

    /// `x` in both lanes.
    #[inline(always)]
    pub fn splat(x: f64) -> Self {
        F64x2(imp::splat(x))
    }

    /// The two lanes.
    #[inline(always)]
    pub fn to_array(self) -> [f64; 2] {
        imp::to_array(self.0)
    }

    /// The square root of each lane (correctly rounded, as `f64::sqrt`).
    #[inline(always)]
    pub fn sqrt(self) -> Self {
        F64x2(imp::sqrt(self.0))
    }

    /// Each lane, or `+0.0` where `mask` holds.
    #[inline(always)]
    pub fn zero_where(self, mask: Mask2) -> Self {
        F64x2(imp::zero_where(self.0, mask.0))
    }

    lane_cmp! {
        /// `self < rhs` in each lane.
        lt;
        /// `self <= rhs` in each lane.
        le;
        /// `!(self >= rhs)` in each lane: true for a NaN too.
        not_ge;
    }
}

impl Mask2 {
    /// Bit `k` set when the mask holds in lane `k`.
    #[inline(always)]
    pub fn bits(self) -> u32 {
        imp::bits(self.0)
    }
}

impl BitAnd for Mask2 {
    type Output = Mask2;
    #[inline(always)]
    fn bitand(self, rhs: Mask2) -> Mask2 {
        Mask2(imp::and(self.0, rhs.0))
    }
}

impl BitOr for Mask2 {
    type Output = Mask2;
    #[inline(always)]
    fn bitor(self, rhs: Mask2) -> Mask2 {
        Mask2(imp::or(self.0, rhs.0))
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

    /// The SSE2 lanes against the portable ones, to the bit, on values
    /// of every kind (signed zeros, infinities, NaN, subnormals).
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn sse2_lanes_match_the_portable_lanes() {
        use rand::{RngExt, SeedableRng};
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
        let same = |x: [f64; 2], y: [f64; 2]| {
            (0..2).all(|k| x[k].to_bits() == y[k].to_bits() || x[k].is_nan() && y[k].is_nan())
        };
        // A lane function and its portable twin.
        type Twins<S, P> = (
            fn(sse2::Lanes, sse2::Lanes) -> S,
            fn(portable::Lanes, portable::Lanes) -> P,
        );
        for _ in 0..20_000 {
            let [a0, a1, b0, b1] = [0; 4].map(|_| pick(&mut rng));
            let (a, b) = (sse2::new(a0, a1), sse2::new(b0, b1));
            let (p, q) = (portable::new(a0, a1), portable::new(b0, b1));
            let ops: [Twins<sse2::Lanes, portable::Lanes>; 4] = [
                (sse2::add, portable::add),
                (sse2::sub, portable::sub),
                (sse2::mul, portable::mul),
                (sse2::div, portable::div),
            ];
            for (sse, port) in ops {
                let (x, y) = (sse2::to_array(sse(a, b)), portable::to_array(port(p, q)));
                assert!(same(x, y), "{a0} {a1} {b0} {b1}: {x:?} {y:?}");
            }
            let x = sse2::to_array(sse2::sqrt(a));
            assert!(same(x, portable::sqrt(p)), "sqrt {a0} {a1}");
            let cmps: [Twins<sse2::Mask, portable::Mask>; 3] = [
                (sse2::lt, portable::lt),
                (sse2::le, portable::le),
                (sse2::not_ge, portable::not_ge),
            ];
            for (sse, port) in cmps {
                let (m, n) = (sse(a, b), port(p, q));
                assert_eq!(sse2::bits(m), portable::bits(n), "{a0} {a1} {b0} {b1}");
                let (x, y) = (
                    sse2::to_array(sse2::zero_where(a, m)),
                    portable::zero_where(p, n),
                );
                assert!(same(x, y), "zero_where {a0} {a1}: {x:?} {y:?}");
                let (m2, n2) = (sse2::lt(b, a), portable::lt(q, p));
                assert_eq!(
                    sse2::bits(sse2::and(m, m2)),
                    portable::bits(portable::and(n, n2))
                );
                assert_eq!(
                    sse2::bits(sse2::or(m, m2)),
                    portable::bits(portable::or(n, n2))
                );
            }
        }
    }
}
