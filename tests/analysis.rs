//! Cluster analysis on constructed configurations, the state CSV and its
//! reload as an init file, the XYZ trajectory, power-law fits, pictures,
//! plots and the `clusters` / `coarsening` commands.

use edgran::analysis::{
    cluster_radius, cluster_turnover, find_clusters, fit_coarsening, fit_power_law,
    parse_series_csv, resting_neighbor_counts, state_clusters, summarize, PlaneDisk,
    HEXAGONAL_FRACTION,
};
use edgran::engine::Simulation;
use edgran::output::picture::PictureOptions;
use edgran::output::{
    append_xyz_frame, read_state_csv, write_coarsening_plot, write_top_view, GrainState, State,
};
use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Normal};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::PI;
use std::path::Path;
use std::process::Command;

mod common;
use common::{edgran, fails_with, ok, Scratch};

const A: f64 = 17.5e-6;
const BOX: [f64; 2] = [7e-3, 7e-3];
const REACH: f64 = 0.1;

fn disk(x: f64, y: f64) -> PlaneDisk {
    PlaneDisk { x, y, radius: A }
}

fn resting(x: f64, y: f64, a: f64) -> GrainState {
    GrainState {
        position: Vector3::new(x, y, a),
        velocity: Vector3::zeros(),
        radius: a,
        charge: 1e-16,
        resting: true,
    }
}

fn flier(x: f64, y: f64, z: f64) -> GrainState {
    GrainState {
        position: Vector3::new(x, y, z),
        velocity: Vector3::new(0.01, -0.02, 0.3),
        radius: A,
        charge: -2.5e-16,
        resting: false,
    }
}

/// Periodic distance between two points of the box.
fn periodic_distance(p: [f64; 2], q: [f64; 2], size: [f64; 2]) -> f64 {
    let mut d2 = 0.0;
    for k in 0..2 {
        let mut d = p[k] - q[k];
        d -= size[k] * (d / size[k]).round();
        d2 += d * d;
    }
    d2.sqrt()
}

/// Brute-force neighbour counts, O(N^2).
fn brute_counts(disks: &[PlaneDisk], size: [f64; 2], reach: f64) -> Vec<u32> {
    let mut count = vec![0; disks.len()];
    for i in 0..disks.len() {
        for j in 0..disks.len() {
            if i == j {
                continue;
            }
            let d = periodic_distance([disks[i].x, disks[i].y], [disks[j].x, disks[j].y], size);
            if d <= (disks[i].radius + disks[j].radius) * (1.0 + reach) {
                count[i] += 1;
            }
        }
    }
    count
}

#[test]
fn a_line_of_touching_grains_is_one_cluster() {
    let n = 25;
    let disks: Vec<PlaneDisk> = (0..n)
        .map(|k| disk(1e-3 + 2.0 * A * k as f64, 2e-3))
        .collect();
    let clusters = find_clusters(&disks, BOX, REACH);
    assert_eq!(clusters.len(), 1);
    assert_eq!(clusters[0].members, (0..n).collect::<Vec<_>>());
    let expected = (n as f64 * A * A * 2.0 * 3f64.sqrt() / PI).sqrt();
    assert!((clusters[0].radius - expected).abs() < 1e-12 * expected);
    let mid = 1e-3 + A * (n - 1) as f64;
    assert!(periodic_distance(clusters[0].centre, [mid, 2e-3], BOX) < 1e-12);
    let counts = resting_neighbor_counts(&disks, BOX, REACH);
    assert_eq!(counts[0], 1);
    assert_eq!(counts[n - 1], 1);
    assert!(counts[1..n - 1].iter().all(|&c| c == 2));
    // Gaps just beyond the reach split the line.
    let apart: Vec<PlaneDisk> = (0..n)
        .map(|k| disk(1e-3 + 2.0 * A * (1.0 + REACH) * 1.0001 * k as f64, 2e-3))
        .collect();
    assert_eq!(find_clusters(&apart, BOX, REACH).len(), n);
}

