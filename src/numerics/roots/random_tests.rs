//! Random motions against brute force and bisection: never later than
//! the true first crossing, never a point that is not one.

use super::tests::{brute, random_motion};
use super::*;
use rand::{RngExt, SeedableRng};

#[test]
fn never_later_than_brute_force() {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
    let (a, h) = (17.5e-6, 1.5e-3);
    for case in 0..300 {
        let f = [40.0, 250.0, 5.0, 1000.0][case % 4];
        let z0 = rng.random_range(a..h - a);
        let m = random_motion(&mut rng, z0, 1.0, 200.0, f);
        let horizon = 0.2;
        let n = 400_000;
        for (level, dir) in [(a, Direction::Down), (h - a, Direction::Up)] {
            let got = earliest_crossing(&m, level, dir, horizon, 0.0, RootTolerance::default())
                .map(|c| c.time);
            let want = brute(&m, level, dir, horizon, n);
            if let Some(w) = want {
                let g = got.unwrap_or_else(|| {
                    panic!("case {case}: missed root near {w} ({m:?}, {dir:?})")
                });
                assert!(
                    g <= w + 1e-12,
                    "case {case}: found {g}, but crossed by {w} ({m:?})"
                );
                assert!(
                    g >= w - horizon / n as f64 * 1.001 || (m.height(g) - level).abs() < 1e-12,
                    "case {case}: {g} is not a crossing ({w})"
                );
            }
        }
    }
}

/// Windows shorter than a field period, where the acceleration changes
/// sign at most once and is split without the phase angle, against
/// brute force on a fine grid.
#[test]
fn short_windows_match_brute_force() {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(12);
    let (a, h) = (17.5e-6, 1.5e-3);
    let mut found = 0;
    for case in 0..600 {
        let f = [40.0, 17.0, 250.0, 1000.0][case % 4];
        let z0 = rng.random_range(a..h - a);
        let m = random_motion(&mut rng, z0, 0.6, 60.0, f);
        let horizon = rng.random_range(0.05..1.0) / f;
        let n = 40_000;
        for (level, dir) in [(a, Direction::Down), (h - a, Direction::Up)] {
            let got = earliest_crossing(&m, level, dir, horizon, 0.0, RootTolerance::default())
                .map(|c| c.time);
            match (got, brute(&m, level, dir, horizon, n)) {
                (Some(g), Some(w)) => {
                    found += 1;
                    assert!(g <= w + 1e-15, "case {case}: {g} after the crossing by {w}");
                    assert!(
                        g >= w - horizon / n as f64 * 1.001 || (m.height(g) - level).abs() < 1e-12,
                        "case {case}: {g} is not a crossing ({w})"
                    );
                }
                (None, Some(w)) => panic!("case {case}: missed root near {w} ({m:?})"),
                // Brute force misses crossings that graze between grid
                // points; a reported one must be a real contact.
                (Some(g), None) => assert!(
                    (m.height(g) - level).abs() < 1e-9 || g == 0.0,
                    "case {case}: {g} is not a crossing"
                ),
                (None, None) => {}
            }
        }
    }
    assert!(
        found > 150,
        "only {found} crossings: the cases test too little"
    );
}

/// The root of `m.height - level` in `[lo, hi]` (a sign change, rising
/// for `Up`) by bisection to the last representable instant.
fn bisected(m: &VerticalMotion, level: f64, dir: Direction, mut lo: f64, mut hi: f64) -> f64 {
    let above = |t: f64| match dir {
        Direction::Up => m.height(t) >= level,
        Direction::Down => m.height(t) <= level,
    };
    loop {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            return hi;
        }
        if above(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
}

/// Flights from one plate level to the other (the shuttle of the
/// letter's cell and the like), which the closed-form monotone case
/// decides: it must answer most of them, agree with brute force on
/// the crossing, put it at the bisected root to a few ulps, and give
/// the velocity there.
#[test]
fn monotone_flights_match_brute_force_and_bisection() {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(13);
    let (a, h) = (17.5e-6, 1.5e-3);
    let mut decided = 0;
    let cases = 400;
    for case in 0..cases {
        let f = [40.0, 10.0, 250.0, 1000.0][case % 4];
        let up = case % 2 == 0;
        let speed = rng.random_range(0.1..1.0);
        let mut m = random_motion(&mut rng, if up { a } else { h - a }, 1.0, 30.0, f);
        m.vz0 = if up { speed } else { -speed };
        let (level, dir) = if up {
            (h - a, Direction::Up)
        } else {
            (a, Direction::Down)
        };
        let horizon = 0.1;
        let t0 = rng.random_range(0.0..100.0);
        let tol = RootTolerance::default();
        let got = earliest_crossing(&m, level, dir, horizon, t0, tol);
        let want = brute(&m, level, dir, horizon, 200_000);
        let piece = Piece::new(&m, level, dir, t0, tol);
        let fast = crossing_while_monotone(&piece, &Drift::new(&piece), horizon);
        if let Some(c) = fast {
            decided += 1;
            assert_eq!(Some(c), got, "case {case}");
        }
        match (got, want) {
            (Some(c), Some(wt)) => {
                let step = horizon / 200_000.0;
                assert!(c.time <= wt && c.time >= wt - 1.001 * step, "case {case}");
                let exact = bisected(&m, level, dir, wt - step, wt);
                // Round-off of the absolute time t0 + T, plus that of T.
                let ulps = (c.time - exact).abs() / (f64::EPSILON * (t0 + c.time));
                assert!(ulps <= 8.0, "case {case}: {ulps} ulps");
                let v = m.velocity(c.time);
                // To round-off of the terms that make it up.
                let scale = m.vz0.abs() + (m.electric / m.omega).abs() + m.gravity * c.time;
                assert!(
                    (c.velocity - v).abs() <= 1e-14 * scale,
                    "case {case}: velocity {} against {v}",
                    c.velocity
                );
                // The phase at the absolute time t0 + T as rounded.
                let (sin, cos) = c.phase.expect("an AC search knows the phase");
                let turn = m.omega * ((t0 + c.time) - t0);
                let theta = m.sin0.atan2(m.cos0) + turn;
                let tol = 1e-14 * (1.0 + turn);
                assert!(
                    (sin - theta.sin()).abs() <= tol && (cos - theta.cos()).abs() <= tol,
                    "case {case}: phase ({sin}, {cos}) against {theta}"
                );
            }
            (None, None) => {}
            other => panic!("case {case}: {other:?}"),
        }
    }
    assert!(
        decided > cases * 3 / 4,
        "the closed form decided only {decided} of {cases}"
    );
}
