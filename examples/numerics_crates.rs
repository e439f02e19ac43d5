//! The hand-written numerics weighed against the crates that do the same
//! (the measurements quoted in the docs of `fastmath`, `reference::dd` and
//! `calendar`). Exact values come from `astro-float` at 256 bits.
//!
//! ```text
//! cargo run --release --example numerics_crates -- sin-cos     # bits and ulps
//! cargo run --release --example numerics_crates -- dd          # errors of dd.rs and twofloat
//! valgrind --tool=callgrind target/release/examples/numerics_crates count-sin-cos 0
//! valgrind --tool=callgrind target/release/examples/numerics_crates count-dd
//! valgrind --tool=callgrind target/release/examples/numerics_crates calendar tournament 4000 200000
//! callgrind_annotate --inclusive=yes callgrind.out.PID | grep call_
//! ```
//!
//! Under callgrind each contender runs in a function of its own (`call_*`,
//! never inlined), so its inclusive count divided by its calls (shown by
//! `callgrind_annotate --tree=caller`) is its cost per call.
//! `count-sin-cos K` calls each `sin_cos` on 10^6 arguments of range `K`
//! (0: `[-pi/4, pi/4]`, 1: `[0, 3 pi]`, the field phase); `calendar KIND N
//! POPS` runs the hold model of `benches/calendars.rs` (pop the front, give
//! it and 2.5 random grains new times), and `Calendar::schedule`'s
//! inclusive count over its calls from `call_pop` is the cost of an update.

use astro_float::{BigFloat, Consts, RoundingMode};
use edgran::engine::calendar::{Calendar, CalendarKind, EventTime};
use edgran::numerics::dd::Dd;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, TAU};
use std::hint::black_box;
use twofloat::TwoFloat;

const P: usize = 256;
const RM: RoundingMode = RoundingMode::ToEven;

fn big(x: f64) -> BigFloat {
    BigFloat::from_f64(x, P)
}

/// `hi + lo` exactly.
fn big2(hi: f64, lo: f64) -> BigFloat {
    big(hi).add(&big(lo), P, RM)
}

/// The nearest `f64` (through the decimal digits).
fn to_f64(x: &BigFloat) -> f64 {
    if x.is_zero() {
        return 0.0;
    }
    x.to_string().parse().expect("a decimal number")
}

/// `|got - exact|` in ulps of the `f64` nearest `exact`.
fn ulps(got: f64, exact: &BigFloat) -> f64 {
    let e = to_f64(exact).abs();
    let ulp = if e == 0.0 {
        f64::MIN_POSITIVE
    } else {
        f64::EPSILON * 2f64.powi(e.log2().floor() as i32)
    };
    to_f64(&big(got).sub(exact, P, RM)).abs() / ulp
}

/// `|hi + lo - exact| / |exact|`.
fn relative(hi: f64, lo: f64, exact: &BigFloat) -> f64 {
    (to_f64(&big2(hi, lo).sub(exact, P, RM)) / to_f64(exact)).abs()
}

#[inline(never)]
fn call_fastmath(x: f64) -> (f64, f64) {
    edgran::numerics::fastmath::sin_cos(x)
}
#[inline(never)]
fn call_std(x: f64) -> (f64, f64) {
    x.sin_cos()
}
#[inline(never)]
fn call_libm(x: f64) -> (f64, f64) {
    libm::sincos(x)
}
#[inline(never)]
fn call_terms(x: f64) -> (f64, f64) {
    let t = edgran::numerics::fastmath::sin_cos_terms(x);
    (t.sin, t.cos)
}

/// The argument ranges of the `sin_cos` comparison.
fn sin_cos_argument(range: usize, rng: &mut Xoshiro256PlusPlus) -> f64 {
    match range {
        0 => rng.random_range(-FRAC_PI_4..FRAC_PI_4),
        1 => rng.random_range(0.0..1.5 * TAU),
        2 => rng.random_range(-100.0..100.0),
        _ => rng.random_range(-1000i64..1000) as f64 * FRAC_PI_2 + rng.random_range(-1e-9..1e-9),
    }
}

const RANGES: [&str; 4] = [
    "[-pi/4, pi/4]",
    "[0, 3 pi]",
    "[-100, 100]",
    "k pi/2 + [-1e-9, 1e-9], |k| < 1000",
];