#[test]
fn a_ring_is_one_cluster_centred_on_its_centre() {
    let n = 12;
    let r0 = A / (PI / n as f64).sin();
    let c = [3.1e-3, 4.2e-3];
    let disks: Vec<PlaneDisk> = (0..n)
        .map(|k| {
            let phi = 2.0 * PI * k as f64 / n as f64;
            disk(c[0] + r0 * phi.cos(), c[1] + r0 * phi.sin())
        })
        .collect();
    let clusters = find_clusters(&disks, BOX, REACH);
    assert_eq!(clusters.len(), 1);
    assert_eq!(clusters[0].size(), n);
    assert!(periodic_distance(clusters[0].centre, c, BOX) < 1e-12);
    assert!(resting_neighbor_counts(&disks, BOX, REACH)
        .iter()
        .all(|&k| k == 2));
}

/// A hexagonal patch of `shells` rings around a centre, spacing `2a`.
fn hexagonal_patch(centre: [f64; 2], shells: i32) -> Vec<PlaneDisk> {
    let mut disks = Vec::new();
    for q in -shells..=shells {
        for r in -shells..=shells {
            if (q + r).abs() > shells {
                continue;
            }
            let x = 2.0 * A * (q as f64 + 0.5 * r as f64);
            let y = 2.0 * A * (3f64.sqrt() / 2.0) * r as f64;
            disks.push(disk(centre[0] + x, centre[1] + y));
        }
    }
    disks
}

#[test]
fn a_hexagonal_patch_has_the_radius_of_its_area() {
    let shells = 4;
    let disks = hexagonal_patch([2e-3, 2e-3], shells);
    let n = (1 + 3 * shells * (shells + 1)) as usize;
    assert_eq!(disks.len(), n);
    let clusters = find_clusters(&disks, BOX, REACH);
    assert_eq!(clusters.len(), 1);
    assert_eq!(clusters[0].size(), n);
    // A = n pi a^2 / (pi / (2 sqrt 3)) is the area of n hexagonal cells
    // of side 2a / sqrt 3: R = sqrt(A / pi).
    let cell_area = 2.0 * 3f64.sqrt() * A * A;
    let expected = (n as f64 * cell_area / PI).sqrt();
    assert!((clusters[0].radius - expected).abs() < 1e-12 * expected);
    assert!((cluster_radius(vec![A; n]) - expected).abs() < 1e-12 * expected);
    assert!((HEXAGONAL_FRACTION - PI / (2.0 * 3f64.sqrt())).abs() < 1e-15);
    assert!(periodic_distance(clusters[0].centre, [2e-3, 2e-3], BOX) < 1e-12);
    let counts = resting_neighbor_counts(&disks, BOX, REACH);
    assert_eq!(counts.iter().filter(|&&k| k == 6).count(), 1 + 3 * 3 * 4);
    assert_eq!(counts.iter().filter(|&&k| k == 3).count(), 6);
    let s = summarize(&clusters, 2);
    assert_eq!(
        (s.clusters, s.largest, s.in_clusters, s.resting),
        (1, n, n, n)
    );
    assert_eq!(s.mean_radius, clusters[0].radius);
}

