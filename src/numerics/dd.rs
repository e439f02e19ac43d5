//! Double-double arithmetic: a number is the unevaluated sum `hi + lo` of
//! two `f64` with `|lo| <= ulp(hi) / 2`, about 32 significant digits
//! (Dekker 1971; Hida, Li and Bailey, "Library for double-double and
//! quad-double arithmetic", 2000).
//!
//! Owns the few operations the high-precision reference needs: `+ - * /`,
//! `sqrt`, `floor`, `sin_cos`, `asin`. It is used only by
//! [`crate::reference`]; the engine never touches it.
//!
//! # Why not the `twofloat` crate
//!
//! `twofloat` 0.8.4 (double-double too) was weighed against this module,
//! both measured against `astro-float` at 256 bits (correctly rounded) on
//! 5000 random double-double arguments (`a` in `[-10, 10]`, `b` in
//! `[0.5, 10]`, `x` in `[-0.999, 0.999]`), largest relative error
//! (absolute for `sin_cos`):
//!
//! | operation | this module | `twofloat` |
//! | --- | --- | --- |
//! | `a + b` | 2.2e-32 | 2.2e-32 |
//! | `a * b` | 4.1e-32 | 3.6e-32 |
//! | `a / b` | 2.6e-32 | 1.1e-16 |
//! | `sqrt b` | 1.6e-32 | 6.4e-32 |
//! | `sin_cos a` | 3.6e-32 | 1.6e-21 |
//! | `asin x` | 9.6e-32 | 2.4e-14 |
//!
//! `twofloat`'s division of two double-doubles forms the residual
//! `1 - b_hi t` of the reciprocal `t = 1 / b_hi` without a fused
//! multiply-add, which loses it, so the quotient keeps only `f64`
//! precision (`3 (1/3) - 1` comes out -5.6e-17, here -3.1e-33); its
//! polynomials for `sin`, `cos` and `asin` stop short of double-double
//! precision. The reference needs about 30 digits in all of them (its
//! hits are bisected to 1e-30), so this module stays. What it costs
//! (callgrind, instructions per call; x86_64, rustc 1.95, December
//! 2026): `sin_cos` 6 700 (`twofloat` 2 100), division 180 (126),
//! product 30 (54). Reproduce: `cargo run
//! --release --example numerics_crates -- dd`, and `valgrind
//! --tool=callgrind target/release/examples/numerics_crates count-dd`.
//!
//! The module's claims are checked independently of it, at 320 bits with
//! the `astro-float` crate, in `tests/reference_precision.rs`: the
//! lift-off field and the field agree with the model evaluated there to
//! 1e-30 relative, and chains of lift-offs and plate hits to twice the
//! bisection width, 2e-30 of `max(t, 1 s)` (differences seen: up to
//! 9e-31 s in the letter's cell, 2e-35 s for lift-offs).

use std::cmp::Ordering;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A double-double number `hi + lo`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dd {
    /// Leading part (the nearest `f64`).
    pub hi: f64,
    /// Trailing part.
    pub lo: f64,
}

/// `a + b = s + e` exactly (Knuth's two-sum).
#[inline]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// `a + b = s + e` exactly when `|a| >= |b|`.
#[inline]
fn quick_two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    (s, b - (s - a))
}

/// `a b = p + e` exactly (fused multiply-add).
#[inline]
fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

impl Dd {
    /// Zero.
    pub const ZERO: Dd = Dd { hi: 0.0, lo: 0.0 };
    /// One.
    pub const ONE: Dd = Dd { hi: 1.0, lo: 0.0 };
    /// `pi` to double-double precision.
    pub const PI: Dd = Dd {
        hi: std::f64::consts::PI,
        lo: 1.224_646_799_147_353_2e-16,
    };
    /// `2 pi`.
    pub const TAU: Dd = Dd {
        hi: std::f64::consts::TAU,
        lo: 2.449_293_598_294_706_4e-16,
    };
    /// `pi / 2`.
    pub const FRAC_PI_2: Dd = Dd {
        hi: std::f64::consts::FRAC_PI_2,
        lo: 6.123_233_995_736_766e-17,
    };

