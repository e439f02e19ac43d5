//! `sin` and `cos` together, to within an ulp, for the bounded arguments
//! of trajectory evaluations.
//!
//! The trajectory of a flier needs `sin(w T)` and `cos(w T)` at every
//! evaluation, and event prediction is dominated by those evaluations. The
//! platform's libm computes them separately; here one argument reduction
//! serves both. The algorithm and constants are fdlibm's (Sun Microsystems,
//! 1993, freely distributable), as in musl: Cody-Waite reduction by `pi/2`
//! in up to three stages, then the minimax kernels on `[-pi/4, pi/4]`, each
//! accurate to below one ulp. Arguments beyond `2^20 pi/2` fall back to the
//! standard library.
//!
//! # Why not `libm` or the standard library
//!
//! Weighed against std's `f64::sin_cos` (the platform's libm: glibc, on
//! x86_64 Linux, rustc 1.95, valgrind 3.19, December 2026)
//! and the `libm` crate 0.2.16 (musl's fdlibm in Rust), with
//! `examples/numerics_crates.rs` (exact values from `astro-float` at 256
//! bits; instruction counts from `valgrind --tool=callgrind`, per call of
//! a non-inlined wrapper, 10^6 calls):
//!
//! | | [`sin_cos`] | std | `libm` |
//! | --- | --- | --- | --- |
//! | instructions, `x` in `[-pi/4, pi/4]` | 60 | 116 | 61 |
//! | instructions, `x` in `[0, 3 pi]` (field phases) | 98 | 144 | 111 |
//! | largest error, ulp | 0.73 | 0.51 | 0.73 |
//! | bits differ from [`sin_cos`], `[-pi/4, pi/4]` | | 6.1% | 1.2% |
//! | bits differ from [`sin_cos`], `[0, 3 pi]` | | 6.0% | 0.1% |
//!
//! ([`sin_cos_terms`] costs 29 instructions on `[-pi/4, pi/4]`, 101 on
//! `[0, 3 pi]`.) `libm` is the same algorithm, but below `pi/4` it
//! evaluates the kernels in fdlibm's form without the tail, which rounds
//! differently in 1.2% of the arguments (beyond `pi/4` the two agree to
//! the bit); std is nearly correctly rounded
//! and differs in 6%. Every trajectory evaluation and field phase goes
//! through these functions, and an event time carries their last bits
//! into the event CSV: replacing them by either crate changes the event
//! streams, which the engine keeps byte-identical across refactors.
//! Measured: with `libm::sincos` in place of [`sin_cos`], 9 of the 20
//! event CSVs of `scripts/event-streams.sh` differ (every
//! `aranson2000-fig5*` scene: in `aranson2000-fig5-first-model` first at line 9797,
//! a charge in its 16th digit); the audit scenes, the single grains and
//! the hard-sphere gases stay the same. And
//! neither crate has what the flight height needs besides `sin` and
//! `cos` ([`sin_cos_terms`]: `1 - cos x` and `x - sin x` without
//! cancellation from the same kernels, [`rough_sin_cos`], [`fraction`]).
//! So this module stays. Reproduce: `cargo run --release --example
//! numerics_crates -- sin-cos`, and `valgrind --tool=callgrind
//! target/release/examples/numerics_crates count-sin-cos 0` (or `1`).

// The constants are fdlibm's, digit for digit as published (more digits
// than a double holds, and pi/2 split in parts that look like pi/2).
#![allow(clippy::excessive_precision, clippy::approx_constant)]

const INV_PIO2: f64 = 6.366_197_723_675_813_824_33e-1;
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e0;
const PIO2_1T: f64 = 6.077_100_506_506_192_249_32e-11;
const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
const PIO2_2T: f64 = 2.022_266_248_795_950_631_54e-21;
const PIO2_3: f64 = 2.022_266_248_711_166_455_80e-21;
const PIO2_3T: f64 = 8.478_427_660_368_899_569_97e-32;
const TO_INT: f64 = 1.5 / f64::EPSILON;

const S1: f64 = -1.666_666_666_666_663_243_48e-1;
const S2: f64 = 8.333_333_333_322_489_461_24e-3;
const S3: f64 = -1.984_126_982_985_794_931_34e-4;
const S4: f64 = 2.755_731_370_707_006_767_89e-6;
const S5: f64 = -2.505_076_025_340_686_341_95e-8;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;