#[test]
fn clusters_join_across_the_periodic_edges() {
    for size in [BOX, [10.0 * A, 12.0 * A], [4.5 * A, 4.5 * A]] {
        let [lx, ly] = size;
        // Four grains around the corner: one cluster centred on it.
        let corner = vec![
            disk(1.01 * A, 1.01 * A),
            disk(lx - 1.01 * A, 1.01 * A),
            disk(1.01 * A, ly - 1.01 * A),
            disk(lx - 1.01 * A, ly - 1.01 * A),
        ];
        let clusters = find_clusters(&corner, size, REACH);
        assert_eq!(clusters.len(), 1, "box {size:?}");
        assert!(periodic_distance(clusters[0].centre, [0.0, 0.0], size) < 1e-12 * lx);
        assert_eq!(
            resting_neighbor_counts(&corner, size, REACH),
            vec![2; 4],
            "box {size:?}"
        );
        if lx < 9.0 * A {
            continue;
        }
        // Two half lines across x = 0: one cluster.
        let y0 = 0.5 * ly;
        let line = vec![
            disk(lx - A, y0),
            disk(A, y0),
            disk(lx - 3.0 * A, y0),
            disk(3.0 * A, y0),
        ];
        let clusters = find_clusters(&line, size, REACH);
        assert_eq!(clusters.len(), 1, "box {size:?}");
        assert_eq!(clusters[0].size(), 4);
        let c = clusters[0].centre;
        assert!(
            periodic_distance(c, [0.0, y0], size) < 1e-12 * lx,
            "box {size:?}: centre {c:?}"
        );
        assert!((0.0..lx).contains(&c[0]) && (0.0..ly).contains(&c[1]));
    }
    // A patch straddling the edge equals the same patch inside the box.
    let inside = hexagonal_patch([3.5e-3, 3.5e-3], 3);
    let shifted: Vec<PlaneDisk> = inside
        .iter()
        .map(|d| disk((d.x + 3.5e-3) % BOX[0], (d.y + 3.5e-3) % BOX[1]))
        .collect();
    let a = find_clusters(&inside, BOX, REACH);
    let b = find_clusters(&shifted, BOX, REACH);
    assert_eq!((a.len(), b.len()), (1, 1));
    assert_eq!(a[0].size(), b[0].size());
    assert!(periodic_distance(b[0].centre, [0.0, 0.0], BOX) < 1e-12);
}

#[test]
fn isolated_grains_are_clusters_of_one_excluded_by_min_cluster() {
    let disks: Vec<PlaneDisk> = (0..50)
        .map(|k| disk(1e-4 + 1.3e-4 * k as f64, 1e-4 + 1.1e-4 * (k % 7) as f64))
        .collect();
    let clusters = find_clusters(&disks, BOX, REACH);
    assert_eq!(clusters.len(), 50);
    assert!(clusters.iter().all(|c| c.size() == 1));
    let s = summarize(&clusters, 2);
    assert_eq!(
        (s.clusters, s.largest, s.in_clusters, s.resting),
        (0, 0, 0, 50)
    );
    assert_eq!(s.mean_radius, 0.0);
    let s1 = summarize(&clusters, 1);
    assert_eq!((s1.clusters, s1.largest), (50, 1));
    let expected = A * (2.0 * 3f64.sqrt() / PI).sqrt();
    assert!((s1.mean_radius - expected).abs() < 1e-12 * expected);
}

#[test]
fn fliers_are_ignored_and_members_index_the_state() {
    let mut grains = vec![flier(1e-3, 1e-3, 5e-4)];
    for k in 0..5 {
        grains.push(resting(1e-3 + 2.0 * A * k as f64, 1e-3, A));
        // A flier right above each resting grain, and one between.
        grains.push(flier(1e-3 + 2.0 * A * k as f64, 1e-3, 3.0 * A));
    }
    grains.push(resting(5e-3, 5e-3, A));
    let state = State {
        time: 1.0,
        field: 2e5,
        cell: [BOX[0], BOX[1], 1.5e-3],
        grains,
    };
    let clusters = state_clusters(&state, REACH);
    assert_eq!(clusters.len(), 2);
    assert_eq!(clusters[0].members, vec![1, 3, 5, 7, 9]);
    assert_eq!(clusters[1].members, vec![11]);
    let s = summarize(&clusters, 2);
    assert_eq!((s.clusters, s.largest, s.resting), (1, 5, 6));
}

#[test]
fn the_cell_grid_matches_brute_force() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    for (size, n, reach) in [
        (BOX, 2000, 0.1),
        ([1e-3, 2e-3], 400, 1.0),
        ([2e-4, 2e-4], 30, 0.5),
    ] {
        let disks: Vec<PlaneDisk> = (0..n)
            .map(|_| PlaneDisk {
                x: rng.random::<f64>() * size[0],
                y: rng.random::<f64>() * size[1],
                radius: A * (0.5 + rng.random::<f64>()),
            })
            .collect();
        let counts = resting_neighbor_counts(&disks, size, reach);
        assert_eq!(counts, brute_counts(&disks, size, reach));
        let clusters = find_clusters(&disks, size, reach);
        assert_eq!(clusters.iter().map(|c| c.size()).sum::<usize>(), n);
        assert!(clusters.windows(2).all(|w| w[0].size() >= w[1].size()));
    }
}

