//! Checkpoints resume bit for bit (`edgran run --checkpoint`, `edgran
//! resume`): a run of `T1 + T2` writes the same bytes as a run of `T1`
//! resumed for `T2` (the event stream, the time series), and so does a run
//! stopped by SIGTERM or SIGINT at any moment, or killed hard after a
//! periodic checkpoint, then resumed. The reference is always the
//! uninterrupted run of the same scene: the claim is identity, so `cmp`
//! is the test. Corrupted checkpoints and checkpoints of another format
//! or build are refused with the reason.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{edgran, ok, stderr, Scratch};

/// Every model option at once: two species, dipole screening, threshold
/// scatter, image zones, dislodging with cohesion, rough plates with
/// tangential restitution, a separation floor, a field schedule.
fn everything() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/checkpoint_everything.toml")
}

/// A hard-sphere gas in a periodic box (neighbour lists, runner-ups).
fn gas(dir: &Scratch) -> PathBuf {
    let path = dir.path("gas.toml");
    std::fs::write(
        &path,
        "[cell]\nwalls = \"periodic\"\ngap = 1e-3\nsize = [1e-3, 1e-3]\n\
         [field]\namplitude = 0.0\n[physics]\ngravity = 0.0\n\
         [grains]\ncount = 400\nradius = 2e-5\ndensity = 8960.0\ninit = \"gas\"\nspeed = 0.1\n\
         [contact]\ngrain_restitution = 1.0\n\
         [run]\nduration = 0.02\nseed = 3\n",
    )
    .unwrap();
    path
}

/// The letter's lone grain between the plates (the lone-grain loop).
fn lone_grain() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/letter-single-grain.toml")
}

fn os(p: &Path) -> &std::ffi::OsStr {
    p.as_os_str()
}

/// `edgran run scene --duration d --events events [extra...]`, checked.
fn run(scene: &Path, duration: f64, events: &Path, extra: &[&std::ffi::OsStr]) {
    let d = duration.to_string();
    let mut args: Vec<&std::ffi::OsStr> = vec![
        "run".as_ref(),
        os(scene),
        "--duration".as_ref(),
        d.as_ref(),
        "--events".as_ref(),
        os(events),
    ];
    args.extend_from_slice(extra);
    ok(edgran(&args));
}

/// `a` followed by `b` less its header line.
fn concatenated(a: &Path, b: &Path) -> Vec<u8> {
    let mut out = std::fs::read(a).unwrap();
    let second = std::fs::read(b).unwrap();
    let header = second.iter().position(|&c| c == b'\n').unwrap() + 1;
    out.extend_from_slice(&second[header..]);
    out
}

/// Asserts two byte strings are equal, naming the first differing line.
fn assert_same(what: &str, got: &[u8], want: &[u8]) {
    if got != want {
        let line = got
            .iter()
            .zip(want)
            .take_while(|(a, b)| a == b)
            .filter(|(a, _)| **a == b'\n')
            .count();
        panic!(
            "{what}: {} bytes against {}, first difference on line {}",
            got.len(),
            want.len(),
            line + 1
        );
    }
}

/// The summary's numbers that do not depend on the wall clock.
fn summary_without_clock(path: &Path) -> serde_json::Value {
    let mut json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let map = json.as_object_mut().unwrap();
    map.remove("wall_time");
    map.remove("events_per_second");
    json
}