const C1: f64 = 4.166_666_666_666_660_190_37e-2;
const C2: f64 = -1.388_888_888_887_410_957_49e-3;
const C3: f64 = 2.480_158_728_947_672_941_78e-5;
const C4: f64 = -2.755_731_435_139_066_330_35e-7;
const C5: f64 = 2.087_572_321_298_174_827_90e-9;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// `sin(x + y)` for `|x + y| <= pi/4`, `y` the tail of the reduced argument.
#[inline(always)]
fn kernel_sin(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    x - ((z * (0.5 * y - v * r) - y) - v * S1)
}

/// `cos(x + y)` for `|x + y| <= pi/4`.
#[inline(always)]
fn kernel_cos(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let one_minus = 1.0 - hz;
    one_minus + (((1.0 - one_minus) - hz) + (z * r - x * y))
}

#[inline(always)]
fn biased_exponent(x: f64) -> i64 {
    ((x.to_bits() >> 52) & 0x7ff) as i64
}

/// `(sin x, cos x)`.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let ax = x.abs();
    if ax <= std::f64::consts::FRAC_PI_4 {
        return (kernel_sin(x, 0.0), kernel_cos(x, 0.0));
    }
    if ax.is_nan() || ax >= 1_647_099.0 {
        // Beyond 2^20 pi/2, or not finite.
        return x.sin_cos();
    }
    let n_f = (x * INV_PIO2 + TO_INT) - TO_INT;
    let n = n_f as i64;
    let mut r = x - n_f * PIO2_1;
    let mut w = n_f * PIO2_1T;
    let mut y0 = r - w;
    let ex = biased_exponent(x);
    if ex - biased_exponent(y0) > 16 {
        let t = r;
        w = n_f * PIO2_2;
        r = t - w;
        w = n_f * PIO2_2T - ((t - r) - w);
        y0 = r - w;
        if ex - biased_exponent(y0) > 49 {
            let t = r;
            w = n_f * PIO2_3;
            r = t - w;
            w = n_f * PIO2_3T - ((t - r) - w);
            y0 = r - w;
        }
    }
    let y1 = (r - y0) - w;
    let (s, c) = (kernel_sin(y0, y1), kernel_cos(y0, y1));
    match n & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// `(sin x, cos x)` to within about `1e-8`, for first guesses that are
/// never trusted as values (see `roots`). For `|x| <= pi/2` (the flights of
/// the letter's cell) the Taylor polynomials of `x` itself, up to `x^13`
/// and `x^14` (truncation below `7e-10`), without a reduction and in
/// Estrin's order (a short chain of dependent operations); beyond, a plain
/// reduction by `pi/2` and Taylor polynomials on `[-pi/4, pi/4]`
/// (truncation below `2e-9`).
#[inline]
pub fn rough_sin_cos(x: f64) -> (f64, f64) {
    if x.abs() <= std::f64::consts::FRAC_PI_2 {
        let z = x * x;
        let z2 = z * z;
        let z4 = z2 * z2;
        let s = x
            * ((1.0 - z * (1.0 / 6.0))
                + z2 * (1.0 / 120.0 - z * (1.0 / 5040.0))
                + z4 * ((1.0 / 362_880.0 - z * (1.0 / 39_916_800.0))
                    + z2 * (1.0 / 6_227_020_800.0)));
        let c = (1.0 - z * 0.5)
            + z2 * (1.0 / 24.0 - z * (1.0 / 720.0))
            + z4 * ((1.0 / 40_320.0 - z * (1.0 / 3_628_800.0))
                + z2 * (1.0 / 479_001_600.0 - z * (1.0 / 87_178_291_200.0)));
        return (s, c);
    }
    let n_f = (x * INV_PIO2 + TO_INT) - TO_INT;
    let r = x - n_f * std::f64::consts::FRAC_PI_2;
    let z = r * r;
    let s = r * (1.0 + z * (-1.0 / 6.0 + z * (1.0 / 120.0 + z * (-1.0 / 5040.0 + z / 362_880.0))));
    let c = 1.0
        + z * (-0.5
            + z * (1.0 / 24.0 + z * (-1.0 / 720.0 + z * (1.0 / 40_320.0 - z / 3_628_800.0))));
    match (n_f as i64) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// `x - floor(x)`, bit for bit, without a call: at the portable x86-64
/// baseline `floor` is a library call, and the field phase takes it at
/// every event. Truncation is exact below `2^52`, where it differs from
/// `floor` only for negative non-integers (by one).
#[inline]
pub fn fraction(x: f64) -> f64 {
    if x.abs() < 4_503_599_627_370_496.0 {
        let f = x - (x as i64 as f64);
        // (+ 0.0 turns the -0.0 of x = -0.0 into the 0.0 of x - floor(x).)
        if f < 0.0 {
            f + 1.0
        } else {
            f + 0.0
        }
    } else {
        // Integers, infinities and NaN.
        x - x.floor()
    }
}

/// `sin x`, `cos x` and the cancellation-free complements `1 - cos x` and
/// `x - sin x`, which the flight height needs at small `x`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SinCosTerms {
    /// `sin x`.
    pub sin: f64,
    /// `cos x`.
    pub cos: f64,
    /// `1 - cos x`.
    pub one_minus_cos: f64,
    /// `x - sin x`.
    pub x_minus_sin: f64,
}

