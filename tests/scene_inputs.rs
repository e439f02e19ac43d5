//! Scene files: every scene in `tests/inputs/good` loads and places its
//! grains; every scene in `tests/inputs/bad` fails with the message its first
//! line announces (`# error: <substring>`). Also `--set` overrides and the
//! reproducibility of random placement.

use edgran::error::Error;
use edgran::scene::{self, GrainInit, Init, Scene, Walls};
use std::path::{Path, PathBuf};

mod common;

fn inputs(folder: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("inputs")
        .join(folder)
}

/// The `.toml` files of a folder of `tests/inputs`, sorted.
fn scenes(folder: &str) -> Vec<PathBuf> {
    toml_files(&inputs(folder))
}

/// The `.toml` files of `dir`, sorted.
fn toml_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

/// Distance with minimum images on the periodic axes of `scene`.
fn distance(scene: &Scene, a: &GrainInit, b: &GrainInit) -> f64 {
    let len = [scene.cell.size[0], scene.cell.size[1], scene.cell.gap];
    let periodic = [true, true, scene.cell.walls == Walls::Periodic];
    let mut d2 = 0.0;
    for k in 0..3 {
        let mut d = a.position[k] - b.position[k];
        if periodic[k] {
            d -= len[k] * (d / len[k]).round();
        }
        d2 += d * d;
    }
    d2.sqrt()
}

/// Checks count, cell bounds and (by brute force) non-overlap.
fn check_grains(path: &Path, scene: &Scene, grains: &[GrainInit]) -> Vec<String> {
    let name = path.display();
    let mut problems = Vec::new();
    // `grains.count` counts the main species; `[[grains.species]]` add theirs.
    if let Some(main) = scene.grains.count {
        let count = main + scene.grains.species.iter().map(|s| s.count).sum::<usize>();
        let big = grains
            .iter()
            .filter(|g| g.radius != scene.grains.radius)
            .count();
        let want_big: usize = scene
            .grains
            .species
            .iter()
            .filter(|s| s.radius != scene.grains.radius)
            .map(|s| s.count)
            .sum();
        if scene.grains.init != Init::File && big != want_big {
            problems.push(format!(
                "{name}: {big} grains of other species, expected {want_big}"
            ));
        }
        if grains.len() != count {
            problems.push(format!("{name}: {} grains, expected {count}", grains.len()));
        }
    }
    if grains.is_empty() {
        problems.push(format!("{name}: no grains"));
    }
    let [lx, ly] = scene.cell.size;
    let h = scene.cell.gap;
    for (i, g) in grains.iter().enumerate() {
        let p = g.position;
        let in_z = match scene.cell.walls {
            Walls::Plates => p.z >= g.radius && p.z <= h - g.radius,
            Walls::Periodic => (0.0..h).contains(&p.z),
        };
        if !((0.0..lx).contains(&p.x) && (0.0..ly).contains(&p.y) && in_z) {
            problems.push(format!("{name}: grain {i} out of the cell: {p:?}"));
        }
        if !(g.velocity.iter().all(|v| v.is_finite()) && g.radius > 0.0 && g.density > 0.0) {
            problems.push(format!("{name}: grain {i} has bad numbers: {g:?}"));
        }
        if scene.grains.init == Init::Rest && (g.position.z != g.radius || g.velocity.norm() != 0.0)
        {
            problems.push(format!("{name}: grain {i} not at rest: {g:?}"));
        }
    }
    if grains.len() <= 5000 {
        for i in 0..grains.len() {
            for j in 0..i {
                let d = distance(scene, &grains[i], &grains[j]);
                if d < (grains[i].radius + grains[j].radius) * (1.0 - 1e-9) {
                    problems.push(format!("{name}: grains {i} and {j} overlap (distance {d})"));
                }
            }
        }
    }
    problems
}

#[test]
fn good_scenes_load_and_place() {
    let files = scenes("good");
    assert!(files.len() >= 6, "too few good scenes: {files:?}");
    let mut problems = Vec::new();
    let mut inits = Vec::new();
    for path in &files {
        let scene = match scene::load(path, &[]) {
            Ok(s) => s,
            Err(e) => {
                problems.push(format!("{}: does not load: {e}", path.display()));
                continue;
            }
        };
        inits.push(scene.grains.init);
        match scene.initial_grains() {
            Ok(grains) => problems.extend(check_grains(path, &scene, &grains)),
            Err(e) => problems.push(format!("{}: initial_grains failed: {e}", path.display())),
        }
    }
    for init in [Init::Rest, Init::Gas, Init::Lattice, Init::File] {
        if !inits.contains(&init) {
            problems.push(format!("no good scene uses init = {init:?}"));
        }
    }
    assert!(problems.is_empty(), "\n{}", problems.join("\n"));
}

