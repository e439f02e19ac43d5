//! `edgran run --events`: compressed streams (`.gz`, `.zst`) hold the
//! plain stream's bytes, and `--kinds` / `--grains` keep exactly the rows
//! of the plain stream whose kind and grain were chosen, in order.

use std::io::Read;
use std::path::{Path, PathBuf};

mod common;
use common::{edgran, fails_with, ok, Scratch};

fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data/scenes")
        .join(name)
}

/// A 0.1 s run of the first Fig. 5 model (3000 grains: every kind but
/// `top` occurs) with the event stream to `events` and `extra` options.
fn run_with_events(events: &Path, extra: &[&str]) {
    let mut args = vec![
        "run".to_string(),
        scene("aranson2000-fig5-first-model.toml")
            .display()
            .to_string(),
        "--duration".into(),
        "0.1".into(),
        "--set".into(),
        "run.snapshots=[]".into(),
        "--events".into(),
        events.display().to_string(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    ok(edgran(&args));
}

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap()
}

#[test]
fn compressed_streams_decompress_to_the_plain_bytes() {
    let dir = Scratch::new("compressed");
    let plain = dir.path("e.csv");
    run_with_events(&plain, &[]);
    let plain = read(&plain);
    assert!(plain.len() > 100_000, "{} bytes", plain.len());

    let gz = dir.path("e.csv.gz");
    run_with_events(&gz, &[]);
    let gz = read(&gz);
    assert_eq!(&gz[..2], &[0x1f, 0x8b], "gzip magic");
    let mut back = Vec::new();
    flate2::read::GzDecoder::new(&gz[..])
        .read_to_end(&mut back)
        .unwrap();
    assert!(back == plain, "gzip stream differs from the plain one");

    let zst = dir.path("e.csv.zst");
    run_with_events(&zst, &[]);
    let zst = read(&zst);
    assert_eq!(&zst[..4], &[0x28, 0xb5, 0x2f, 0xfd], "zstd magic");
    let back = zstd::decode_all(&zst[..]).unwrap();
    assert!(back == plain, "zstd stream differs from the plain one");
    // Compression pays: the floats' digits still leave some redundancy.
    assert!(gz.len() < plain.len() / 2 && zst.len() < plain.len() / 2);
}

/// Whether grain `i` is in `0-99,200`.
fn in_chosen_grains(i: usize) -> bool {
    i <= 99 || i == 200
}

#[test]
fn the_filter_keeps_exactly_the_chosen_rows() {
    let dir = Scratch::new("filter");
    let plain = dir.path("all.csv");
    run_with_events(&plain, &[]);
    let plain = String::from_utf8(read(&plain)).unwrap();
    let filtered = dir.path("some.csv");
    run_with_events(
        &filtered,
        &["--kinds", "liftoff,collision", "--grains", "0-99,200"],
    );
    let filtered = String::from_utf8(read(&filtered)).unwrap();

    let mut lines = plain.lines();
    let header = lines.next().unwrap();
    let mut want = vec![header];
    let mut kinds_seen = std::collections::BTreeSet::new();
    for line in lines {
        let mut cells = line.split(',');
        let (_, kind, i) = (cells.next(), cells.next().unwrap(), cells.next().unwrap());
        kinds_seen.insert(kind);
        let i: usize = i.parse().unwrap();
        if (kind == "liftoff" || kind == "collision") && in_chosen_grains(i) {
            want.push(line);
        }
    }
    // The plain run has other kinds and the chosen ones, so the filter is
    // tested both ways.
    assert!(kinds_seen.contains("bottom") && kinds_seen.contains("settle"));
    assert!(want.len() > 10, "{} rows kept", want.len());
    let got: Vec<&str> = filtered.lines().collect();
    assert_eq!(got.len(), want.len());
    assert!(
        got == want,
        "the filtered stream is not the plain one filtered"
    );
}

#[test]
fn bad_filters_are_refused_before_the_run() {
    let dir = Scratch::new("bad-filter");
    let events = dir.path("e.csv");
    let base = [
        "run".to_string(),
        scene("letter-single-grain.toml").display().to_string(),
        "--events".into(),
        events.display().to_string(),
    ];
    let with = |extra: &[&str]| {
        let mut a = base.to_vec();
        a.extend(extra.iter().map(|s| s.to_string()));
        edgran(&a)
    };
    fails_with(with(&["--kinds", "liftof"]), &["--kinds", "liftof"]);
    fails_with(
        with(&["--grains", "1"]),
        &["--grains", "grain 1", "1 grain"],
    );
    fails_with(with(&["--grains", "0-x"]), &["--grains", "0-x"]);
    // Without --events the filter has nothing to filter: a usage error.
    let out = edgran(&[
        "run",
        &scene("letter-single-grain.toml").display().to_string(),
        "--kinds",
        "top",
    ]);
    assert_eq!(out.status.code(), Some(2));
}