/// Runs `scene` for `t1 + t2` and for `t1` then resumed for `t2`; the
/// event streams, and the series, summaries and snapshots when `series`,
/// are equal.
fn split_equals_whole(name: &str, scene: &Path, t1: f64, t2: f64, set: &[&str], series: bool) {
    let dir = Scratch::new(name);
    let mut extra: Vec<std::ffi::OsString> = Vec::new();
    if !series {
        extra.extend(["--set".into(), "run.snapshots=[]".into()]);
    }
    for s in set {
        extra.push("--set".into());
        extra.push(s.into());
    }
    let with = |tag: &str| -> Vec<std::ffi::OsString> {
        let mut e = extra.clone();
        if series {
            e.push("--snapshots".into());
            e.push(dir.path(&format!("{tag}-snapshots")).into());
            e.push("--series".into());
            e.push(dir.path(&format!("{tag}-series.csv")).into());
            e.push("--summary".into());
            e.push(dir.path(&format!("{tag}-summary.json")).into());
        }
        e
    };
    let whole_extra = with("whole");
    let whole_refs: Vec<&std::ffi::OsStr> = whole_extra.iter().map(|s| s.as_os_str()).collect();
    run(scene, t1 + t2, &dir.path("whole.csv"), &whole_refs);
    let mut first_extra = with("first");
    first_extra.push("--checkpoint".into());
    first_extra.push(dir.path("ck").into());
    let first_refs: Vec<&std::ffi::OsStr> = first_extra.iter().map(|s| s.as_os_str()).collect();
    run(scene, t1, &dir.path("first.csv"), &first_refs);
    let t2_text = t2.to_string();
    let ck = dir.path("ck");
    let second = dir.path("second.csv");
    let mut args: Vec<std::ffi::OsString> = vec![
        "resume".into(),
        ck.into(),
        "--duration".into(),
        t2_text.into(),
        "--events".into(),
        second.into(),
    ];
    if series {
        args.extend([
            "--series".into(),
            dir.path("second-series.csv").into(),
            "--summary".into(),
            dir.path("second-summary.json").into(),
        ]);
    }
    ok(edgran(&args));
    let whole = std::fs::read(dir.path("whole.csv")).unwrap();
    assert!(whole.len() > 10_000, "a stream worth the test");
    assert_same(
        &format!("{name}: events"),
        &concatenated(&dir.path("first.csv"), &dir.path("second.csv")),
        &whole,
    );
    if series {
        assert_same(
            &format!("{name}: series"),
            &concatenated(
                &dir.path("first-series.csv"),
                &dir.path("second-series.csv"),
            ),
            &std::fs::read(dir.path("whole-series.csv")).unwrap(),
        );
        assert_eq!(
            summary_without_clock(&dir.path("second-summary.json")),
            summary_without_clock(&dir.path("whole-summary.json")),
            "{name}: the resumed run's summary is the whole run's"
        );
        same_snapshots(
            name,
            &dir.path("whole-snapshots"),
            &dir.path("first-snapshots"),
        );
    }
}

/// The snapshot folders hold the same files, byte for byte, and no file
/// left under a temporary name.
fn same_snapshots(name: &str, whole: &Path, split: &Path) {
    let names = |dir: &Path| -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .map(|d| {
                d.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                    .collect()
            })
            .unwrap_or_default();
        v.sort();
        v
    };
    let files = names(whole);
    // A state CSV, two pictures per snapshot time and the XYZ trajectory.
    assert!(files.len() >= 4, "{name}: snapshots {files:?}");
    assert_eq!(files, names(split), "{name}: snapshot files");
    assert!(
        !files.iter().any(|f| f.starts_with(".partial")),
        "{files:?}"
    );
    for f in &files {
        assert_same(
            &format!("{name}: snapshot {f}"),
            &std::fs::read(split.join(f)).unwrap(),
            &std::fs::read(whole.join(f)).unwrap(),
        );
    }
}

#[test]
fn a_split_run_with_every_option_equals_the_whole_run() {
    split_equals_whole("split-everything", &everything(), 0.1, 0.15, &[], true);
}

#[test]
fn a_split_run_equals_the_whole_run_with_every_calendar() {
    for calendar in ["heap", "reference", "tournament", "calendar-queue"] {
        let set = format!("numerics.calendar=\"{calendar}\"");
        split_equals_whole(
            &format!("split-{calendar}"),
            &everything(),
            0.07,
            0.08,
            &[&set],
            false,
        );
    }
}

#[test]
fn a_split_hard_sphere_gas_and_a_lone_grain_equal_their_whole_runs() {
    let dir = Scratch::new("split-scenes");
    split_equals_whole("split-gas", &gas(&dir), 0.013, 0.011, &[], false);
    let interval = ["run.sample_interval=0.05", "run.snapshots=[1.0, 2.5]"];
    split_equals_whole("split-lone", &lone_grain(), 1.25, 1.75, &interval, true);
}

/// A run in air (drag on every flight, with image zones and screening)
/// stopped and resumed equals the whole run.
#[test]
fn a_split_run_in_air_equals_the_whole_run() {
    let air = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/audit_ac_air.toml");
    split_equals_whole("split-air", &air, 0.04, 0.03, &[], false);
}

