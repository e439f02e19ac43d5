//! The benchmark systems and the cost report: the hard-sphere box has the
//! packing fraction asked for and conserves energy, the operation counts
//! per event obey the event loop's bookkeeping, the cost plot refuses
//! empty input.

use edgran::experiments::perf::{advance, hard_sphere_box, thread_cpu_time, CostPerEvent};
use edgran::model::events::NoOutput;
use edgran::output::{write_cost_plot, CostCurve};
use std::f64::consts::PI;

#[test]
fn hard_sphere_box_has_the_packing_fraction_and_conserves_energy() {
    let (n, eta) = (500, 0.45);
    let mut sim = hard_sphere_box(n, eta).expect("builds");
    assert_eq!(sim.grains().len(), n);
    let p = sim.params();
    let volume = p.size[0] * p.size[1] * p.gap;
    let grains: f64 = sim
        .grains()
        .iter()
        .map(|g| 4.0 / 3.0 * PI * g.radius.powi(3))
        .sum();
    assert!((grains / volume - eta).abs() < 1e-12 * eta);
    let e0 = sim.kinetic_energy(sim.time());
    let before = *sim.counters();
    assert!(advance(&mut sim, 5_000, &mut NoOutput).expect("runs"));
    let e1 = sim.kinetic_energy(sim.time());
    // Elastic collisions conserve energy up to round-off per collision.
    assert!((e1 - e0).abs() < 1e-10 * e0, "{e0} -> {e1}");
    let cost = CostPerEvent::between(&before, sim.counters());
    assert_eq!(cost.events, 5_000);
    // Every collision is one calendar pop at least, and it re-predicts
    // both grains with a full scan.
    assert!(cost.calendar_pops >= 1.0, "{cost:?}");
    assert!(cost.full_scans >= 2.0 && cost.full_scans <= cost.predictions);
    // Each full scan tests the grains of 27 cells, at least one of them.
    assert!(cost.pair_tests >= cost.full_scans, "{cost:?}");
    assert_eq!(cost.plate_searches, 0.0, "no plates in a periodic box");
}

#[test]
fn thread_cpu_time_advances_with_work() {
    let start = thread_cpu_time();
    let mut x = 0.0f64;
    for k in 0..2_000_000 {
        x += (k as f64).sqrt();
    }
    assert!(x > 0.0);
    assert!(thread_cpu_time() > start);
}

#[test]
fn cost_plot_refuses_empty_curves_and_draws_svg() {
    let dir = std::env::temp_dir().join(format!("edgran-cost-plot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let svg = dir.join("cost.svg");
    let err = write_cost_plot(&svg, "t", &[]).expect_err("no curve");
    assert!(err.to_string().contains("nothing to plot"), "{err}");
    let empty = CostCurve {
        label: "x".into(),
        points: vec![],
    };
    assert!(write_cost_plot(&svg, "t", &[empty]).is_err());
    let curve = CostCurve {
        label: "eta 0.45".into(),
        points: vec![(1e3, 4000.0), (1e4, 6000.0), (1e5, 11000.0)],
    };
    write_cost_plot(&svg, "cost", &[curve]).expect("draws");
    let text = std::fs::read_to_string(&svg).expect("written");
    assert!(text.contains("<svg"));
    std::fs::remove_dir_all(&dir).ok();
}

/// The benches' scenes build as the benches build them (open-ended, with
/// their overrides) and run: a bench fails only at `cargo bench`, which
/// the test suite does not run.
#[test]
fn the_bench_scenes_build_and_run() {
    use edgran::experiments::perf::open_ended;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let gas = [
        "grains.count=500".to_string(),
        "field.amplitude=6.1707e5".to_string(),
        "screening.enabled=false".to_string(),
    ];
    for (scene, overrides) in [
        ("benches/scenes/letter-condensed.toml", &[][..]),
        ("benches/scenes/letter-gas.toml", &[][..]),
        ("data/scenes/aranson2000-fig5-first-model.toml", &gas[..]),
    ] {
        let mut sim =
            open_ended(&root.join(scene), overrides).unwrap_or_else(|e| panic!("{scene}: {e}"));
        assert!(
            advance(&mut sim, 200, &mut NoOutput).expect("runs"),
            "{scene}"
        );
    }
}
