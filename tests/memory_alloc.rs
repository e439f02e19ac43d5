//! Memory per grain measured from the allocator, not from the engine's own
//! count (`Simulation::bytes_per_grain`, which adds up the lengths of the
//! tables it knows of).
//!
//! The library installs the program's one global allocator
//! (`huge_pages::HugePageAllocator`), so a test cannot install a counting
//! one of its own. That allocator hands every block to the system
//! allocator, so this test asks the system allocator itself (glibc's
//! `mallinfo2`) how many bytes it has handed out and not got back: the
//! bytes in use in its arenas plus those in blocks it mapped directly.
//! That is the real cost, block headers, spare capacity of growing tables
//! and everything the engine does not count included.
//!
//! One test in its own binary, so that no other test allocates meanwhile.

#![cfg(all(target_os = "linux", target_env = "gnu"))]

use edgran::engine::Simulation;
use std::path::Path;

/// The project's design bound, bytes per grain (issue 3).
const BOUND: f64 = 300.0;

/// Bytes the system allocator has handed out and not got back.
fn in_use() -> f64 {
    // SAFETY: mallinfo2 only reads the allocator's statistics.
    let info = unsafe { libc::mallinfo2() };
    (info.uordblks + info.hblkhd) as f64
}

/// The scene of `tests/memory.rs` with `n` grains: a gas between plates
/// with screening, or a lattice in a periodic box.
fn scene(walls: &str, n: usize) -> edgran::scene::Scene {
    let (init, gap) = if walls == "plates" {
        ("gas", 1.5e-3)
    } else {
        ("lattice", 2e-3)
    };
    // The same number density as the 20000 grains in 7 x 7 mm.
    let side = 7e-3 * (n as f64 / 20000.0).sqrt();
    let text = format!(
        "[cell]\ngap = {gap:?}\nsize = [{side:?}, {side:?}]\nwalls = \"{walls}\"\n\
         [physics]\ngravity = 0.0\n\
         [grains]\ncount = {n}\nradius = 17.5e-6\ndensity = 8960.0\ninit = \"{init}\"\nspeed = 0.1\n\
         [screening]\nenabled = {}\n[run]\nduration = 1.0\n",
        walls == "plates"
    );
    edgran::scene::from_toml_str(&text, "memory", Path::new("."), &[]).unwrap()
}

/// The letter's cell with every table of its condensed workload
/// (`benches/scenes/letter-condensed.toml`): `n` grains resting on the
/// plate of a cell of the same coverage, the dipole kernel of range 8,
/// threshold scatter and image-force zones.
fn condensed_scene(n: usize) -> edgran::scene::Scene {
    let side = 7e-3 * (n as f64 / 3000.0).sqrt();
    let text = format!(
        "[cell]\ngap = 1.5e-3\nsize = [{side:?}, {side:?}]\n\
         [grains]\ncount = {n}\nradius = 17.5e-6\ndensity = 8960.0\ninit = \"rest\"\n\
         [field]\namplitude = 2.221452e5\nfrequency = 40.0\n\
         [screening]\nenabled = true\nkernel = \"dipole\"\nkernel_range = 8.0\n\
         threshold_scatter = 0.01\nreach = 0.3\n\
         [image_force]\nenabled = true\n[run]\nduration = 1.0\n"
    );
    edgran::scene::from_toml_str(&text, "memory", Path::new("."), &[]).unwrap()
}

/// The bytes a simulation made by `build` holds once built, and its own
/// count per grain.
fn measure(build: impl FnOnce() -> Simulation) -> (f64, f64) {
    let before = in_use();
    let sim = build();
    let held = in_use() - before;
    let counted = sim.bytes_per_grain();
    drop(sim);
    (held, counted)
}

#[test]
fn real_allocations_per_grain_stay_under_the_bound_and_above_the_engines_count() {
    // For each system and a few N: the bytes held per grain are below
    // the bound; they are at least the engine's count (its tables are
    // among the blocks, with at least their length); and the marginal
    // cost of a grain, (held(N2) - held(N1)) / (N2 - N1), which leaves
    // out what does not grow with N, is below the bound too.
    allocator_statistics_see_a_block_of_known_size();
    let sizes = [5000usize, 10000, 20000];
    type Build = Box<dyn Fn(usize) -> Simulation>;
    let systems: [(&str, Build); 4] = [
        (
            "letter's cell, condensed (dipole kernel, scatter, zones)",
            Box::new(|n| Simulation::new(&condensed_scene(n)).unwrap()),
        ),
        (
            "plates gas",
            Box::new(|n| Simulation::new(&scene("plates", n)).unwrap()),
        ),
        (
            "periodic lattice",
            Box::new(|n| Simulation::new(&scene("periodic", n)).unwrap()),
        ),
        (
            "dense periodic (neighbour lists)",
            Box::new(|n| edgran::experiments::perf::hard_sphere_box(n, 0.45).unwrap()),
        ),
    ];
    for (name, build) in &systems {
        let mut held = Vec::new();
        for &n in &sizes {
            let (bytes, counted) = measure(|| build(n));
            let per_grain = bytes / n as f64;
            eprintln!(
                "{name}, N = {n}: {per_grain:.1} bytes per grain allocated, \
                 {counted:.1} counted by the engine"
            );
            assert!(
                per_grain < BOUND,
                "{name}, N = {n}: {per_grain} bytes per grain"
            );
            assert!(
                per_grain >= counted,
                "{name}, N = {n}: the engine counts {counted} bytes per grain, \
                 the allocator holds only {per_grain}"
            );
            held.push(bytes);
        }
        let (n1, n2) = (sizes[0] as f64, sizes[sizes.len() - 1] as f64);
        let marginal = (held[held.len() - 1] - held[0]) / (n2 - n1);
        eprintln!("{name}: {marginal:.1} bytes per added grain");
        assert!(marginal > 0.0 && marginal < BOUND, "{name}: {marginal}");
    }
}

/// The measure itself: a table of 10^6 u64 held is 8 MB more in use.
fn allocator_statistics_see_a_block_of_known_size() {
    let before = in_use();
    let table = vec![1u64; 1_000_000];
    let held = in_use() - before;
    assert_eq!(table.iter().sum::<u64>(), 1_000_000);
    // A block of 4 MiB or more is aligned to a huge page: up to 2 MiB of
    // alignment and a page of rounding ride along.
    assert!(
        (8e6..8e6 + 2.2e6).contains(&held),
        "8 MB table: {held} bytes in use"
    );
}