/// `fastmath::sin_cos` against std and libm: how often the bits differ,
/// and the largest error of each.
fn sin_cos(count_only: Option<usize>) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let mut cc = Consts::new().expect("constants");
    for (k, name) in RANGES.iter().enumerate() {
        if count_only.is_some_and(|c| c != k) {
            continue;
        }
        let xs: Vec<f64> = (0..1_000_000)
            .map(|_| sin_cos_argument(k, &mut rng))
            .collect();
        let (mut differ_std, mut differ_libm, mut sum) = (0, 0, 0.0);
        for &x in &xs {
            let f = call_fastmath(black_box(x));
            let s = call_std(black_box(x));
            let l = call_libm(black_box(x));
            sum += f.0 + s.0 + l.0 + call_terms(black_box(x)).0;
            let bits = |v: (f64, f64)| (v.0.to_bits(), v.1.to_bits());
            differ_std += (bits(f) != bits(s)) as usize;
            differ_libm += (bits(f) != bits(l)) as usize;
        }
        black_box(sum);
        if count_only.is_some() {
            println!("{name}: 10^6 calls of each");
            continue;
        }
        let mut worst = [0.0f64; 3];
        for &x in xs.iter().take(20_000) {
            let (s, c) = (big(x).sin(P, RM, &mut cc), big(x).cos(P, RM, &mut cc));
            for (w, (gs, gc)) in worst
                .iter_mut()
                .zip([call_fastmath(x), call_std(x), call_libm(x)])
            {
                *w = w.max(ulps(gs, &s)).max(ulps(gc, &c));
            }
        }
        println!(
            "{name}: bits differ from std in {differ_std}, from libm in {differ_libm} of 10^6; \
             largest error (ulp, 20 000 arguments): fastmath {:.3}, std {:.3}, libm {:.3}",
            worst[0], worst[1], worst[2]
        );
    }
}

#[inline(never)]
fn call_dd_sin_cos(x: Dd) -> (Dd, Dd) {
    x.sin_cos()
}
#[inline(never)]
fn call_twofloat_sin_cos(x: TwoFloat) -> (TwoFloat, TwoFloat) {
    x.sin_cos()
}
#[inline(never)]
fn call_dd_div(a: Dd, b: Dd) -> Dd {
    a / b
}
#[inline(never)]
fn call_twofloat_div(a: TwoFloat, b: TwoFloat) -> TwoFloat {
    a / b
}
#[inline(never)]
fn call_dd_mul(a: Dd, b: Dd) -> Dd {
    a * b
}
#[inline(never)]
fn call_twofloat_mul(a: TwoFloat, b: TwoFloat) -> TwoFloat {
    a * b
}

/// A double-double in `[lo, hi)`: an `f64` and a tail below half its ulp.
fn double_double(rng: &mut Xoshiro256PlusPlus, lo: f64, hi: f64) -> (f64, f64) {
    let h: f64 = rng.random_range(lo..hi);
    let t = h * f64::EPSILON * rng.random_range(-0.49..0.49);
    let s = h + t;
    (s, t - (s - h))
}

/// dd.rs and twofloat against astro-float: the largest error of each.
fn dd() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    let mut cc = Consts::new().expect("constants");
    // Per operation, [dd.rs, twofloat].
    let mut worst: Vec<(&str, [f64; 2])> = Vec::new();
    let mut note = |op: &'static str, k: usize, e: f64| {
        if !worst.iter().any(|w| w.0 == op) {
            worst.push((op, [0.0; 2]));
        }
        let w = worst.iter_mut().find(|w| w.0 == op).expect("noted");
        w.1[k] = w.1[k].max(e);
    };
    for _ in 0..5000 {
        let (ah, al) = double_double(&mut rng, -10.0, 10.0);
        let (bh, bl) = double_double(&mut rng, 0.5, 10.0);
        let (xh, xl) = double_double(&mut rng, -0.999, 0.999);
        let (a, b, x) = (
            Dd { hi: ah, lo: al },
            Dd { hi: bh, lo: bl },
            Dd { hi: xh, lo: xl },
        );
        let (ta, tb, tx) = (
            TwoFloat::new_add(ah, al),
            TwoFloat::new_add(bh, bl),
            TwoFloat::new_add(xh, xl),
        );
        let (ba, bb, bx) = (big2(ah, al), big2(bh, bl), big2(xh, xl));
        let tf = |t: TwoFloat| (t.hi(), t.lo());
        let results = [
            (
                "a + b",
                (a + b).hi,
                (a + b).lo,
                tf(ta + tb),
                ba.add(&bb, P, RM),
            ),
            (
                "a * b",
                (a * b).hi,
                (a * b).lo,
                tf(ta * tb),
                ba.mul(&bb, P, RM),
            ),
            (
                "a / b",
                (a / b).hi,
                (a / b).lo,
                tf(ta / tb),
                ba.div(&bb, P, RM),
            ),
            (
                "sqrt b",
                b.sqrt().hi,
                b.sqrt().lo,
                tf(tb.sqrt()),
                bb.sqrt(P, RM),
            ),
            (
                "asin x",
                x.asin().hi,
                x.asin().lo,
                tf(tx.asin()),
                bx.asin(P, RM, &mut cc),
            ),
        ];
        for (op, hi, lo, (thi, tlo), exact) in results {
            note(op, 0, relative(hi, lo, &exact));
            note(op, 1, relative(thi, tlo, &exact));
        }
        // sin and cos: absolute errors (their zeros are inside).
        let (s, c) = (ba.sin(P, RM, &mut cc), ba.cos(P, RM, &mut cc));
        let abs = |hi: f64, lo: f64, e: &BigFloat| to_f64(&big2(hi, lo).sub(e, P, RM)).abs();
        let ((ds, dc), (ts, tc)) = (a.sin_cos(), ta.sin_cos());
        note(
            "sin_cos a (abs)",
            0,
            abs(ds.hi, ds.lo, &s).max(abs(dc.hi, dc.lo, &c)),
        );
        note(
            "sin_cos a (abs)",
            1,
            abs(ts.hi(), ts.lo(), &s).max(abs(tc.hi(), tc.lo(), &c)),
        );
    }
    let third = TwoFloat::from(1.0) / TwoFloat::from(3.0);
    let d = Dd::ONE / 3.0;
    let off = |hi: f64, lo: f64| to_f64(&big2(hi, lo).mul(&big(3.0), P, RM).sub(&big(1.0), P, RM));
    println!(
        "3 (1/3) - 1: dd.rs {:e}, twofloat {:e}",
        off(d.hi, d.lo),
        off(third.hi(), third.lo())
    );
    println!(
        "largest error over 5000 arguments (a in [-10, 10], b in [0.5, 10], x in [-0.999, 0.999]):"
    );
    println!("{:<16} {:>10} {:>10}", "operation", "dd.rs", "twofloat");
    for (op, [d, t]) in worst {
        println!("{op:<16} {d:>10.1e} {t:>10.1e}");
    }
}

