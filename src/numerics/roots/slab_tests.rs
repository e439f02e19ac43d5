//! The short-time bounds of thin slabs ([`super::first_crossing_soon`])
//! against the general search.

use super::*;
use rand::{RngExt, SeedableRng};

/// Fliers in thin slabs (the image-force zones of the letter's grain:
/// 0.15 to 2 radii thick), anchored on a face moving in or anywhere
/// inside, fast and slow: where the short-time bounds decide, they
/// give the general search's first crossing (to its polishing width)
/// of the same face, and the other face is not met first.
#[test]
fn slab_crossings_match_the_general_search() {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
    let a = 17.5e-6;
    let tol = RootTolerance::default();
    let mut counts = [0usize; 4];
    let cases = 6000;
    for case in 0..cases {
        let thickness = a * rng.random_range(0.15..2.0);
        let lo = a * rng.random_range(1.0..40.0);
        let hi = lo + thickness;
        let up = case % 2 == 0;
        let z0 = if case % 3 == 0 {
            rng.random_range(lo..hi)
        } else if up {
            lo
        } else {
            hi
        };
        let speed = 10f64.powf(rng.random_range(-3.5..0.0));
        let w = TAU * [40.0, 5.0, 250.0][case % 3];
        let theta: f64 = rng.random_range(0.0..TAU);
        let motion = VerticalMotion {
            z0,
            vz0: if up { speed } else { -speed },
            gravity: 9.81,
            electric: 9.81 * rng.random_range(0.5..4.0),
            omega: w,
            sin0: theta.sin(),
            cos0: theta.cos(),
            drag: 0.0,
        };
        let t0 = rng.random_range(0.0..1200.0);
        let horizon = 10f64.powf(rng.random_range(-5.0..-1.3));
        let Some(soon) = first_crossing_soon(&motion, lo, hi, horizon, t0, tol) else {
            counts[3] += 1;
            continue;
        };
        let general_up = earliest_crossing(&motion, hi, Direction::Up, horizon, t0, tol);
        let general_down = earliest_crossing(&motion, lo, Direction::Down, horizon, t0, tol);
        let (found, general, other) = match soon {
            SoonCrossing::Neither => {
                counts[2] += 1;
                assert_eq!((general_up, general_down), (None, None), "case {case}");
                continue;
            }
            SoonCrossing::Ahead(c) => {
                counts[0] += 1;
                if up {
                    (c, general_up, general_down)
                } else {
                    (c, general_down, general_up)
                }
            }
            SoonCrossing::Behind(c) => {
                counts[1] += 1;
                if up {
                    (c, general_down, general_up)
                } else {
                    (c, general_up, general_down)
                }
            }
        };
        let general =
            general.unwrap_or_else(|| panic!("case {case}: no crossing in general ({motion:?})"));
        let width = 2.0 * tol.width(t0 + general.time);
        assert!(
            (found.time - general.time).abs() <= width,
            "case {case}: {soon:?} against {general:?} ({motion:?})"
        );
        assert!(
            (found.velocity - general.velocity).abs()
                <= motion.max_acceleration() * width + 1e-15 * speed,
            "case {case}: {soon:?} against {general:?}"
        );
        assert!(found.time > 0.0 && found.time <= horizon);
        assert!(
            other.is_none_or(|o| o.time > found.time),
            "case {case}: the other face first, {other:?} before {soon:?}"
        );
    }
    // The bounds decide most of these: crossings ahead, turns and
    // horizons alike.
    let [ahead, behind, neither, undecided] = counts;
    eprintln!("ahead {ahead}, behind {behind}, neither {neither}, undecided {undecided}");
    assert!(ahead > cases / 4 && behind > cases / 20 && neither > cases / 50);
    assert!(undecided < cases / 3, "{counts:?}");
}

/// A flier at rest, or under drag, is left to the general search.
#[test]
fn rest_and_drag_are_left_to_the_general_search() {
    let a = 17.5e-6;
    let motion = VerticalMotion {
        z0: a,
        vz0: 0.0,
        gravity: 9.81,
        electric: 20.0,
        omega: TAU * 40.0,
        sin0: 1.0,
        cos0: 0.0,
        drag: 0.0,
    };
    let tol = RootTolerance::default();
    assert_eq!(
        first_crossing_soon(&motion, a, 2.0 * a, 0.05, 0.0, tol),
        None
    );
    let moving = VerticalMotion {
        vz0: 0.01,
        drag: 30.0,
        ..motion
    };
    assert_eq!(
        first_crossing_soon(&moving, a, 2.0 * a, 0.05, 0.0, tol),
        None
    );
}