    /// The exact value of an `f64`.
    #[inline]
    pub const fn from_f64(x: f64) -> Dd {
        Dd { hi: x, lo: 0.0 }
    }

    /// The nearest `f64`.
    #[inline]
    pub fn to_f64(self) -> f64 {
        self.hi + self.lo
    }

    /// `|x|`.
    #[inline]
    pub fn abs(self) -> Dd {
        if self.hi < 0.0 {
            -self
        } else {
            self
        }
    }

    /// True for `x < 0`.
    #[inline]
    pub fn is_negative(self) -> bool {
        self.hi < 0.0 || (self.hi == 0.0 && self.lo < 0.0)
    }

    /// `x^2`.
    #[inline]
    pub fn square(self) -> Dd {
        self * self
    }

    /// The largest integer not above `x`.
    pub fn floor(self) -> Dd {
        let hi = self.hi.floor();
        if hi == self.hi {
            // `hi` is an integer: the fraction sits in `lo`.
            let (s, e) = quick_two_sum(hi, self.lo.floor());
            Dd { hi: s, lo: e }
        } else {
            Dd { hi, lo: 0.0 }
        }
    }

    /// `sqrt(x)` for `x >= 0` (one Newton step on the `f64` root).
    pub fn sqrt(self) -> Dd {
        if self.hi <= 0.0 {
            return Dd::ZERO;
        }
        let y = Dd::from_f64(self.hi.sqrt());
        y + (self - y.square()) / (y * 2.0)
    }

    /// `sin x` and `cos x`: reduction by `pi / 2` in double-double, then
    /// Taylor series on `|r| <= pi / 4` to below `1e-33`.
    pub fn sin_cos(self) -> (Dd, Dd) {
        let k = (self / Dd::FRAC_PI_2).to_f64().round();
        let r = self - Dd::FRAC_PI_2 * k;
        let r2 = r.square();
        // sin r = r - r^3/3! + ..., cos r = 1 - r^2/2! + ...
        let (mut s, mut c) = (r, Dd::ONE);
        let (mut ts, mut tc) = (r, Dd::ONE);
        let mut n = 1.0;
        loop {
            tc = -(tc * r2) / (n * (n + 1.0));
            ts = -(ts * r2) / ((n + 1.0) * (n + 2.0));
            c = c + tc;
            s = s + ts;
            n += 2.0;
            if tc.hi.abs() < 1e-34 && ts.hi.abs() < 1e-34 {
                break;
            }
        }
        match (k as i64).rem_euclid(4) {
            0 => (s, c),
            1 => (c, -s),
            2 => (-s, -c),
            _ => (-c, s),
        }
    }

    /// `asin x` for `|x| <= 1` (two Newton steps on the `f64` arcsine).
    pub fn asin(self) -> Dd {
        let mut y = Dd::from_f64(self.to_f64().asin());
        for _ in 0..2 {
            let (s, c) = y.sin_cos();
            if c.hi == 0.0 {
                break;
            }
            y = y - (s - self) / c;
        }
        y
    }
}

impl From<f64> for Dd {
    fn from(x: f64) -> Dd {
        Dd::from_f64(x)
    }
}

impl PartialOrd for Dd {
    fn partial_cmp(&self, other: &Dd) -> Option<Ordering> {
        match self.hi.partial_cmp(&other.hi)? {
            Ordering::Equal => self.lo.partial_cmp(&other.lo),
            o => Some(o),
        }
    }
}

impl Neg for Dd {
    type Output = Dd;
    #[inline]
    fn neg(self) -> Dd {
        Dd {
            hi: -self.hi,
            lo: -self.lo,
        }
    }
}