/// The double-double operations 10^5 times each, for callgrind.
fn count_dd() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    let mut sum = 0.0;
    for _ in 0..100_000 {
        let (ah, al) = double_double(&mut rng, 0.0, 7.0);
        let (bh, bl) = double_double(&mut rng, 1.0, 8.0);
        let (a, b) = (Dd { hi: ah, lo: al }, Dd { hi: bh, lo: bl });
        let (ta, tb) = (TwoFloat::new_add(ah, al), TwoFloat::new_add(bh, bl));
        sum += call_dd_sin_cos(black_box(a)).0.hi + call_twofloat_sin_cos(black_box(ta)).0.hi();
        sum += call_dd_div(black_box(a), b).hi + call_twofloat_div(black_box(ta), tb).hi();
        sum += call_dd_mul(black_box(a), b).hi + call_twofloat_mul(black_box(ta), tb).hi();
    }
    println!("{}", black_box(sum));
}

/// The hold model of `benches/calendars.rs`.
struct Hold {
    calendar: Calendar,
    rng: Xoshiro256PlusPlus,
    n: usize,
    pops: u64,
}

/// An exponential interval of mean 1.
fn exponential(rng: &mut Xoshiro256PlusPlus) -> f64 {
    -(1.0 - rng.random::<f64>()).ln()
}

#[inline(never)]
fn call_pop(h: &mut Hold) -> usize {
    let (g, t) = h.calendar.peek().expect("never empty");
    let others = 2 + (h.pops & 1) as usize;
    h.pops += 1;
    for k in 0..=others {
        let grain = if k == 0 {
            g
        } else {
            h.rng.random_range(0..h.n)
        };
        let time = t.into_inner() + exponential(&mut h.rng);
        h.calendar
            .schedule(grain, EventTime::new(time).expect("a number"));
    }
    g
}

fn calendar(kind: &str, n: usize, pops: usize) {
    let kind = match kind {
        "heap" => CalendarKind::Heap,
        "reference" => CalendarKind::Reference,
        "tournament" => CalendarKind::Tournament,
        "calendar-queue" => CalendarKind::CalendarQueue,
        other => panic!("unknown calendar {other}"),
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut calendar = Calendar::new(kind, n);
    for g in 0..n {
        let t = exponential(&mut rng);
        calendar.schedule(g, EventTime::new(t).expect("a number"));
    }
    let mut hold = Hold {
        calendar,
        rng,
        n,
        pops: 0,
    };
    let mut last = 0;
    // Two pops per grain to warm up, then the measured pops.
    for _ in 0..2 * n + pops {
        last ^= call_pop(&mut hold);
    }
    println!("{kind:?}, {n} grains: {} pops ({last})", 2 * n + pops);
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |k: usize| args.get(k).map(String::as_str).unwrap_or("");
    let number = |k: usize| arg(k).parse::<usize>().expect("a number");
    match arg(0) {
        "sin-cos" => sin_cos(None),
        "count-sin-cos" => sin_cos(Some(number(1))),
        "dd" => dd(),
        "count-dd" => count_dd(),
        "calendar" => calendar(arg(1), number(2), number(3)),
        _ => eprintln!(
            "usage: numerics_crates sin-cos | count-sin-cos RANGE | dd | count-dd | calendar KIND N POPS"
        ),
    }
}
