//! The scene named after the letter's Fig. 5 shows what the figure shows:
//! the letter's cell (3000 grains, 200 x 200 grain diameters), and at
//! t = 1 s and t = 10 s clusters of resting grains in a gas of fliers
//! ("Black bullets correspond to immobile particles in the clusters, open
//! circles correspond to flying particles"). The first model of the cell,
//! kept as `aranson2000-fig5-first-model.toml`, forms no clusters and
//! fails the same check.

use edgran::analysis::{state_clusters, summarize};
use edgran::engine::{Simulation, Unmonitored};
use edgran::model::events::NoOutput;
use edgran::output::State;
use std::path::Path;

fn scene(name: &str, duration: f64) -> edgran::scene::Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data/scenes")
        .join(name);
    edgran::scene::load(&path, &[format!("run.duration={duration:?}")]).unwrap()
}

/// What a top view at time `t` shows: grains flying, grains in clusters of
/// at least `min_cluster` at the scene's analysis reach, and those
/// clusters.
struct TopView {
    flying: usize,
    in_clusters: usize,
    clusters: usize,
}

fn top_views(name: &str, times: &[f64]) -> Vec<TopView> {
    let scene = scene(name, *times.last().unwrap());
    let mut sim = Simulation::new(&scene).unwrap();
    let min_cluster = 10;
    times
        .iter()
        .map(|&t| {
            sim.set_end(t);
            sim.run(&mut NoOutput, &mut Unmonitored).unwrap();
            let state = State::from_simulation(&sim);
            let s = summarize(&state_clusters(&state, scene.cluster_reach()), min_cluster);
            TopView {
                flying: state.grains.len() - s.resting,
                in_clusters: s.in_clusters,
                clusters: s.clusters,
            }
        })
        .collect()
}

/// Both phases as the figure shows them: at least a tenth of the grains
/// in each (clusters of at least 10 grains, fliers), and several clusters,
/// not one slab (the figure's panels show tens).
fn shows_clusters_and_gas(view: &TopView, grains: usize) -> Result<(), String> {
    let n = grains as f64;
    let gas = view.flying as f64 / n;
    let clustered = view.in_clusters as f64 / n;
    if gas < 0.1 || clustered < 0.1 || view.clusters < 5 {
        return Err(format!(
            "gas fraction {gas:.3}, fraction in clusters {clustered:.3}, {} clusters",
            view.clusters
        ));
    }
    Ok(())
}

#[test]
fn the_letter_cell() {
    let s = scene("aranson2000-fig5.toml", 10.0);
    assert_eq!(s.grains.count, Some(3000));
    let diameters = s.cell.size.map(|l| l / (2.0 * s.grains.radius));
    for d in diameters {
        assert!((d - 200.0).abs() < 1e-9, "{d} diameters");
    }
    assert_eq!(s.run.snapshots, vec![1.0, 10.0]);
}

#[test]
fn fig5_shows_clusters_and_gas_at_1_and_10_s() {
    let views = top_views("aranson2000-fig5.toml", &[1.0, 10.0]);
    for (t, v) in [1.0, 10.0].iter().zip(&views) {
        shows_clusters_and_gas(v, 3000).unwrap_or_else(|e| panic!("t = {t} s: {e}"));
    }
}

/// The first model stays a gas with a few isolated resting grains
/// (docs/model.md, "Known limits"): the check tells the two apart.
#[test]
fn the_first_model_shows_no_clusters() {
    let views = top_views("aranson2000-fig5-first-model.toml", &[1.0]);
    assert!(shows_clusters_and_gas(&views[0], 3000).is_err());
    assert_eq!(views[0].clusters, 0);
}