/// [`SinCosTerms`] of `x`, every term to within a few ulps of the larger of
/// itself and 1 (the absolute accuracy the flight height needs); the
/// complements also to 1e-14 of themselves for `|x| < 0.3`.
///
/// For `|x| <= pi/4` one polynomial evaluation gives all four: the kernels
/// are `sin x = x - (x - sin x)` and `cos x = 1 - (1 - cos x)` with the
/// complements formed first, so they carry no cancellation (`sin` and `cos`
/// are bit for bit those of [`sin_cos`]). For `|x| <= pi/2` the terms of
/// `x / 2` are doubled, still without reduction or cancellation:
/// `sin x = 2 s c`, `1 - cos x = 2 s^2`, `x - sin x = 2 ((x/2 - s) + s (1 - c))`.
/// Beyond, [`sin_cos`] reduces the argument and the complements (at least
/// 0.36) are plain differences.
///
/// Always inline: a search's sample waits for these terms, which a call
/// would return through memory.
#[inline(always)]
pub fn sin_cos_terms(x: f64) -> SinCosTerms {
    let ax = x.abs();
    if ax <= std::f64::consts::FRAC_PI_4 {
        return kernel_terms(x);
    }
    if ax <= std::f64::consts::FRAC_PI_2 {
        let half = kernel_terms(0.5 * x);
        let one_minus_cos = 2.0 * half.sin * half.sin;
        return SinCosTerms {
            sin: 2.0 * half.sin * half.cos,
            cos: 1.0 - one_minus_cos,
            one_minus_cos,
            x_minus_sin: 2.0 * (half.x_minus_sin + half.sin * half.one_minus_cos),
        };
    }
    let (sin, cos) = sin_cos(x);
    SinCosTerms {
        sin,
        cos,
        one_minus_cos: 1.0 - cos,
        x_minus_sin: x - sin,
    }
}