fn sample_state() -> State {
    let mut grains = Vec::new();
    for k in 0..6 {
        grains.push(resting(1e-3 + 2.0 * A * k as f64, 2e-3, A));
    }
    grains.push(resting(3e-3, 3e-3, 2.0 * A));
    grains.push(flier(0.1 / 3.0 * 1e-3, 6.9e-3, 7.3e-4));
    grains.push(flier(5e-3, 1e-4, A + 1e-9));
    grains.push(GrainState {
        position: Vector3::new(4e-3, 4e-3, 1.5e-3 - A),
        velocity: Vector3::new(1e-7, 0.0, -1.234_567_890_123e-2),
        radius: A,
        charge: 0.0,
        resting: false,
    });
    State {
        time: 1.234_567_890_123,
        field: -1.7e5,
        cell: [BOX[0], BOX[1], 1.5e-3],
        grains,
    }
}

#[test]
fn a_state_csv_reads_back_equal_and_loads_as_an_init_file() {
    let dir = Scratch::new("state");
    let state = sample_state();
    let path = dir.path("state.csv");
    state.write_csv_file(&path).expect("write");
    let back = State::read_csv_file(&path).expect("read");
    assert_eq!(back, state);
    let file = read_state_csv(&path).expect("read");
    assert_eq!(file.cell, Some(state.cell));

    // The scene loader takes it as an init file.
    let scene_text = format!(
        "[cell]\ngap = 1.5e-3\nsize = [7e-3, 7e-3]\n\n[grains]\nradius = 17.5e-6\ndensity = 8960\ninit = \"file\"\nfile = \"{}\"\n\n[run]\nduration = 0.01\n",
        path.display()
    );
    let scene =
        edgran::scene::from_toml_str(&scene_text, "continue.toml", dir.dir(), &[]).expect("scene");
    let init = scene.initial_grains().expect("init file");
    assert_eq!(init.len(), state.grains.len());
    for (g, s) in init.iter().zip(&state.grains) {
        assert_eq!(g.position, s.position);
        assert_eq!(g.velocity, s.velocity);
        assert_eq!(g.radius, s.radius);
        assert_eq!(g.charge, Some(s.charge));
    }
    // And a simulation built from it has the same state at t = 0.
    let sim = Simulation::new(&scene).expect("simulation");
    let again = State::from_simulation(&sim);
    assert_eq!(again.grains, state.grains);
    assert_eq!(again.cell, state.cell);
    assert_eq!(again.time, 0.0);
}

#[test]
fn a_state_file_without_header_needs_the_box() {
    let text = "x,y,z,vx,vy,vz,radius\n1e-3,1e-3,1.75e-5,0,0,0,1.75e-5\n";
    let f = edgran::output::state::parse_state_csv(text, Path::new("bare.csv")).expect("parse");
    assert_eq!(f.cell, None);
    assert!(f.grains[0].resting);
    assert_eq!(f.grains[0].charge, 0.0);
    assert!(f.into_state().is_none());
    let bad = "x,y,z,vx,vy,radius\n";
    let e = edgran::output::state::parse_state_csv(bad, Path::new("bad.csv")).unwrap_err();
    assert!(e.to_string().contains("missing column `vz`"), "{e}");
}

#[test]
fn xyz_frames_append() {
    let dir = Scratch::new("xyz");
    let path = dir.path("traj.xyz");
    let mut state = sample_state();
    append_xyz_frame(&path, &state).expect("frame 1");
    state.time = 2.0;
    append_xyz_frame(&path, &state).expect("frame 2");
    let text = std::fs::read_to_string(&path).expect("read");
    let lines: Vec<&str> = text.lines().collect();
    let n = state.grains.len();
    assert_eq!(lines.len(), 2 * (n + 2));
    assert_eq!(lines[0], n.to_string());
    assert!(lines[1].starts_with("Lattice=\"0.007 0.0 0.0 0.0 0.007 0.0 0.0 0.0 0.0015\" Properties=species:S:1:pos:R:3:velo:R:3:radius:R:1:charge:R:1:resting:I:1 Time=1.234567890123"));
    assert!(lines[n + 3].contains(" Time=2.0"));
    let first: Vec<&str> = lines[2].split(' ').collect();
    assert_eq!(first.len(), 10);
    assert_eq!((first[0], first[9]), ("R", "1"));
    let last: Vec<&str> = lines[n + 1].split(' ').collect();
    assert_eq!((last[0], last[9]), ("F", "0"));
    assert_eq!(last[6].parse::<f64>().unwrap(), -1.234_567_890_123e-2);
}

