//! The speed floor of `benches/hard_sphere_floor.rs` is a real simulation:
//! from edgran's bench start (N = 4000 on an FCC lattice) it keeps the
//! kinetic energy to round-off, lets no pair overlap (brute force over all
//! pairs) and collides at Enskog's rate (docs/model.md:
//! `omega_E = 4 sqrt(pi) n sigma^2 g(sigma) sqrt(kT / m)`,
//! `g = (1 - eta/2) / (1 - eta)^3`), so its speed is that of physics.

#[path = "../benches/floor/mod.rs"]
#[allow(dead_code)]
mod floor;

use floor::{check, Floor};

mod common;

/// Checks the floor at packing fraction `eta` with skin `skin` (sigma).
fn floor_is_exact(eta: f64, skin: f64) {
    let n = 4000;
    let mut sim = Floor::from_engine(n, eta, skin);
    let p0 = sim.sum_v();
    // 100 collisions per particle to melt the lattice, then 200 measured.
    let c = check(&mut sim, 50 * n as u64, 100 * n as u64);
    let p1 = sim.sum_v();
    println!("eta = {eta}, skin = {skin}: {c:?}, {:?}", sim.counters());
    assert!(c.energy_drift < 1e-10, "energy drift {c:?}");
    assert!(c.min_distance > 1.0 - 1e-9, "overlap {c:?}");
    for k in 0..3 {
        assert!((p1[k] - p0[k]).abs() < 1e-10, "momentum {p0:?} -> {p1:?}");
    }
    // Enskog's rate is exact for hard spheres given the exact contact
    // value g(sigma); Liu's equation of state gives it to about 1e-4,
    // g = (Z_Liu - 1) / (4 eta), where the floor's Enskog rate uses
    // Carnahan-Starling's (1 - eta/2) / (1 - eta)^3 (within 0.5 % of the
    // exact value up to eta = 0.45). The measured rate counts M = 100 N
    // collisions: standard error 1 / sqrt(M) (Poisson), 0.16 % here.
    // Within 4 of those of Liu's rate, and of Carnahan-Starling's within
    // its 0.5 % plus as much.
    let collisions = 100.0 * n as f64;
    let error = 1.0 / collisions.sqrt();
    let g_cs = (1.0 - 0.5 * eta) / (1.0 - eta).powi(3);
    let g_liu = (common::liu(eta) - 1.0) / (4.0 * eta);
    let miss_liu = c.frequency / (c.enskog * g_liu / g_cs) - 1.0;
    assert!(
        miss_liu.abs() < 4.0 * error,
        "collision frequency {c:?}: {miss_liu:+.5} off Enskog with Liu's g(sigma), \
         standard error {error:.5}"
    );
    let miss = c.frequency / c.enskog - 1.0;
    assert!(
        miss.abs() < 0.005 + 4.0 * error,
        "collision frequency {c:?}: {miss:+.5} off Enskog"
    );
}

#[test]
fn floor_is_exact_at_eta_045() {
    floor_is_exact(0.45, floor::skin_for(0.45));
}

#[test]
fn floor_is_exact_at_eta_026() {
    floor_is_exact(0.26, floor::skin_for(0.26));
}

/// A large skin and a small one change the bookkeeping, not the physics.
#[test]
fn floor_is_exact_with_other_skins() {
    floor_is_exact(0.45, 0.1);
    floor_is_exact(0.45, 0.8);
}
