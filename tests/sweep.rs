//! `edgran sweep` and `edgran merge` on tiny scenes: reproducibility across
//! thread counts, shards merged into the unsharded file, the errors of bad
//! specifications and of bad shard files, and the lift-off threshold E1 of
//! docs/model.md seen in the gas fraction.

mod common;
use common::{assert_repeatable, edgran, fails_with, ok, Scratch};
use std::path::Path;

/// A few copper grains (a = 17.5 um) resting in a 2 x 2 mm cell of the
/// letter's gap, 50 Hz, rough plates so that seeds matter, screening off.
const SCENE: &str = r#"
[cell]
gap = 1.5e-3
size = [2e-3, 2e-3]

[field]
amplitude = 2.3e5
frequency = 50.0

[grains]
count = 12
radius = 17.5e-6
density = 8960.0

[contact]
plate_restitution = 0.5
plate_roughness = 0.3
settle_speed = 1e-3

[run]
duration = 0.1
seed = 7
sample_interval = 1e-3
"#;

/// A scratch folder holding `scene.toml` with [`SCENE`].
fn scratch(test: &str) -> Scratch {
    let dir = Scratch::new(test);
    std::fs::write(dir.path("scene.toml"), SCENE).expect("scene file");
    dir
}

/// The scratch scene's path as an argument.
fn scene_arg(dir: &Scratch) -> String {
    dir.path("scene.toml").display().to_string()
}

/// Runs a sweep of the scratch scene with `args`, writing `name`.
fn sweep(dir: &Scratch, name: &str, args: &[&str]) -> Vec<u8> {
    let out = dir.path(name);
    let mut all: Vec<String> = vec!["sweep".into(), scene_arg(dir)];
    all.extend(args.iter().map(|a| a.to_string()));
    all.extend(["-o".into(), out.display().to_string()]);
    ok(edgran(&all));
    std::fs::read(out).expect("results file")
}

/// The header and the rows (as fields) of a results file.
fn table(bytes: &[u8]) -> (Vec<String>, Vec<Vec<String>>) {
    let text = String::from_utf8(bytes.to_vec()).expect("UTF-8");
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<String> = lines
        .next()
        .expect("header")
        .split(',')
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

fn column(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

const GRID: [&str; 6] = [
    "--vary",
    "field.amplitude=2.2e5:2.6e5:3",
    "--vary",
    "field.frequency=40,60",
    "--seeds",
    "2",
];

#[test]
fn sweeps_are_reproducible_and_independent_of_threads() {
    let dir = scratch("repro");
    let two = assert_repeatable("sweep --jobs 2", |k| {
        let name = format!("two-{k}.csv");
        sweep(&dir, &name, &[&GRID[..], &["--jobs", "2"]].concat())
    });
    let one = sweep(&dir, "one.csv", &[&GRID[..], &["--jobs", "1"]].concat());
    assert_eq!(two, one, "--jobs 1 and --jobs 2 differ");

    let (header, rows) = table(&two);
    assert_eq!(
        header[..5],
        [
            "run",
            "replica",
            "seed",
            "field.amplitude",
            "field.frequency"
        ]
    );
    assert_eq!(rows.len(), 3 * 2 * 2);
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), header.len());
        assert_eq!(row[0], k.to_string(), "rows in run order");
        assert_eq!(row[1], (k % 2).to_string());
        // The first option varies slowest, seeds fastest.
        let amplitude: f64 = row[3].parse().unwrap();
        assert_eq!(amplitude, [2.2e5, 2.4e5, 2.6e5][k / 4]);
        assert_eq!(row[4], ["40", "60"][(k / 2) % 2]);
    }
    let mut seeds: Vec<&str> = rows.iter().map(|r| r[2].as_str()).collect();
    seeds.sort_unstable();
    seeds.dedup();
    assert_eq!(seeds.len(), rows.len(), "every run has its own seed");
    // Rough plates make the replicas of a point differ.
    let events = column(&header, "events");
    assert!(
        rows.chunks(2)
            .any(|pair| pair[0][events] != pair[1][events]),
        "replicas are identical: the seed is not used"
    );
}

