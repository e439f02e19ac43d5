//! Unit tests of the earliest-crossing search: fixed motions against
//! brute force and closed forms (`brute` and `random_motion` serve the
//! other test modules too).

use super::*;

/// An AC motion in vacuum: height, speed, electric term, frequency and
/// phase at the anchor.
pub(crate) fn ac(z0: f64, vz0: f64, b: f64, w: f64, th0: f64) -> VerticalMotion {
    VerticalMotion {
        drag: 0.0,
        z0,
        vz0,
        gravity: 9.81,
        electric: b,
        omega: w,
        sin0: th0.sin(),
        cos0: th0.cos(),
    }
}

/// A random AC flight from height `z0`: phase, vertical speed (up to
/// `speed`) and electric acceleration (up to `electric`) drawn from `rng`.
pub(crate) fn random_motion(
    rng: &mut rand_xoshiro::Xoshiro256PlusPlus,
    z0: f64,
    speed: f64,
    electric: f64,
    frequency: f64,
) -> VerticalMotion {
    use rand::RngExt;
    let th0: f64 = rng.random_range(0.0..TAU);
    VerticalMotion {
        drag: 0.0,
        z0,
        vz0: rng.random_range(-speed..speed),
        gravity: 9.81,
        electric: rng.random_range(-electric..electric),
        omega: TAU * frequency,
        sin0: th0.sin(),
        cos0: th0.cos(),
    }
}

/// Brute force: the first grid point past the level, moving the right
/// way, on `n` steps.
pub(crate) fn brute(
    m: &VerticalMotion,
    level: f64,
    dir: Direction,
    horizon: f64,
    n: usize,
) -> Option<f64> {
    let mut prev = m.height(0.0) - level;
    for k in 1..=n {
        let t = horizon * k as f64 / n as f64;
        let cur = m.height(t) - level;
        let crossed = match dir {
            Direction::Down => prev > 0.0 && cur <= 0.0,
            Direction::Up => prev < 0.0 && cur >= 0.0,
        };
        if crossed {
            return Some(t);
        }
        prev = cur;
    }
    None
}

#[test]
fn finds_first_of_many_oscillations() {
    // Strong fast field: many wiggles before the fall.
    let m = ac(1e-3, 0.0, 400.0, 2000.0, 0.3);
    for &level in &[1e-3 - 1e-5, 0.9e-3, 0.5e-3] {
        let got = earliest_crossing(
            &m,
            level,
            Direction::Down,
            0.05,
            0.0,
            RootTolerance::default(),
        )
        .map(|c| c.time);
        let want = brute(&m, level, Direction::Down, 0.05, 2_000_000);
        match (got, want) {
            (Some(g), Some(w)) => assert!((g - w).abs() < 0.05 / 2e6 * 1.01, "{g} vs {w}"),
            (None, None) => {}
            other => panic!("mismatch {other:?}"),
        }
    }
}

#[test]
fn quadratic_down_and_up() {
    // Thrown up at 1 m/s from 0 under g: back to 0 at 2/g.
    let t = earliest_crossing_quadratic(0.0, 1.0, -0.5 * 9.81, Direction::Down, 10.0).unwrap();
    assert!((t - 2.0 / 9.81).abs() < 1e-15);
    // On the level and moving up: an upward crossing now.
    assert_eq!(
        earliest_crossing_quadratic(0.0, 1.0, -0.5 * 9.81, Direction::Up, 10.0),
        Some(0.0)
    );
    assert_eq!(
        earliest_crossing_quadratic(-0.5, 1.0, -0.5 * 9.81, Direction::Up, 10.0),
        None
    );
    // Level 0.01 above: reached going up at the smaller root.
    let t = earliest_crossing_quadratic(-0.01, 1.0, -0.5 * 9.81, Direction::Up, 10.0).unwrap();
    let want = (1.0 - (1.0f64 - 2.0 * 9.81 * 0.01).sqrt()) / 9.81;
    assert!((t - want).abs() < 1e-15);
}