/// The substring announced on the first line of a bad scene.
fn expected_error(path: &Path) -> String {
    let text = std::fs::read_to_string(path).expect("bad scene readable");
    let first = text.lines().next().unwrap_or("");
    first
        .strip_prefix("# error: ")
        .unwrap_or_else(|| panic!("{}: first line must be `# error: ...`", path.display()))
        .trim_end()
        .to_string()
}

#[test]
fn bad_scenes_fail_with_the_announced_message() {
    let files = scenes("bad");
    assert!(files.len() >= 40, "too few bad scenes: {}", files.len());
    let mut problems = Vec::new();
    for path in &files {
        let expected = expected_error(path);
        let result = scene::load(path, &[]).and_then(|s| s.initial_grains());
        match result {
            Ok(grains) => problems.push(format!(
                "{}: accepted ({} grains), expected an error containing {expected:?}",
                path.display(),
                grains.len()
            )),
            Err(e) => {
                let message = e.to_string();
                if !message.contains(&expected) {
                    problems.push(format!(
                        "{}:\n  expected: {expected}\n  got:      {message}",
                        path.display()
                    ));
                }
                if message.contains('\n') {
                    problems.push(format!("{}: multi-line message: {message}", path.display()));
                }
            }
        }
    }
    assert!(problems.is_empty(), "\n{}", problems.join("\n"));
}

/// Every bad CSV is used by a bad scene.
#[test]
fn every_bad_csv_is_referenced() {
    let dir = inputs("bad");
    let scenes_text: String = scenes("bad")
        .iter()
        .map(|p| std::fs::read_to_string(p).expect("readable"))
        .collect();
    for entry in std::fs::read_dir(&dir).expect("bad folder") {
        let path = entry.expect("entry").path();
        if path.extension().is_some_and(|e| e == "csv") {
            let name = path.file_name().and_then(|n| n.to_str()).expect("name");
            assert!(
                scenes_text.contains(&format!("file = \"{name}\"")),
                "{name} is used by no bad scene"
            );
        }
    }
}

const BASE: &str = r#"
[cell]
gap = 1e-3
size = [2e-3, 2e-3]

[grains]
count = 40
radius = 30e-6
density = 2500

[contact]
plate_restitution = 1

[run]
duration = 0.5
"#;

fn with_overrides(text: &str, overrides: &[&str]) -> edgran::error::Result<Scene> {
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    scene::from_toml_str(text, "test.toml", Path::new("."), &overrides)
}