#[test]
fn merged_shards_equal_the_unsharded_sweep() {
    let dir = scratch("shards");
    let whole = sweep(&dir, "whole.csv", &GRID);
    for n in [2usize, 5] {
        let mut files = Vec::new();
        for i in 0..n {
            let name = format!("shard-{i}-of-{n}.csv");
            let shard = format!("{i}/{n}");
            let bytes = sweep(&dir, &name, &[&GRID[..], &["--shard", &shard]].concat());
            // A shard holds the runs k with k % n == i.
            let (_, rows) = table(&bytes);
            let runs: Vec<usize> = rows.iter().map(|r| r[0].parse().unwrap()).collect();
            let expected: Vec<usize> = (0..12).filter(|k| k % n == i).collect();
            assert_eq!(runs, expected);
            files.push(dir.path(&name).display().to_string());
        }
        // Merge in reverse order: the order of the files does not matter.
        files.reverse();
        let merged = dir.path("merged.csv");
        let mut args = vec!["merge".to_string()];
        args.extend(files);
        args.extend(["-o".into(), merged.display().to_string()]);
        ok(edgran(&args));
        assert_eq!(std::fs::read(&merged).unwrap(), whole, "{n} shards");
    }
}

fn merge_args(files: &[&Path], out: &Path) -> Vec<String> {
    let mut args = vec!["merge".to_string()];
    args.extend(files.iter().map(|f| f.display().to_string()));
    args.extend(["-o".into(), out.display().to_string()]);
    args
}

#[test]
fn merge_rejects_missing_duplicate_and_foreign_runs() {
    let dir = scratch("merge");
    let short = ["--duration", "0.02"];
    sweep(
        &dir,
        "s0.csv",
        &[&GRID[..], &short, &["--shard", "0/2"]].concat(),
    );
    sweep(
        &dir,
        "s1.csv",
        &[&GRID[..], &short, &["--shard", "1/2"]].concat(),
    );
    let (s0, s1, out) = (dir.path("s0.csv"), dir.path("s1.csv"), dir.path("m.csv"));
    // Shard 1 is missing: run 1 is the first run none of the files holds.
    fails_with(
        edgran(&merge_args(&[&s0], &out)),
        &["run 1 is in none of", "s0.csv", "6 of 12 runs missing"],
    );
    // A shard given twice.
    fails_with(
        edgran(&merge_args(&[&s0, &s1, &s0], &out)),
        &["s0.csv: line 10: run 0 is also in", "s0.csv (line 10)"],
    );
    // A shard of another sweep (a different grid).
    let other = [
        "--vary",
        "field.amplitude=2.2e5:2.6e5:3",
        "--vary",
        "field.frequency=40,70",
        "--seeds",
        "2",
        "--duration",
        "0.02",
        "--shard",
        "1/2",
    ];
    sweep(&dir, "other.csv", &other);
    let foreign = dir.path("other.csv");
    fails_with(
        edgran(&merge_args(&[&s0, &foreign], &out)),
        &["other.csv: line 5: heading differs from", "s0.csv", "40,70"],
    );
    // A file cut in the middle of a row (a killed sweep).
    let text = std::fs::read_to_string(&s1).unwrap();
    let cut = dir.path("cut.csv");
    std::fs::write(&cut, &text[..text.len() - 3]).unwrap();
    fails_with(
        edgran(&merge_args(&[&s0, &cut], &out)),
        &["cut.csv: line 15", "incomplete"],
    );
    // Not a results file.
    fails_with(
        edgran(&merge_args(&[&s0, &dir.path("scene.toml")], &out)),
        &["scene.toml: line", "run,replica,seed"],
    );
    assert!(!out.exists(), "no merged file after an error");
}