#[test]
fn power_law_fits_recover_known_exponents() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let noise = Normal::new(0.0f64, 0.05).unwrap();
    let mut covered = 0;
    let trials = 40;
    for _ in 0..trials {
        let t: Vec<f64> = (0..60).map(|k| 0.5 * 1.08f64.powi(k)).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&t| 300.0 * t.powf(-0.8) * noise.sample(&mut rng).exp())
            .collect();
        let f = fit_power_law(&t, &y, f64::NEG_INFINITY, f64::INFINITY).expect("fit");
        assert_eq!(f.points, 60);
        // The standard error is near 0.05 / sqrt(Sxx).
        let mx = t.iter().map(|t| t.ln()).sum::<f64>() / 60.0;
        let sxx: f64 = t.iter().map(|t| (t.ln() - mx).powi(2)).sum();
        let se = 0.05 / sxx.sqrt();
        assert!(f.exponent_error > 0.6 * se && f.exponent_error < 1.4 * se);
        assert!((f.exponent + 0.8).abs() < 4.0 * f.exponent_error);
        if (f.exponent + 0.8).abs() <= f.exponent_error {
            covered += 1;
        }
    }
    // One-sigma bars cover the truth about 68% of the time.
    assert!(
        (20..=36).contains(&covered),
        "covered {covered} of {trials}"
    );

    // Exact data: the exponent to round-off, zero error.
    let t: Vec<f64> = (1..20).map(|k| k as f64).collect();
    let y: Vec<f64> = t.iter().map(|t| 2e-4 * t.sqrt()).collect();
    let f = fit_power_law(&t, &y, 0.0, f64::INFINITY).unwrap();
    assert!((f.exponent - 0.5).abs() < 1e-12 && f.exponent_error < 1e-12);
    assert!((f.prefactor() - 2e-4).abs() < 1e-15);
    // The window.
    let f = fit_power_law(&t, &y, 3.0, 10.0).unwrap();
    assert_eq!((f.points, f.span), (8, [3.0, 10.0]));
    assert!(fit_power_law(&t, &y, 3.0, 3.5).is_none());
}

#[test]
fn coarsening_series_by_column_name_skipping_empty_rows() {
    let text = "# a run\nt,field,resting,clusters,largest,mean_radius,current\n\
        0,0,0,0,0,0,0\n\
        1,1,5,0,0,0,0\n\
        2,1,9,10,3,1e-4,0\n\
        4,1,9,5,3,1.4142135623730951e-4,0\n\
        8,1,9,2.5,3,2e-4,0\n";
    let s = parse_series_csv(text, "series.csv").expect("parse");
    assert_eq!(s.t, vec![0.0, 1.0, 2.0, 4.0, 8.0]);
    let fit = fit_coarsening(&s, f64::NEG_INFINITY, f64::INFINITY);
    let n = fit.clusters.unwrap();
    let r = fit.mean_radius.unwrap();
    assert_eq!((n.points, r.points), (3, 3));
    assert!((n.exponent + 1.0).abs() < 1e-12);
    assert!((r.exponent - 0.5).abs() < 1e-12);
    let e = parse_series_csv("t,clusters\n1,2\n", "x.csv").unwrap_err();
    assert!(e.to_string().contains("mean_radius"), "{e}");
}

/// Runs `edgran` with `args`, asserts success and returns its stdout.
fn edgran_stdout(args: &[&str]) -> String {
    String::from_utf8(ok(edgran(args))).expect("utf-8")
}

