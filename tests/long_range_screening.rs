//! The dipole kernel's tail at long range (docs/model-extensions.md,
//! section 8): the screening sum that a longer `kernel_range` adds is the
//! integral of the `(sigma / d)^3` dipole field over the resting grains
//! between the two ranges, and it is smaller at the edge of a small cluster
//! than at a straight edge (the model's Gibbs-Thomson effect).
//!
//! Expected values are continuum integrals over a hexagonal layer of areal
//! density `n = 2 / (sqrt 3 sigma^2)`, derived here; the lattice sums of the
//! engine's weight must match them to the discreteness of the first shells
//! (a few per cent).

use edgran::model::charge::{ChargingLaw, Screening};
use edgran::scene::{ScreeningConfig, ScreeningKernelKind};
use std::f64::consts::PI;

const A: f64 = 17.5e-6;
const SIGMA: f64 = 2.0 * A;

fn screening(range: f64) -> Screening {
    let config = ScreeningConfig {
        enabled: true,
        kernel: ScreeningKernelKind::Dipole,
        kernel_range: range,
        ..ScreeningConfig::default()
    };
    ChargingLaw::new(&config)
        .screening
        .expect("screening is on")
}

/// Sites of a touching hexagonal lattice (spacing `sigma`) within `extent`
/// contact distances of the origin, in metres.
fn lattice(extent: i64) -> Vec<(f64, f64)> {
    let mut sites = Vec::new();
    // |j| sqrt(3)/2 <= extent and |i| <= extent + |j|/2 cover the disc.
    for j in -2 * extent..=2 * extent {
        for i in -2 * extent..=2 * extent {
            let x = (i as f64 + 0.5 * j as f64) * SIGMA;
            let y = j as f64 * 3f64.sqrt() / 2.0 * SIGMA;
            if x * x + y * y <= (extent as f64 * SIGMA).powi(2) {
                sites.push((x, y));
            }
        }
    }
    sites
}

/// The screening sum at `p` from `sites` (`p` itself skipped).
fn sum_at(p: (f64, f64), sites: &[(f64, f64)], s: &Screening) -> f64 {
    sites
        .iter()
        .map(|q| (p.0 - q.0).powi(2) + (p.1 - q.1).powi(2))
        .filter(|&d2| d2 > 0.0)
        .map(|d2| s.neighbor_weight(d2, A, A))
        .sum()
}

/// Areal density of the hexagonal layer times `sigma^2`.
fn density() -> f64 {
    2.0 / 3f64.sqrt()
}

/// `int_r1^r2 n (1/d)^3 f(d) 2 pi d dd` (units of `sigma`), `f` the fraction
/// of the circle of radius `d` covered by grains, by the midpoint rule.
fn tail(r1: f64, r2: f64, fraction: impl Fn(f64) -> f64) -> f64 {
    let steps = 20_000;
    let h = (r2 - r1) / steps as f64;
    (0..steps)
        .map(|k| {
            let d = r1 + (k as f64 + 0.5) * h;
            density() * d.powi(-3) * fraction(d) * 2.0 * PI * d * h
        })
        .sum()
}

#[test]
fn the_tail_added_by_a_longer_range_is_the_dipole_integral_over_the_layer() {
    let sites = lattice(40);
    let (short, long, longest) = (screening(3.0), screening(8.0), screening(30.0));
    let inner = sum_at((0.0, 0.0), &sites, &long) - sum_at((0.0, 0.0), &sites, &short);
    // A grain inside a layer: the full circle, 2 pi n (1/3 - 1/8) = 1.511.
    let expected = tail(3.0, 8.0, |_| 1.0);
    assert!((expected - 2.0 * PI * density() * (1.0 / 3.0 - 1.0 / 8.0)).abs() < 1e-6);
    assert!(
        (inner / expected - 1.0).abs() < 0.06,
        "interior, range 3 to 8: lattice {inner}, continuum {expected}"
    );
    let outer = sum_at((0.0, 0.0), &sites, &longest) - sum_at((0.0, 0.0), &sites, &long);
    let expected = tail(8.0, 30.0, |_| 1.0);
    assert!(
        (outer / expected - 1.0).abs() < 0.03,
        "interior, range 8 to 30: lattice {outer}, continuum {expected}"
    );
    // Beyond the range nothing counts: a range of 30 on a patch of radius 40
    // adds nothing over a range of 30 on a patch of radius 31.
    let smaller = lattice(31);
    let same = sum_at((0.0, 0.0), &smaller, &longest) - sum_at((0.0, 0.0), &sites, &longest);
    assert!(same.abs() < 1e-12, "{same}");
}

#[test]
fn a_small_cluster_screens_its_edge_less_than_a_straight_edge_and_more_so_at_long_range() {
    let sites = lattice(40);
    let (short, long) = (screening(3.0), screening(8.0));
    // A grain on the straight edge of a half-layer (rows y <= 0): the
    // layer's boundary lies half a row spacing h = sqrt(3)/4 sigma above
    // it, so the covered fraction of a circle of radius d is
    // 1/2 + asin(h / d) / pi.
    let h = 3f64.sqrt() / 4.0;
    let half: Vec<_> = sites
        .iter()
        .copied()
        .filter(|p| p.1 <= 1e-9 * SIGMA)
        .collect();
    let flat = sum_at((0.0, 0.0), &half, &long) - sum_at((0.0, 0.0), &half, &short);
    let expected_flat = tail(3.0, 8.0, |d| 0.5 + (h / d).asin() / PI);
    assert!(
        (flat / expected_flat - 1.0).abs() < 0.1,
        "straight edge, range 3 to 8: lattice {flat}, continuum {expected_flat}"
    );
    // A grain at the edge of a disc of radius R (boundary R + h from the
    // centre, the grain at R): the covered fraction is the arc of the
    // circle of radius d inside the disc, acos((d^2 + R^2 - (R+h)^2) /
    // (2 d R)) / pi; for R = 4 the whole tail beyond 8 is empty.
    let r = 4.0;
    let disc: Vec<_> = sites
        .iter()
        .copied()
        .filter(|p| p.0.hypot(p.1) <= (r + 0.01) * SIGMA)
        .collect();
    // The grain on the disc's rim along the x axis, at (R, 0).
    let rim = (r * SIGMA, 0.0);
    assert!(disc
        .iter()
        .any(|p| (p.0 - rim.0).abs() < 1e-9 * SIGMA && p.1.abs() < 1e-9 * SIGMA));
    let curved = sum_at(rim, &disc, &long) - sum_at(rim, &disc, &short);
    let big = r + h;
    let expected_curved = tail(3.0, 8.0, |d| {
        let c = (d * d + r * r - big * big) / (2.0 * d * r);
        c.clamp(-1.0, 1.0).acos() / PI
    });
    assert!(
        (curved / expected_curved - 1.0).abs() < 0.15,
        "disc of radius {r}, range 3 to 8: lattice {curved}, continuum {expected_curved}"
    );
    // The Gibbs-Thomson effect: the longer range screens the straight edge
    // more than the curved one, by the continuum's margin.
    assert!(
        flat - curved > 0.5 * (expected_flat - expected_curved),
        "straight {flat}, curved {curved}"
    );
    assert!(expected_flat - expected_curved > 0.25);
}