#[test]
fn bad_specifications_fail_before_any_run() {
    let dir = scratch("bad");
    let out = dir.path("r.csv");
    let run = |args: &[&str]| {
        let mut all: Vec<String> = vec!["sweep".into(), scene_arg(&dir)];
        all.extend(args.iter().map(|a| a.to_string()));
        all.extend(["-o".into(), out.display().to_string()]);
        edgran(&all)
    };
    let cases: [(&[&str], &[&str]); 12] = [
        (
            &["--vary", "field.amplitud=1:2:3"],
            &["--vary field.amplitud", "unknown key", "amplitude"],
        ),
        (
            &["--vary", "fields.amplitude=1:2:3"],
            &["--vary fields.amplitude", "unknown section"],
        ),
        (
            &["--vary", "field.amplitude=1:2:0"],
            &["field.amplitude=1:2:0", "N must be at least 1"],
        ),
        (
            &["--vary", "field.amplitude=3e5:2e5:4"],
            &["field.amplitude=3e5:2e5:4", "A must be less than B"],
        ),
        (
            &["--vary", "field.amplitude=2e5:3e5"],
            &["A:B:N, got 2 fields"],
        ),
        (
            &["--vary", "field.amplitude=abc:3e5:2"],
            &["A is not a number: `abc`"],
        ),
        (&["--vary", "field.amplitude"], &["expected section.key="]),
        (
            &["--vary", "field.frequency=50,-10"],
            &[
                "--vary field.frequency=-10",
                "field.frequency: must be >= 0",
            ],
        ),
        (
            &["--vary", "grains.count=10,abc"],
            &["--vary grains.count=abc", "invalid type"],
        ),
        (
            &[
                "--vary",
                "run.duration=0.1,0.01",
                "--set",
                "run.sample_interval=0.012",
            ],
            &[
                "--vary run.duration=0.01",
                "run.sample_interval: 0.012 s leaves no gas-fraction sample",
            ],
        ),
        (
            &["--vary", "field.frequency=40", "--seeds", "0"],
            &["--seeds: must be at least 1"],
        ),
        (
            &["--vary", "field.frequency=40", "--shard", "2/2"],
            &["--shard 2/2", "0..1"],
        ),
    ];
    for (args, needles) in cases {
        fails_with(run(args), needles);
        assert!(!out.exists(), "{args:?}: a results file was started");
    }
    // Usage errors exit with 2.
    assert_eq!(run(&["--jobs", "0"]).status.code(), Some(2));
}

#[test]
fn a_failing_run_leaves_the_rows_before_it() {
    let dir = scratch("fail");
    let out = dir.path("r.csv");
    // 100000 grains do not fit on the plate: run 2 fails when it places them.
    let args = [
        "sweep".to_string(),
        scene_arg(&dir),
        "--vary".into(),
        "grains.count=3,100000".into(),
        "--seeds".into(),
        "2".into(),
        "--duration".into(),
        "0.02".into(),
        "--jobs".into(),
        "1".into(),
        "-o".into(),
        out.display().to_string(),
    ];
    fails_with(
        edgran(&args),
        &["run 2 (grains.count=100000, run.seed=", "cannot place"],
    );
    let (_, rows) = table(&std::fs::read(&out).unwrap());
    assert_eq!(rows.len(), 2, "runs 0 and 1 are written");
}

#[test]
fn the_gas_appears_above_the_liftoff_field() {
    let dir = scratch("e1");
    let e1 = common::e1();
    assert!((e1 / 2.0569e5 - 1.0).abs() < 1e-4, "E1 = {e1}");
    let ratios = [0.8, 0.95, 0.99, 1.01, 1.05, 1.2];
    let amplitudes: Vec<String> = ratios.iter().map(|r| format!("{:?}", r * e1)).collect();
    let vary = format!("field.amplitude={}", amplitudes.join(","));
    let bytes = sweep(
        &dir,
        "e1.csv",
        &[
            "--vary",
            &vary,
            "--seeds",
            "2",
            "--set",
            "screening.enabled=false",
        ],
    );
    let (header, rows) = table(&bytes);
    let gas = column(&header, "gas_fraction");
    let events = column(&header, "events");
    for (k, row) in rows.iter().enumerate() {
        let ratio = ratios[k / 2];
        let fraction: f64 = row[gas].parse().unwrap();
        assert!((0.0..=1.0).contains(&fraction));
        if ratio < 1.0 {
            // Below E1 no grain can leave the plate: nothing happens at all.
            assert_eq!(fraction, 0.0, "E0 = {ratio} E1");
            assert_eq!(row[events], "0", "E0 = {ratio} E1");
        } else {
            assert!(fraction > 0.0, "E0 = {ratio} E1: no gas");
        }
    }
    // More field, more gas: at 1.2 E1 grains leave earlier in each half
    // period and fly longer than at 1.01 E1.
    let mean = |ratio_index: usize| -> f64 {
        rows[2 * ratio_index..2 * ratio_index + 2]
            .iter()
            .map(|r| r[gas].parse::<f64>().unwrap())
            .sum::<f64>()
            / 2.0
    };
    assert!(mean(5) > mean(3), "{} <= {}", mean(5), mean(3));
}