fn is_png(path: &Path) -> bool {
    let bytes = std::fs::read(path).expect("png");
    bytes.len() > 1000 && bytes.starts_with(b"\x89PNG\r\n\x1a\n")
}

fn is_svg(path: &Path) -> bool {
    let text = std::fs::read_to_string(path).expect("svg");
    text.contains("<svg") && text.trim_end().ends_with("</svg>")
}

#[test]
fn pictures_and_plots_are_written() {
    let dir = Scratch::new("pictures");
    let state = sample_state();
    let options = PictureOptions {
        width: 600,
        amplitude: Some(2.26e5),
        e1: Some(2.0569e5),
        title: Some("test".into()),
        clusters: None,
    };
    let png = dir.path("top.png");
    let svg = dir.path("top.svg");
    write_top_view(&state, &png, &options).expect("png");
    write_top_view(&state, &svg, &PictureOptions::default()).expect("svg");
    assert!(is_png(&png));
    assert!(is_svg(&svg));
    let svg_text = std::fs::read_to_string(&svg).unwrap();
    assert!(svg_text.matches("<circle").count() >= state.grains.len());
    assert!(svg_text.contains("t = 1.235 s"));
    assert!(write_top_view(&state, &dir.path("top.jpg"), &options).is_err());
    // Coloured clusters: the chain of six touching grains is one cluster
    // of its own colour, the big grain rests alone in black.
    let coloured = dir.path("coloured.svg");
    let with_clusters = PictureOptions {
        clusters: Some(edgran::output::ClusterColours {
            reach: 0.26,
            min_cluster: 2,
        }),
        ..PictureOptions::default()
    };
    write_top_view(&state, &coloured, &with_clusters).expect("svg");
    let text = std::fs::read_to_string(&coloured).unwrap();
    assert!(
        text.contains("1 cluster of &gt;= 2 grains (one colour each, reach 0.26): 6 grains; 1 other resting (black); 3 flying (open)")
            || text.contains("1 cluster of >= 2 grains (one colour each, reach 0.26): 6 grains; 1 other resting (black); 3 flying (open)"),
        "caption"
    );
    let fills: std::collections::BTreeSet<&str> = text
        .lines()
        .filter(|l| l.contains("<circle") && l.contains("fill=\"#"))
        .filter_map(|l| l.split("fill=\"").nth(1).map(|f| &f[..7]))
        .collect();
    assert_eq!(fills.len(), 2, "black and one cluster colour: {fills:?}");

    let t: Vec<f64> = (1..30).map(|k| k as f64 * 0.5).collect();
    let series = edgran::analysis::CoarseningSeries {
        clusters: t.iter().map(|t| 100.0 / t).collect(),
        mean_radius: t.iter().map(|t| 1e-4 * t.sqrt()).collect(),
        t,
    };
    let fit = fit_coarsening(&series, 2.0, 10.0);
    for name in ["coarsening.png", "coarsening.svg"] {
        let p = dir.path(name);
        write_coarsening_plot(&p, &series, &fit, [2.0, 10.0], "t (s)").expect("plot");
        assert!(if name.ends_with("png") {
            is_png(&p)
        } else {
            is_svg(&p)
        });
    }
}