impl Add for Dd {
    type Output = Dd;
    #[inline]
    fn add(self, b: Dd) -> Dd {
        let (s, e) = two_sum(self.hi, b.hi);
        let (t, f) = two_sum(self.lo, b.lo);
        let (s, e) = quick_two_sum(s, e + t);
        let (hi, lo) = quick_two_sum(s, e + f);
        Dd { hi, lo }
    }
}

impl Sub for Dd {
    type Output = Dd;
    #[inline]
    fn sub(self, b: Dd) -> Dd {
        self + (-b)
    }
}

impl Mul for Dd {
    type Output = Dd;
    #[inline]
    fn mul(self, b: Dd) -> Dd {
        let (p, e) = two_prod(self.hi, b.hi);
        let e = e + (self.hi * b.lo + self.lo * b.hi);
        let (hi, lo) = quick_two_sum(p, e);
        Dd { hi, lo }
    }
}

impl Div for Dd {
    type Output = Dd;
    fn div(self, b: Dd) -> Dd {
        let q1 = self.hi / b.hi;
        let r = self - b * q1;
        let q2 = r.hi / b.hi;
        let r = r - b * q2;
        let q3 = r.hi / b.hi;
        let (q1, q2) = quick_two_sum(q1, q2);
        Dd { hi: q1, lo: q2 } + Dd::from_f64(q3)
    }
}

impl Add<f64> for Dd {
    type Output = Dd;
    #[inline]
    fn add(self, b: f64) -> Dd {
        self + Dd::from_f64(b)
    }
}

impl Sub<f64> for Dd {
    type Output = Dd;
    #[inline]
    fn sub(self, b: f64) -> Dd {
        self - Dd::from_f64(b)
    }
}

impl Mul<f64> for Dd {
    type Output = Dd;
    #[inline]
    fn mul(self, b: f64) -> Dd {
        self * Dd::from_f64(b)
    }
}

impl Div<f64> for Dd {
    type Output = Dd;
    #[inline]
    fn div(self, b: f64) -> Dd {
        self / Dd::from_f64(b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_and_quotients_keep_32_digits() {
        // 1/3 * 3 = 1 to double-double precision; (1 + 2^-60)^2 keeps 2^-59.
        let third = Dd::ONE / 3.0;
        assert!((third * 3.0 - Dd::ONE).abs().hi < 1e-32);
        let x = Dd::ONE + Dd::from_f64(2f64.powi(-60));
        let sq = x.square() - Dd::ONE;
        assert!((sq.hi / 2f64.powi(-59) - 1.0).abs() < 1e-15);
        let r = Dd::from_f64(2.0).sqrt();
        assert!((r.square() - 2.0).abs().hi < 1e-31);
    }

    #[test]
    fn sin_cos_satisfy_identities_far_below_f64_round_off() {
        for &x in &[0.3, 1.0, 2.5, -4.0, 100.0, 12345.678] {
            let (s, c) = Dd::from_f64(x).sin_cos();
            assert!((s.square() + c.square() - Dd::ONE).abs().hi < 1e-30, "{x}");
            assert!((s.to_f64() - x.sin()).abs() < 1e-15 * x.abs().max(1.0));
        }
        // sin(pi/6) = 1/2, cos(pi/3) = 1/2 exactly.
        let (s, _) = (Dd::PI / 6.0).sin_cos();
        assert!((s - 0.5).abs().hi < 1e-31);
        let (_, c) = (Dd::PI / 3.0).sin_cos();
        assert!((c - 0.5).abs().hi < 1e-31);
        let a = Dd::from_f64(0.5).asin();
        assert!((a - Dd::PI / 6.0).abs().hi < 1e-31);
    }

    #[test]
    fn floor_handles_the_fraction_in_the_low_part() {
        let x = Dd::from_f64(3.0) - Dd::from_f64(1e-20);
        assert_eq!(x.floor().to_f64(), 2.0);
        assert_eq!(Dd::from_f64(3.5).floor().to_f64(), 3.0);
    }
}