fn error_of(text: &str, overrides: &[&str]) -> String {
    match with_overrides(text, overrides) {
        Ok(s) => panic!("accepted: {s:?}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn override_changes_values() {
    let s = with_overrides(
        BASE,
        &[
            "grains.count=7",
            "cell.size=[1e-3, 3e-3]",
            "cell.walls=periodic",
            "grains.init = \"gas\"",
            "physics.gravity=0",
            "run.seed=99",
            "screening.enabled=true",
            "contact.charge_exchange=conductor",
        ],
    )
    .expect("valid overrides");
    assert_eq!(s.grains.count, Some(7));
    assert_eq!(s.cell.size, [1e-3, 3e-3]);
    assert_eq!(s.cell.walls, Walls::Periodic);
    assert_eq!(s.grains.init, Init::Gas);
    assert_eq!(s.physics.gravity, 0.0);
    assert_eq!(s.run.seed, 99);
    assert!(s.screening.enabled);
    // Untouched keys keep file values and defaults.
    assert_eq!(s.grains.radius, 30e-6);
    assert_eq!(s.screening.full_neighbors, 6);
    // Later overrides win; integers are accepted for floats.
    let s = with_overrides(BASE, &["run.duration=2", "run.duration=3"]).expect("valid");
    assert_eq!(s.run.duration, 3.0);
}

#[test]
fn override_errors() {
    let e = error_of(BASE, &["grains.colour=red"]);
    assert!(e.contains("--set grains.colour: unknown key"), "{e}");
    let e = error_of(BASE, &["output.every=1"]);
    assert!(
        e.contains("--set output.every: unknown section `output`"),
        "{e}"
    );
    let e = error_of(BASE, &["grains.count=abc"]);
    assert!(e.contains("--set grains.count=abc: invalid type"), "{e}");
    let e = error_of(BASE, &["cell.walls=box"]);
    assert!(
        e.contains("--set cell.walls=box: unknown variant `box`"),
        "{e}"
    );
    let e = error_of(BASE, &["cell.size=[1e-3]"]);
    assert!(
        e.contains("--set cell.size=[1e-3]: invalid length 1"),
        "{e}"
    );
    for malformed in [
        "grains.count",
        "count=3",
        ".count=3",
        "grains.=3",
        "a.b.c=1",
    ] {
        let e = error_of(BASE, &[malformed]);
        assert!(e.contains("expected section.key=value"), "{malformed}: {e}");
    }
    // A good override before a bad one does not hide it.
    let e = error_of(BASE, &["grains.count=3", "grains.radius=big"]);
    assert!(e.contains("--set grains.radius=big: invalid type"), "{e}");
    // Validation still runs after overrides.
    let e = error_of(BASE, &["grains.radius=-1"]);
    assert!(e.contains("grains.radius: must be positive, got -1"), "{e}");
}

#[test]
fn override_fixes_bad_values() {
    // A value that fails validation.
    let bad = BASE.replace("radius = 30e-6", "radius = -1");
    assert!(with_overrides(&bad, &[]).is_err());
    let s = with_overrides(&bad, &["grains.radius=2e-5"]).expect("fixed");
    assert_eq!(s.grains.radius, 2e-5);
    // A value of the wrong type.
    let bad = BASE.replace("count = 40", "count = \"many\"");
    let e = error_of(&bad, &[]);
    assert!(e.contains("test.toml:7:9: invalid type"), "{e}");
    assert_eq!(
        with_overrides(&bad, &["grains.count=5"])
            .expect("fixed")
            .grains
            .count,
        Some(5)
    );
    // A wrong type the override does not touch keeps its position.
    let e = error_of(&bad, &["run.seed=5"]);
    assert!(e.contains("test.toml:7:9: invalid type"), "{e}");
    // A missing key.
    let bad = BASE.replace("duration = 0.5", "");
    let e = error_of(&bad, &[]);
    assert!(e.contains("missing field `duration`"), "{e}");
    let s = with_overrides(&bad, &["run.duration=4"]).expect("fixed");
    assert_eq!(s.run.duration, 4.0);
    // A missing section.
    let bad = BASE.replace("[run]\nduration = 0.5", "");
    let s = with_overrides(&bad, &["run.duration=4"]).expect("fixed");
    assert_eq!(s.run.duration, 4.0);
    // The Zeno stall, fixed by a settle speed.
    let zeno = BASE.replace("plate_restitution = 1", "plate_restitution = 0.5");
    assert!(error_of(&zeno, &[]).contains("Zeno"));
    with_overrides(&zeno, &["contact.settle_speed=1e-3"]).expect("fixed");
    // An unknown key in the file cannot be fixed and keeps its position.
    let bad = BASE.replace("density = 2500", "density = 2500\nshape = 1");
    let e = error_of(&bad, &["grains.count=3"]);
    assert!(e.contains("test.toml:10:1: unknown field `shape`"), "{e}");
}

#[test]
fn load_reads_files_and_overrides() {
    let path = inputs("good").join("minimal.toml");
    let s = scene::load(&path, &["grains.count=33".to_string()]).expect("loads");
    assert_eq!(s.grains.count, Some(33));
    assert_eq!(s.base_dir, inputs("good"));
    assert_eq!(s.initial_grains().expect("places").len(), 33);
    // Defaults of the optional sections.
    assert_eq!(s.physics.gravity, 9.81);
    assert_eq!(s.contact.plate_restitution, 1.0);
    assert_eq!(s.screening.min_factor, 0.5);
    assert_eq!(s.screening.reach, 0.1);
    assert_eq!(s.run.seed, 0);
    assert_eq!(s.cell.walls, Walls::Plates);
    assert_eq!(s.grains.init, Init::Rest);

    let missing = inputs("good").join("no_such_scene.toml");
    match scene::load(&missing, &[]) {
        Err(Error::Io { path, .. }) => assert_eq!(path, missing),
        other => panic!("expected Error::Io, got {other:?}"),
    }
}

#[test]
fn file_init_reads_columns_and_rest() {
    let path = inputs("good").join("file_init.toml");
    let s = scene::load(&path, &[]).expect("loads");
    let g = s.initial_grains().expect("reads");
    assert_eq!(g.len(), 5);
    // Columns in any order.
    assert_eq!(g[2].position.x, 9.9e-4);
    assert_eq!(g[2].velocity.x, 0.2);
    assert_eq!(g[2].velocity.z, -0.1);
    assert_eq!(g[2].radius, 40e-6);
    assert_eq!(g[1].charge, Some(1e-15));
    assert_eq!(g[2].density, 8960.0);
    // z = radius up to round-off with zero velocity: exactly at rest.
    assert_eq!(g[1].position.z, g[1].radius);
    assert_eq!(g[0].position.z, g[0].radius);

    let path = inputs("good").join("file_periodic.toml");
    let s = scene::load(&path, &[]).expect("loads");
    let g = s.initial_grains().expect("reads");
    assert_eq!(g.len(), 3);
    assert!(g.iter().all(|g| g.radius == 50e-6 && g.charge.is_none()));
}

fn positions(text: &str, overrides: &[&str]) -> Vec<[f64; 6]> {
    with_overrides(text, overrides)
        .expect("valid")
        .initial_grains()
        .expect("places")
        .iter()
        .map(|g| {
            [
                g.position.x,
                g.position.y,
                g.position.z,
                g.velocity.x,
                g.velocity.y,
                g.velocity.z,
            ]
        })
        .collect()
}

#[test]
fn placement_is_reproducible() {
    let gas = ["grains.init=gas", "grains.speed=0.3"];
    let periodic = [
        "grains.init=gas",
        "grains.speed=0.3",
        "cell.walls=periodic",
        "physics.gravity=0",
    ];
    let lattice = ["grains.init=lattice", "grains.speed=0.3", "grains.count=64"];
    for extra in [&[][..], &gas[..], &periodic[..], &lattice[..]] {
        let mut seeded = extra.to_vec();
        seeded.push("run.seed=1");
        let a = common::assert_repeatable(&format!("{extra:?}: placement"), |_| {
            positions(BASE, &seeded)
        });
        let mut other = extra.to_vec();
        other.push("run.seed=2");
        let c = positions(BASE, &other);
        assert_ne!(a, c, "{extra:?}: another seed, same grains");
    }
}

#[test]
fn random_velocities_have_the_asked_spread() {
    let scene = with_overrides(
        BASE,
        &[
            "grains.init=gas",
            "grains.speed=0.5",
            "grains.count=3000",
            "grains.radius=10e-6",
            "cell.walls=periodic",
            "physics.gravity=0",
        ],
    )
    .expect("valid");
    let g = scene.initial_grains().expect("places");
    let n = g.len() as f64;
    let mean = g.iter().map(|g| g.velocity).sum::<nalgebra::Vector3<f64>>() / n;
    assert!(mean.norm() < 1e-12, "periodic gas has momentum {mean:?}");
    let var = g.iter().map(|g| g.velocity.norm_squared()).sum::<f64>() / (3.0 * n);
    assert!(
        (var.sqrt() / 0.5 - 1.0).abs() < 0.05,
        "spread {}",
        var.sqrt()
    );
}

#[test]
fn lattice_fills_the_box() {
    // 4 n^3 grains on a cubic periodic box: an exact FCC lattice.
    let scene = with_overrides(
        BASE,
        &[
            "grains.init=lattice",
            "grains.count=256",
            "cell.size=[1e-3, 1e-3]",
            "cell.walls=periodic",
            "physics.gravity=0",
        ],
    )
    .expect("valid");
    let g = scene.initial_grains().expect("places");
    assert_eq!(g.len(), 256);
    // Nearest neighbours of every grain at c / sqrt 2, c = 1e-3 / 4.
    let nearest = 2.5e-4 / 2f64.sqrt();
    for a in &g {
        let d = g
            .iter()
            .filter(|b| *b != a)
            .map(|b| distance(&scene, a, b))
            .fold(f64::INFINITY, f64::min);
        assert!((d / nearest - 1.0).abs() < 1e-9, "nearest {d}");
        // A quarter cell off every face.
        for k in 0..3 {
            let frac = (a.position[k] / 1.25e-4).rem_euclid(1.0);
            assert!((frac - 0.5).abs() < 1e-9, "site {:?}", a.position);
        }
    }
}

#[test]
fn large_scene_places_quickly() {
    // O(N) placement: 10^5 grains in a few seconds even in debug builds.
    let start = std::time::Instant::now();
    let scene = with_overrides(
        BASE,
        &[
            "grains.count=100000",
            "grains.radius=5e-6",
            "cell.size=[3e-2, 3e-2]",
        ],
    )
    .expect("valid");
    let g = scene.initial_grains().expect("places");
    assert_eq!(g.len(), 100_000);
    assert!(start.elapsed().as_secs() < 60, "took {:?}", start.elapsed());
}

/// Every scene shipped in `data/scenes` loads and places its grains: its
/// relative init-file paths resolve and its grains lie in the cell without
/// overlapping.
#[test]
fn shipped_scenes_load_and_place() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data")
        .join("scenes");
    let files = toml_files(&dir);
    assert!(files.len() >= 10, "too few shipped scenes: {files:?}");
    let mut problems = Vec::new();
    for path in &files {
        match scene::load(path, &[]).and_then(|s| s.initial_grains().map(|g| (s, g))) {
            Ok((scene, grains)) => problems.extend(check_grains(path, &scene, &grains)),
            Err(e) => problems.push(format!("{}: {e}", path.display())),
        }
    }
    assert!(problems.is_empty(), "\n{}", problems.join("\n"));
}