#[test]
fn the_commands_print_tables_and_fits() {
    let dir = Scratch::new("commands");
    let state = sample_state();
    let path = dir.path("state.csv");
    state.write_csv_file(&path).unwrap();
    let text = edgran_stdout(&["clusters", path.to_str().unwrap()]);
    let rows: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(rows[0], "id,size,radius,x,y");
    assert_eq!(rows.len(), 2, "{text}");
    assert!(rows[1].starts_with("1,6,"));
    assert!(text.contains("clusters of at least 2 grains: 1;"), "{text}");
    // --min-cluster 1 lists the big grain too; a bare file needs --box.
    let out = Command::new(env!("CARGO_BIN_EXE_edgran"))
        .args(["clusters", path.to_str().unwrap(), "--min-cluster", "1"])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("\n2,1,"), "{text}");
    assert!(text.contains("clusters of at least 1 grain: 2;"), "{text}");
    let bare = dir.path("bare.csv");
    std::fs::write(
        &bare,
        "x,y,z,vx,vy,vz,radius\n1e-3,1e-3,1.75e-5,0,0,0,1.75e-5\n",
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_edgran"))
        .args(["clusters", bare.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--box"));
    let out = Command::new(env!("CARGO_BIN_EXE_edgran"))
        .args(["clusters", bare.to_str().unwrap(), "--box", "2e-3,2e-3"])
        .output()
        .unwrap();
    assert!(out.status.success());
    // One grain, in the singular.
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains(" s, 1 grain, 1 resting;"), "{text}");
    assert!(text.contains("0 of 1 resting grain in them"), "{text}");

    let series = dir.path("series.csv");
    let mut csv = String::from("t,clusters,mean_radius\n");
    for k in 1..=20 {
        let t = k as f64;
        csv.push_str(&format!("{t},{},{}\n", 50.0 / t, 1e-4 * t.sqrt()));
    }
    std::fs::write(&series, csv).unwrap();
    let plot = dir.path("fit.svg");
    let text = edgran_stdout(&[
        "coarsening",
        series.to_str().unwrap(),
        "--from",
        "2",
        "--to",
        "15",
        "-o",
        plot.to_str().unwrap(),
    ]);
    assert!(text.contains("N(t)   ~ t^(-1.0000 +- 0.0000)"), "{text}");
    assert!(text.contains("<R>(t) ~ t^(0.5000 +- 0.0000)"), "{text}");
    assert!(text.contains("(14 points, t in [2.0, 15.0] s)"), "{text}");
    assert!(text.contains("fits over t in [2.0, 15.0] s ("), "{text}");
    // Without a window the fits are over all rows, with one bound over
    // the rows on its side.
    let all = edgran_stdout(&["coarsening", series.to_str().unwrap()]);
    assert!(all.contains("fits over all rows ("), "{all}");
    assert!(!all.contains("[-, -]"), "{all}");
    let after = edgran_stdout(&["coarsening", series.to_str().unwrap(), "--from", "2"]);
    assert!(after.contains("fits over t >= 2.0 s ("), "{after}");
    assert!(is_svg(&plot));

    // A quench at t = 40 s: N = 300 / (t - 40), <R> = 1e-4 (t - 40)^(1/2).
    // Counted from the run's start the laws are not power laws; counted
    // from the quench (--t0 40) they are, exactly.
    let quench = dir.path("quench.csv");
    let mut csv = String::from("t,clusters,mean_radius\n");
    for k in 0..=60 {
        let t = 40.0 + 10.0 * k as f64;
        let (n, r) = if k == 0 {
            (0.0, 0.0)
        } else {
            (300.0 / (t - 40.0), 1e-4 * (t - 40.0).sqrt())
        };
        csv.push_str(&format!("{t},{n},{r}\n"));
    }
    std::fs::write(&quench, csv).unwrap();
    let quench_arg = quench.to_str().unwrap();
    let fit_text = |extra: &[&str]| {
        let args: Vec<&str> = ["coarsening", quench_arg, "--from", "100"]
            .into_iter()
            .chain(extra.iter().copied())
            .collect();
        edgran_stdout(&args)
    };
    let from_quench = fit_text(&["--t0", "40", "-o", dir.path("quench.png").to_str().unwrap()]);
    assert!(
        from_quench.contains("N(t)   ~ t^(-1.0000 +- 0.0000)"),
        "{from_quench}"
    );
    assert!(
        from_quench.contains("<R>(t) ~ t^(0.5000 +- 0.0000)"),
        "{from_quench}"
    );
    assert!(
        from_quench.contains("(55 points, t in [60.0, 600.0] s)"),
        "{from_quench}"
    );
    assert!(
        from_quench.contains("t counted from 40.0 s"),
        "{from_quench}"
    );
    assert!(is_png(&dir.path("quench.png")));
    let start = fit_text(&[]);
    assert!(!start.contains("t^(-1.0000"), "{start}");
    fails_with(
        edgran(&["coarsening", quench_arg, "--t0", "nan"]),
        &["--t0"],
    );
}

/// Two states of six grains: a pair cluster loses a grain to the gas (its
/// partner stays, now alone), a flier lands on the edge of another pair.
fn turnover_states() -> (State, State) {
    let d = 2.0 * A;
    let state = |grains: Vec<GrainState>, time: f64| State {
        time,
        field: 0.0,
        cell: [BOX[0], BOX[1], 1.5e-3],
        grains,
    };
    let early = vec![
        resting(1e-3, 1e-3, A),
        resting(1e-3 + d, 1e-3, A),
        flier(2e-3, 2e-3, 0.5e-3),
        resting(5e-3, 5e-3, A),
        resting(3e-3, 3e-3, A),
        resting(3e-3 + d, 3e-3, A),
    ];
    let mut late = early.clone();
    late[0] = flier(1e-3, 1e-3, 0.2e-3);
    late[2] = resting(3e-3 + 2.0 * d, 3e-3, A);
    (state(early, 1.0), state(late, 10.0))
}

#[test]
fn cluster_turnover_counts_grains_between_clusters_and_gas() {
    let (early, late) = turnover_states();
    let t = cluster_turnover(&early, &late, REACH, 2);
    // Clusters {0, 1}, {4, 5} early; {2, 4, 5} late; 1 and 3 rest alone late.
    assert_eq!(t.early_in_clusters, 4);
    assert_eq!((t.stayed, t.resting_alone, t.left), (2, 1, 1));
    assert_eq!((t.late_in_clusters, t.arrived_from_gas), (3, 1));
    // With min_cluster 3 only the late triple counts.
    let t = cluster_turnover(&early, &late, REACH, 3);
    assert_eq!(
        (t.early_in_clusters, t.late_in_clusters, t.arrived_from_gas),
        (0, 3, 1)
    );

    let dir = Scratch::new("turnover");
    let (a, b) = (dir.path("early.csv"), dir.path("late.csv"));
    early.write_csv_file(&a).unwrap();
    late.write_csv_file(&b).unwrap();
    let clusters_since = |early: &Path| {
        Command::new(env!("CARGO_BIN_EXE_edgran"))
            .args(["clusters", b.to_str().unwrap(), "--since"])
            .arg(early)
            .output()
            .unwrap()
    };
    let out = clusters_since(&a);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("of 4 grains in clusters then, 2 are in clusters, 1 rests alone, 1 flies; of 3 grains in clusters now, 1 was flying then"),
        "{text}"
    );
    // States of different runs are refused, naming the option.
    let mut other = early.clone();
    other.grains.pop();
    let c = dir.path("other.csv");
    other.write_csv_file(&c).unwrap();
    let out = clusters_since(&c);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--since") && err.contains("not states of the same run"),
        "{err}"
    );
}