/// A stand-in for `sbatch` that runs each job at once, in submission
/// order: the tasks of `--array=0-M` one after the other with the variables
/// Slurm sets, a `--wrap` command with `bash -c`. It prints a job id.
const FAKE_SBATCH: &str = r#"#!/usr/bin/env bash
set -eu
array= wrap= script=
for a in "$@"; do
    case $a in
        --array=*) array=${a#--array=} ;;
        --wrap=*) wrap=${a#--wrap=} ;;
        --*) ;;
        *) script=$a ;;
    esac
done
if [[ -n $wrap ]]; then
    bash -c "$wrap" >&2
    echo 2
    exit 0
fi
max=${array#0-}
for i in $(seq 0 "$max"); do
    SLURM_ARRAY_TASK_ID=$i SLURM_ARRAY_TASK_MIN=0 SLURM_ARRAY_TASK_MAX=$max \
        SLURM_ARRAY_TASK_COUNT=$((max + 1)) SLURM_CPUS_PER_TASK=2 bash "$script" >&2
done
echo 1
"#;

#[cfg(unix)]
#[test]
fn the_slurm_script_gives_the_unsharded_sweep() {
    let dir = scratch("slurm");
    let short = ["--duration", "0.02"];
    let whole = sweep(&dir, "whole.csv", &[&GRID[..], &short].concat());
    let bin = dir.path("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let sbatch = bin.join("sbatch");
    std::fs::write(&sbatch, FAKE_SBATCH).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&sbatch, std::fs::Permissions::from_mode(0o755)).unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let out = dir.path("results");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/slurm-sweep.sh");
    let status = std::process::Command::new("bash")
        .arg(&script)
        .arg("submit")
        .env("PATH", path)
        .env("SCENE", scene_arg(&dir))
        .env("SWEEP_ARGS", [&GRID[..], &short].concat().join(" "))
        .env("SHARDS", "3")
        .env("OUT", &out)
        .env("EDGRAN", env!("CARGO_BIN_EXE_edgran"))
        .output()
        .expect("bash runs");
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    for i in 0..3 {
        assert!(out.join(format!("shard-{i}.csv")).exists());
    }
    assert_eq!(std::fs::read(out.join("sweep.csv")).unwrap(), whole);
}

/// The steady current of the DC shuttle of docs/model.md ("Exact checks"): one
/// grain of radius `a` between plates `h` apart, restitution `e` at both,
/// in a constant field `e0`. The grain carries `q = kq a^2 E0` up and `-q`
/// down, so each top hit delivers `2q`; the period-2 orbit has rebound
/// speeds `u` (bottom) and `w` (top) with `w^2 = e^2 (u^2 + 2 up L)`,
/// `u^2 = e^2 (w^2 + 2 down L)`, `L = h - 2a`.
fn dc_shuttle_current(e0: f64, e: f64) -> f64 {
    let (eps0, g, a, rho, h): (f64, f64, f64, f64, f64) =
        (8.854_187_812_8e-12, 9.81, 17.5e-6, 8960.0, 1.5e-3);
    let kq = 2.0 * std::f64::consts::PI.powi(3) / 3.0 * eps0;
    let m = 4.0 / 3.0 * std::f64::consts::PI * a.powi(3) * rho;
    let q = kq * a * a * e0;
    let (up, down) = (q * e0 / m - g, q * e0 / m + g);
    let l = h - 2.0 * a;
    let e2 = e * e;
    let u = (2.0 * e2 * l * (down + e2 * up) / (1.0 - e2 * e2)).sqrt();
    let w = (2.0 * e2 * l * (up + e2 * down) / (1.0 - e2 * e2)).sqrt();
    // Time over `l` from speed `v0` at constant acceleration `acc`.
    let flight = |v0: f64, acc: f64| 2.0 * l / (v0 + (v0 * v0 + 2.0 * acc * l).sqrt());
    2.0 * q / (flight(u, up) + flight(w, down))
}

#[test]
fn the_current_column_is_the_dc_shuttle_current() {
    let dir = scratch("dc");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/dc-shuttle.toml");
    let out = dir.path("dc.csv");
    ok(edgran(&[
        "sweep",
        scene.to_str().unwrap(),
        "--vary",
        "field.amplitude=3e5,4.1138e5,6e5",
        "--vary",
        "contact.plate_restitution=0.5,0.8",
        "-o",
        out.to_str().unwrap(),
    ]));
    let (header, rows) = table(&std::fs::read(&out).unwrap());
    let (current, gas, collisions) = (
        column(&header, "current"),
        column(&header, "current") - 3,
        column(&header, "collisions_per_grain_per_second"),
    );
    assert_eq!(header[gas], "gas_fraction");
    assert_eq!(rows.len(), 6);
    for row in &rows {
        let e0: f64 = row[3].parse().unwrap();
        let e: f64 = row[4].parse().unwrap();
        let want = dc_shuttle_current(e0, e);
        let got: f64 = row[current].parse().unwrap();
        // The 1 s window holds about 100 periods: the top hits counted in
        // it are the steady ones within one hit.
        assert!(
            (got / want - 1.0).abs() < 0.02,
            "E0 = {e0}, e = {e}: current {got} A, closed form {want} A"
        );
        // Above E1 in DC the grain never rests.
        assert_eq!(row[gas], "1.0");
        assert_eq!(row[collisions], "0.0");
    }
}

/// Runs a sweep of the scratch scene with `args` and returns its stderr.
fn sweep_stderr(dir: &Scratch, name: &str, args: &[&str]) -> String {
    let out = dir.path(name);
    let mut all: Vec<String> = vec!["sweep".into(), scene_arg(dir)];
    all.extend(args.iter().map(|a| a.to_string()));
    all.extend(["-o".into(), out.display().to_string()]);
    let run = edgran(&all);
    let text = common::stderr(&run);
    ok(run);
    text
}

#[test]
fn the_report_names_a_shard_only_when_sharded() {
    let dir = scratch("report");
    let args = ["--vary", "grains.count=2,3", "--duration", "0.002"];
    let whole = sweep_stderr(&dir, "whole.csv", &args);
    assert!(whole.contains("wrote 2 of 2 runs to "), "{whole}");
    assert!(!whole.contains("shard"), "{whole}");
    let shard = sweep_stderr(
        &dir,
        "shard.csv",
        &[&args[..], &["--shard", "1/2"]].concat(),
    );
    assert!(
        shard.contains("wrote 1 of 1 run (shard 1/2 of a sweep of 2 runs) to "),
        "{shard}"
    );
}

#[test]
fn grid_values_print_as_the_decimals_given() {
    let dir = scratch("decimals");
    let bytes = sweep(
        &dir,
        "r.csv",
        &[
            "--vary",
            "contact.plate_restitution=0.1:0.9:9",
            "--duration",
            "0.002",
        ],
    );
    let (header, rows) = table(&bytes);
    let e = column(&header, "contact.plate_restitution");
    let values: Vec<&str> = rows.iter().map(|r| r[e].as_str()).collect();
    assert_eq!(
        values,
        ["0.1", "0.2", "0.3", "0.4", "0.5", "0.6", "0.7", "0.8", "0.9"]
    );
}
