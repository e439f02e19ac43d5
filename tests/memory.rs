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
fn neighbour_lists_of_a_dense_gas_take_under_300_bytes_per_grain() {
    // Elastic hard spheres at packing fraction 0.45 in a periodic box: the
    // engine finds pairs by neighbour lists, the longest of which sets the
    // slots every grain holds.
    let sim = edgran::perf::hard_sphere_box(20000, 0.45).unwrap();
    let bytes = sim.bytes_per_grain();
    eprintln!("dense periodic: {bytes:.1} bytes per grain");
    assert!(bytes < 300.0, "dense periodic: {bytes} bytes per grain");
}