#[test]
fn coarsening_input_errors_are_labelled_input_and_name_the_file() {
    let dir = Scratch::new("coarsening-input");
    // An interaction table, not a time series: no `t` column.
    let bad = dir.path("int.csv");
    std::fs::write(&bad, "i,j,force\n0,1,2.5\n").unwrap();
    let bad = bad.to_str().unwrap();
    let input_error = |out: std::process::Output, needles: &[&str]| {
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(
            err.starts_with("error: input: "),
            "not labelled input:\n{err}"
        );
        fails_with(out, needles);
    };
    input_error(edgran(&["coarsening", bad]), &["int.csv: no column `t`"]);
    let text = dir.path("text.csv");
    std::fs::write(&text, "t,clusters,mean_radius\n1,two,1e-4\n").unwrap();
    input_error(
        edgran(&["coarsening", text.to_str().unwrap()]),
        &["text.csv: line 2", "not a number: `two`"],
    );
    let series = dir.path("series.csv");
    std::fs::write(&series, "t,clusters,mean_radius\n1,10,1e-4\n2,5,2e-4\n").unwrap();
    let series = series.to_str().unwrap();
    input_error(
        edgran(&["coarsening", series, "--from", "5", "--to", "2"]),
        &["series.csv: the fit window", "is empty"],
    );
    input_error(edgran(&["coarsening", series, "--t0", "inf"]), &["--t0"]);
}