/// Starts `edgran args`, waits until `ready()`, then `delay` more, and
/// sends `signal`; returns the exit status.
fn signalled(
    args: &[&std::ffi::OsStr],
    ready: impl Fn() -> bool,
    delay: Duration,
    signal: libc::c_int,
) -> std::process::ExitStatus {
    let mut child = Command::new(env!("CARGO_BIN_EXE_edgran"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("the binary starts");
    let started = Instant::now();
    while !ready() && child.try_wait().unwrap().is_none() {
        assert!(started.elapsed() < Duration::from_secs(60), "not ready");
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(delay);
    // SAFETY: a signal to the child this test started and has not reaped.
    unsafe { libc::kill(child.id() as libc::pid_t, signal) };
    child.wait().expect("the command ends")
}

#[test]
fn runs_stopped_by_signals_at_any_moment_resume_to_the_whole_stream() {
    let dir = Scratch::new("killed");
    let scene = everything();
    let whole = dir.path("whole.csv");
    let no_snapshots: [&std::ffi::OsStr; 2] = ["--set".as_ref(), "run.snapshots=[]".as_ref()];
    run(&scene, 1.5, &whole, &no_snapshots);
    let want = std::fs::read(&whole).unwrap();
    // Stops from the first events to late in the run, each signal in turn;
    // the last case stops the resumed run too.
    let cases = [
        (0, libc::SIGTERM, libc::SIGINT),
        (40, libc::SIGINT, libc::SIGTERM),
        (150, libc::SIGTERM, libc::SIGTERM),
        (400, libc::SIGINT, libc::SIGINT),
    ];
    for (k, &(ms, first, second)) in cases.iter().enumerate() {
        let events = dir.path(&format!("events-{k}.csv"));
        let ck = dir.path(&format!("ck-{k}"));
        let code = |s| if s == libc::SIGINT { 130 } else { 143 };
        let args = [
            "run".as_ref(),
            os(&scene),
            "--duration".as_ref(),
            "1.5".as_ref(),
            "--events".as_ref(),
            os(&events),
            "--checkpoint".as_ref(),
            os(&ck),
            no_snapshots[0],
            no_snapshots[1],
        ];
        let status = signalled(&args, || events.exists(), Duration::from_millis(ms), first);
        assert_eq!(status.code(), Some(code(first)), "case {k}: run");
        // The resumed run, itself stopped once in the last case.
        let resume = ["resume".as_ref(), os(&ck), "--events".as_ref(), os(&events)];
        if k == cases.len() - 1 {
            let len = std::fs::metadata(&events).unwrap().len();
            let grown = || std::fs::metadata(&events).unwrap().len() > len;
            let status = signalled(&resume, grown, Duration::from_millis(100), second);
            assert_eq!(status.code(), Some(code(second)), "case {k}: resume");
        }
        ok(edgran(&resume));
        assert_same(
            &format!("case {k} ({ms} ms)"),
            &std::fs::read(&events).unwrap(),
            &want,
        );
    }
}

#[test]
fn a_run_killed_hard_resumes_from_its_last_periodic_checkpoint() {
    let dir = Scratch::new("killed-hard");
    let scene = everything();
    // Snapshots every 0.05 s: some are written after the last checkpoint.
    let times: Vec<String> = (1..30).map(|k| format!("{:?}", k as f64 * 0.05)).collect();
    let snapshots = format!("run.snapshots=[{}]", times.join(","));
    let (whole_snapshots, snapshot_dir) = (dir.path("whole-snapshots"), dir.path("snapshots"));
    let whole = dir.path("whole.csv");
    run(
        &scene,
        1.5,
        &whole,
        &[
            "--set".as_ref(),
            snapshots.as_ref(),
            "--snapshots".as_ref(),
            os(&whole_snapshots),
        ],
    );
    let (events, ck) = (dir.path("events.csv"), dir.path("ck"));
    let args = [
        "run".as_ref(),
        os(&scene),
        "--duration".as_ref(),
        "1.5".as_ref(),
        "--events".as_ref(),
        os(&events),
        "--checkpoint".as_ref(),
        os(&ck),
        "--checkpoint-every".as_ref(),
        "0.25".as_ref(),
        "--set".as_ref(),
        snapshots.as_ref(),
        "--snapshots".as_ref(),
        os(&snapshot_dir),
    ];
    // SIGKILL: nothing is flushed or written at the kill; the event file
    // holds rows (and perhaps a cut row) after the last checkpoint, the
    // trajectory perhaps frames.
    let status = signalled(
        &args,
        || ck.exists(),
        Duration::from_millis(350),
        libc::SIGKILL,
    );
    assert_eq!(status.code(), None, "killed by the signal");
    ok(edgran(&[
        "resume".as_ref(),
        os(&ck),
        "--events".as_ref(),
        os(&events),
    ]));
    assert_same(
        "killed hard",
        &std::fs::read(&events).unwrap(),
        &std::fs::read(&whole).unwrap(),
    );
    same_snapshots("killed hard", &whole_snapshots, &snapshot_dir);
}

/// A checkpoint of a short run of the scene with every option.
fn a_checkpoint(dir: &Scratch) -> PathBuf {
    let ck = dir.path("ck");
    run(
        &everything(),
        0.05,
        &dir.path("events.csv"),
        &["--checkpoint".as_ref(), os(&ck)],
    );
    ck
}

/// Writes `bytes` with their checksum fixed (the last four bytes).
fn with_checksum(path: &Path, mut bytes: Vec<u8>) {
    let body = bytes.len() - 4;
    let crc = crc32fast::hash(&bytes[..body]);
    bytes[body..].copy_from_slice(&crc.to_le_bytes());
    std::fs::write(path, bytes).unwrap();
}

/// `edgran resume path` fails with exit 1 naming the file and `reason`.
fn refused(path: &Path, reason: &str) {
    let out = edgran(&["resume".as_ref(), os(path)]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "stderr:\n{err}");
    assert!(err.contains(&path.display().to_string()), "{err}");
    assert!(err.contains(reason), "`{reason}` not in:\n{err}");
}

#[test]
fn corrupted_checkpoints_are_refused() {
    let dir = Scratch::new("corrupted");
    let ck = a_checkpoint(&dir);
    let bytes = std::fs::read(&ck).unwrap();
    // One byte changed in the payload, in the checksum, the file cut short.
    let bad = dir.path("bad");
    for (k, cut) in [
        (bytes.len() / 2, None),
        (bytes.len() - 1, None),
        (0, Some(bytes.len() / 3)),
    ] {
        let mut b = bytes.clone();
        match cut {
            Some(n) => b.truncate(n),
            None => b[k] ^= 0x10,
        }
        std::fs::write(&bad, &b).unwrap();
        refused(&bad, "corrupted");
    }
    std::fs::write(&bad, b"t,kind,i,j\n").unwrap();
    refused(&bad, "not an edgran checkpoint");
    // The intact file still resumes.
    ok(edgran(&["resume".as_ref(), os(&ck)]));
}

#[test]
fn checkpoints_of_another_format_or_build_are_refused() {
    let dir = Scratch::new("other-build");
    let ck = a_checkpoint(&dir);
    let bytes = std::fs::read(&ck).unwrap();
    assert_eq!(&bytes[..8], b"EDGRANCK");
    let other = dir.path("other");
    // The format version, bytes 8..12.
    let mut b = bytes.clone();
    b[8..12].copy_from_slice(&999u32.to_le_bytes());
    with_checksum(&other, b);
    refused(&other, "format 999");
    // The crate version (length, then text) and the build id after it.
    let version_len = bytes[12] as usize;
    assert_eq!(
        &bytes[13..13 + version_len],
        env!("CARGO_PKG_VERSION").as_bytes()
    );
    let mut b = bytes.clone();
    b[13] ^= 0x01;
    with_checksum(&other, b);
    refused(&other, "another build");
    let mut b = bytes.clone();
    b[13 + version_len] ^= 0x01;
    with_checksum(&other, b);
    refused(&other, "another build");
}

#[test]
fn resume_without_a_series_to_continue_names_the_option() {
    let dir = Scratch::new("no-series");
    let ck = a_checkpoint(&dir);
    let out = edgran(&[
        "resume".as_ref(),
        os(&ck),
        "--series".as_ref(),
        os(&dir.path("s.csv")),
    ]);
    common::fails_with(out, &["--series", "no time series"]);
}