/// [`SinCosTerms`] for `|x| <= pi/4` from the fdlibm kernels with a zero tail.
#[inline(always)]
fn kernel_terms(x: f64) -> SinCosTerms {
    let z = x * x;
    let w = z * z;
    // kernel_sin: sin = x - ums.
    let rs = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    let x_minus_sin = -(z * (v * rs) + v * S1);
    // kernel_cos: 1 - cos = hz - z rc.
    let rc = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let one_minus = 1.0 - hz;
    SinCosTerms {
        sin: x - x_minus_sin,
        cos: one_minus + (((1.0 - one_minus) - hz) + z * rc),
        one_minus_cos: hz - z * rc,
        x_minus_sin,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// Distance in ulps between two doubles of the same sign.
    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        let scale = a.abs().max(b.abs());
        (a - b).abs() / (scale * f64::EPSILON)
    }

    #[test]
    fn rough_sin_cos_is_within_its_bound() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(6);
        for k in 0..100_000 {
            // Half of them in [-pi/2, pi/2], where no reduction is made.
            let x: f64 = if k % 2 == 0 {
                rng.random_range(-20.0..20.0)
            } else {
                rng.random_range(-1.6..1.6)
            };
            let (s, c) = rough_sin_cos(x);
            assert!((s - x.sin()).abs() < 1e-8, "sin {x}: {s}");
            assert!((c - x.cos()).abs() < 1e-8, "cos {x}: {c}");
        }
    }

    #[test]
    fn matches_the_platform_to_an_ulp() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        let mut worst: f64 = 0.0;
        for k in 0..400_000 {
            let x: f64 = match k % 4 {
                0 => rng.random_range(-1.0..1.0),
                1 => rng.random_range(-100.0..100.0),
                2 => rng.random_range(-1.0e6..1.0e6),
                // Near multiples of pi/2, where reduction cancels.
                _ => {
                    (rng.random_range(-1000i64..1000) as f64) * std::f64::consts::FRAC_PI_2
                        + rng.random_range(-1e-9..1e-9)
                }
            };
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            // Compare against the larger of |value| and 1e-300 scaled: near
            // zeros the absolute error is what counts.
            for (got, want) in [(s, s0), (c, c0)] {
                let err = if want.abs() > 1e-3 {
                    ulps(got, want)
                } else {
                    (got - want).abs() / f64::EPSILON
                };
                worst = worst.max(err);
            }
        }
        assert!(worst <= 2.0, "worst difference {worst} ulp");
    }

    #[test]
    fn terms_match_sin_cos_and_accurate_complements() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(6);
        for k in 0..200_000 {
            let x: f64 = match k % 3 {
                0 => rng.random_range(-2.0..2.0),
                1 => rng.random_range(-1e-4..1e-4),
                _ => rng.random_range(-20.0..20.0),
            };
            let t = sin_cos_terms(x);
            let (s0, c0) = sin_cos(x);
            if x.abs() <= std::f64::consts::FRAC_PI_4 {
                assert_eq!((t.sin, t.cos), (s0, c0), "x = {x}");
            } else {
                let tol = 4.0 * f64::EPSILON;
                assert!(
                    (t.sin - s0).abs() <= tol && (t.cos - c0).abs() <= tol,
                    "x = {x}"
                );
            }
            // References: the Taylor series of the complements where they
            // converge fast, the plain differences (accurate there) beyond.
            let (omc, xms) = if x.abs() < 0.3 {
                let mut omc = 0.0;
                let mut xms = 0.0;
                // 1 - cos = x^2/2! - x^4/4! + ...; x - sin = x^3/3! - x^5/5! + ...
                let (mut even, mut odd) = (x * x / 2.0, x * x * x / 6.0);
                for n in 1..12 {
                    omc += even;
                    xms += odd;
                    let m = 2.0 * n as f64;
                    even *= -x * x / ((m + 1.0) * (m + 2.0));
                    odd *= -x * x / ((m + 2.0) * (m + 3.0));
                }
                (omc, xms)
            } else {
                (1.0 - x.cos(), x - x.sin())
            };
            if x.abs() < 0.3 {
                if x != 0.0 {
                    assert!(ulps(t.one_minus_cos, omc) <= 4.0, "1 - cos({x})");
                    // fdlibm's S1 is -1/6 to 2e-15 only (a minimax fit).
                    assert!(ulps(t.x_minus_sin, xms) <= 32.0, "{x} - sin({x})");
                }
            } else {
                // The references are the inaccurate ones here: absolute.
                let tol = 4.0 * f64::EPSILON * x.abs().max(1.0);
                assert!((t.one_minus_cos - omc).abs() <= tol, "1 - cos({x})");
                assert!((t.x_minus_sin - xms).abs() <= tol, "{x} - sin({x})");
            }
        }
        assert_eq!(sin_cos_terms(0.0).one_minus_cos, 0.0);
    }

    #[test]
    fn fraction_is_x_minus_floor() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        // Small and huge fractional values, and integers (where truncation
        // and floor agree), of both signs; then the edges.
        let small: Vec<f64> = (0..50_000).map(|_| rng.random_range(-10.0..10.0)).collect();
        let huge: Vec<f64> = (0..50_000).map(|_| rng.random_range(-1e15..1e15)).collect();
        let integers = (-1000..1000).map(f64::from);
        let edges = [0.0, -0.0, 4.5e15, -4.5e15, 1e300, f64::INFINITY];
        for x in small.into_iter().chain(huge).chain(integers).chain(edges) {
            assert_eq!(fraction(x).to_bits(), (x - x.floor()).to_bits(), "x = {x}");
        }
        assert!(fraction(f64::NAN).is_nan());
    }

    #[test]
    fn special_values() {
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
        let (s, c) = sin_cos(1e300);
        assert_eq!((s, c), 1e300f64.sin_cos());
    }
}
