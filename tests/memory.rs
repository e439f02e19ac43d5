//! Memory per grain stays under the 300 bytes the design allows (issue 3).

use edgran::engine::Simulation;
use std::path::Path;

#[test]
fn engine_tables_take_under_300_bytes_per_grain() {
    for (walls, init, gap) in [("plates", "gas", 1.5e-3), ("periodic", "lattice", 2e-3)] {
        let text = format!(
            "[cell]\ngap = {gap:?}\nsize = [7e-3, 7e-3]\nwalls = \"{walls}\"\n\
             [physics]\ngravity = 0.0\n\
             [grains]\ncount = 20000\nradius = 17.5e-6\ndensity = 8960.0\ninit = \"{init}\"\nspeed = 0.1\n\
             [screening]\nenabled = {}\n[run]\nduration = 1.0\n",
            walls == "plates"
        );
        let scene = edgran::scene::from_toml_str(&text, "memory", Path::new("."), &[]).unwrap();
        let sim = Simulation::new(&scene).unwrap();
        let bytes = sim.bytes_per_grain();
        eprintln!("{walls}: {bytes:.1} bytes per grain");
        assert!(bytes < 300.0, "{walls}: {bytes} bytes per grain");
    }
}

#[test]
fn the_threshold_scatter_counts_one_offset_per_grain() {
    // `screening.threshold_scatter` keeps one f64 offset per grain: the
    // memory per grain is that of the same scene without it plus 8 bytes,
    // and still under 300.
    let bytes = |scatter: f64| {
        let text = format!(
            "[cell]\ngap = 1.5e-3\nsize = [7e-3, 7e-3]\n\
             [grains]\ncount = 3000\nradius = 17.5e-6\ndensity = 8960.0\ninit = \"gas\"\nspeed = 0.1\n\
             [screening]\nenabled = true\nthreshold_scatter = {scatter:?}\n[run]\nduration = 1.0\n"
        );
        let scene = edgran::scene::from_toml_str(&text, "memory", Path::new("."), &[]).unwrap();
        Simulation::new(&scene).unwrap().bytes_per_grain()
    };
    let (off, on) = (bytes(0.0), bytes(0.01));
    assert_eq!(on - off, 8.0, "{off} -> {on} bytes per grain");
    assert!(on < 300.0, "{on} bytes per grain");
}

#[test]
fn neighbour_lists_of_a_dense_gas_take_under_300_bytes_per_grain() {
    // Elastic hard spheres at packing fraction 0.45 in a periodic box: the
    // engine finds pairs by neighbour lists, the longest of which sets the
    // slots every grain holds.
    let sim = edgran::experiments::perf::hard_sphere_box(20000, 0.45).unwrap();
    let bytes = sim.bytes_per_grain();
    eprintln!("dense periodic: {bytes:.1} bytes per grain");
    assert!(bytes < 300.0, "dense periodic: {bytes} bytes per grain");
}

#[test]
fn neighbour_lists_stay_under_300_bytes_per_grain_during_a_run() {
    // The lists change as the grains move: a list that outgrows its room
    // takes room from the lists around it. Run elastic hard spheres until
    // every list has been rebuilt five times on average, at the packing
    // fractions of the scaling bench, and look at the memory now and then.
    for eta in [0.45, 0.26] {
        let n = 10_000;
        let mut sim = edgran::experiments::perf::hard_sphere_box(n, eta).unwrap();
        let mut most: f64 = 0.0;
        while sim.counters().list_rebuilds < 5 * n as u64 {
            edgran::experiments::perf::advance(
                &mut sim,
                10_000,
                &mut edgran::model::events::NoOutput,
            )
            .unwrap();
            most = most.max(sim.bytes_per_grain());
        }
        eprintln!("eta = {eta}: at most {most:.1} bytes per grain during the run");
        assert!(most < 300.0, "eta = {eta}: {most} bytes per grain");
    }
}
