//! The `edgran` binary on the shipped scenes: files it writes, flags that
//! change the run, exit codes and messages of bad input.

use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

mod common;
use common::{assert_repeatable, e1, edgran, events_file, fails_with, ok, stderr, Scratch};

const HEADER: &str = "t,kind,i,j,x,y,z,vx,vy,vz,q,vn";
const KINDS: [&str; 5] = ["liftoff", "bottom", "settle", "top", "collision"];

fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data")
        .join("scenes")
        .join(name)
}

/// One parsed row of the event CSV.
#[derive(Debug, Clone, PartialEq)]
struct Row {
    t: f64,
    kind: String,
    i: usize,
    j: Option<usize>,
    /// x, y, z, vx, vy, vz, q, vn.
    values: [f64; 8],
}

/// Checks the header and the shape of every row and parses them.
fn parse_events(text: &str) -> Vec<Row> {
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(HEADER), "header");
    lines
        .enumerate()
        .map(|(n, line)| {
            let line_no = n + 2;
            let fields: Vec<&str> = line.split(',').collect();
            assert_eq!(fields.len(), 12, "line {line_no}: `{line}`");
            let number = |k: usize| -> f64 {
                let x: f64 = fields[k]
                    .parse()
                    .unwrap_or_else(|_| panic!("line {line_no} field {k}: `{}`", fields[k]));
                assert!(x.is_finite(), "line {line_no} field {k}: `{}`", fields[k]);
                x
            };
            let kind = fields[1].to_string();
            assert!(
                KINDS.contains(&kind.as_str()),
                "line {line_no}: kind `{kind}`"
            );
            let i = fields[2].parse().expect("grain index");
            let j = match fields[3] {
                "" => None,
                j => Some(j.parse().expect("partner index")),
            };
            assert_eq!(
                j.is_some(),
                kind == "collision",
                "line {line_no}: a partner only for collisions"
            );
            let mut values = [0.0; 8];
            for (k, v) in values.iter_mut().enumerate() {
                *v = number(k + 4);
            }
            Row {
                t: number(0),
                kind,
                i,
                j,
                values,
            }
        })
        .collect()
}

fn counts(rows: &[Row]) -> BTreeMap<String, u64> {
    let mut c: BTreeMap<String, u64> = KINDS.iter().map(|k| (k.to_string(), 0)).collect();
    for r in rows {
        *c.get_mut(&r.kind).expect("known kind") += 1;
    }
    c
}

fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).expect("summary written");
    serde_json::from_str(&text).expect("summary is JSON")
}

/// The letter scene's amplitude, read from the file.
fn letter_amplitude() -> f64 {
    let text = std::fs::read_to_string(scene("letter-single-grain.toml")).expect("scene");
    let table: toml::Table = toml::from_str(&text).expect("TOML");
    table["field"]["amplitude"].as_float().expect("amplitude")
}

#[test]
fn letter_scene_writes_events_and_summary() {
    let tmp = Scratch::new("letter");
    let (events, summary) = (tmp.path("events.csv"), tmp.path("s.json"));
    let out = ok(edgran(&[
        "run".as_ref(),
        scene("letter-single-grain.toml").as_os_str(),
        "--events".as_ref(),
        events.as_os_str(),
        "--summary".as_ref(),
        summary.as_os_str(),
    ]));
    assert!(out.is_empty(), "nothing on stdout without --events -");

    let rows = parse_events(&std::fs::read_to_string(&events).expect("events written"));
    assert!(rows.len() > 100, "{} rows", rows.len());
    assert!(rows.windows(2).all(|w| w[0].t <= w[1].t), "time order");
    assert!(rows.iter().all(|r| r.i == 0), "one grain");
    assert_eq!(rows[0].kind, "liftoff");
    // The letter's 40 Hz is above the grazing frequency (17 Hz): the first
    // flight from rest lands on the bottom plate. (Later rebounds, charged
    // at larger |E|, do reach the top.)
    assert_eq!(rows[1].kind, "bottom");

    let json = read_json(&summary);
    assert_eq!(json["grains"], 1);
    assert_eq!(json["simulated_time"].as_f64(), Some(10.0));
    assert_eq!(json["interrupted"], false);
    let reported: BTreeMap<String, u64> = json["events"]
        .as_object()
        .expect("events object")
        .iter()
        .map(|(k, v)| (k.clone(), v.as_u64().expect("count")))
        .collect();
    assert_eq!(
        reported,
        counts(&rows),
        "summary counts = CSV rows per kind"
    );
}

#[test]
fn summary_counts_a_pair_collision_once() {
    let tmp = Scratch::new("collisions");
    let (events, json, csv) = (tmp.path("e.csv"), tmp.path("s.json"), tmp.path("s.csv"));
    let bidisperse =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/stream_bidisperse.toml");
    let mut text = String::new();
    for summary in [&json, &csv] {
        let out = edgran(&[
            "run".as_ref(),
            bidisperse.as_os_str(),
            "--duration".as_ref(),
            "0.01".as_ref(),
            "--events".as_ref(),
            events.as_os_str(),
            "--summary".as_ref(),
            summary.as_os_str(),
        ]);
        text = stderr(&out);
        ok(out);
    }
    let rows = parse_events(&std::fs::read_to_string(&events).expect("events"));
    let collision_rows: Vec<&Row> = rows.iter().filter(|r| r.kind == "collision").collect();
    // A collision of grains i and j is the row (i, j) and the row (j, i).
    let pairs = collision_rows
        .iter()
        .filter(|r| r.j.is_some_and(|j| r.i < j))
        .count() as u64;
    assert!(pairs > 10, "{pairs} collisions");
    assert_eq!(collision_rows.len() as u64, 2 * pairs);
    let json = read_json(&json);
    assert_eq!(json["collisions"].as_u64(), Some(pairs));
    assert_eq!(json["events"]["collision"].as_u64(), Some(2 * pairs));
    let physical = rows.len() as u64 - pairs;
    assert_eq!(json["physical_events"].as_u64(), Some(physical));
    let table = std::fs::read_to_string(&csv).expect("summary");
    assert!(
        table.lines().any(|l| l == format!("collisions,{pairs}")),
        "{table}"
    );
    // The text gives the pairs where it says "collision", and the rows
    // as rows.
    let line = |start: &str| {
        text.lines()
            .find(|l| l.starts_with(start))
            .unwrap_or_else(|| panic!("no `{start}` line:\n{text}"))
            .to_string()
    };
    let events_line = line("events:");
    assert!(
        events_line.contains(&format!("events: {physical} physical")),
        "{events_line}"
    );
    assert!(
        events_line.contains(&format!("collision {pairs},")),
        "{events_line}"
    );
    assert!(
        !events_line.contains(&format!("collision {}", 2 * pairs)),
        "{events_line}"
    );
    let stream_line = line("event stream:");
    assert!(
        stream_line.contains(&format!("{} rows", rows.len())),
        "{stream_line}"
    );
}

#[test]
fn summary_as_csv() {
    let tmp = Scratch::new("summary-csv");
    let (events, summary) = (tmp.path("e.csv"), tmp.path("s.csv"));
    ok(edgran(&[
        "run".as_ref(),
        scene("near-threshold-chatter.toml").as_os_str(),
        "--events".as_ref(),
        events.as_os_str(),
        "--summary".as_ref(),
        summary.as_os_str(),
    ]));
    let rows = parse_events(&std::fs::read_to_string(&events).expect("events"));
    let text = std::fs::read_to_string(&summary).expect("summary");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("quantity,value"));
    let table: BTreeMap<&str, &str> = lines
        .map(|l| l.split_once(',').expect("two columns"))
        .collect();
    for (kind, n) in counts(&rows) {
        assert_eq!(
            table[format!("events_{kind}").as_str()],
            n.to_string(),
            "{kind}"
        );
    }
    assert_eq!(table["simulated_time"], "1.0");
}

#[test]
fn runs_are_byte_identical_and_stdout_matches_the_file() {
    let tmp = Scratch::new("identical");
    let shuttle = scene("dc-shuttle.toml");
    let a = assert_repeatable("dc-shuttle.toml", |k| {
        let args = ["run".as_ref(), shuttle.as_os_str()];
        events_file(&args, &tmp.path(&format!("{k}.csv")))
    });
    assert!(a.len() > 1000);

    // `--events -`: the same bytes on stdout (the summary goes to stderr).
    let out = edgran(&[
        "run".as_ref(),
        scene("dc-shuttle.toml").as_os_str(),
        "--events".as_ref(),
        "-".as_ref(),
    ]);
    let stderr_text = stderr(&out);
    let stdout = ok(out);
    assert!(stdout == a, "stdout differs from the file");
    assert!(
        stderr_text.contains("events:"),
        "summary on stderr:\n{stderr_text}"
    );
    // One grain, in the singular.
    assert!(
        stderr_text.contains(" s of 1 grain in "),
        "summary on stderr:\n{stderr_text}"
    );
}

#[test]
fn duration_seed_and_set_take_effect() {
    let tmp = Scratch::new("flags");
    let letter = scene("letter-single-grain.toml");
    let run = |extra: &[&str], name: &str| -> (Vec<Row>, serde_json::Value) {
        let (events, summary) = (
            tmp.path(&format!("{name}.csv")),
            tmp.path(&format!("{name}.json")),
        );
        let mut args: Vec<std::ffi::OsString> = vec![
            "run".into(),
            letter.clone().into(),
            "--events".into(),
            events.clone().into(),
            "--summary".into(),
            summary.clone().into(),
        ];
        args.extend(extra.iter().map(|s| s.into()));
        ok(edgran(&args));
        let rows = parse_events(&std::fs::read_to_string(&events).expect("events"));
        (rows, read_json(&summary))
    };

    let (base, _) = run(&["--duration", "2"], "base");
    // --duration
    let (short, json) = run(&["--duration", "0.5"], "short");
    assert_eq!(json["simulated_time"].as_f64(), Some(0.5));
    assert!(short.iter().all(|r| r.t <= 0.5));
    assert!(base.iter().any(|r| r.t > 0.5));
    let prefix: Vec<&Row> = base.iter().filter(|r| r.t <= 0.5).collect();
    assert_eq!(prefix.len(), short.len(), "a shorter run is a prefix");
    // To round-off: the root search of the last flight is clipped at the
    // run's end, which can move its polished time by an ulp.
    let close = |a: f64, b: f64, rel: f64| (a - b).abs() <= rel * a.abs().max(b.abs());
    for (a, b) in prefix.iter().zip(&short) {
        assert!(
            a.kind == b.kind
                && a.i == b.i
                && a.j == b.j
                && close(a.t, b.t, 1e-14)
                && a.values
                    .iter()
                    .zip(&b.values)
                    .all(|(x, y)| close(*x, *y, 1e-9)),
            "the 0.5 s run departs from the 2 s run:\n{a:?}\n{b:?}"
        );
    }

    // --seed: `init = "rest"` places the grain at random.
    let seeded = assert_repeatable("--seed 7", |k| {
        run(&["--duration", "2", "--seed", "7"], &format!("seed-{k}")).0
    });
    let xy = |rows: &[Row]| (rows[0].values[0], rows[0].values[1]);
    assert_ne!(xy(&base), xy(&seeded), "another seed, another place");

    // --set field.frequency=20: the first lift-off at asin(E1/E0) / (2 pi f)
    // comes at half the letter's 40 Hz rate.
    let (slow, _) = run(&["--duration", "2", "--set", "field.frequency=20"], "slow");
    let s = e1() / letter_amplitude();
    for (rows, f) in [(&base, 40.0), (&slow, 20.0)] {
        assert_eq!(rows[0].kind, "liftoff");
        let want = s.asin() / (2.0 * PI * f);
        let err = (rows[0].t / want - 1.0).abs();
        assert!(
            err < 1e-12,
            "{f} Hz: lift-off at {}, expected {want}",
            rows[0].t
        );
    }
}

#[test]
fn bad_input_exits_1_naming_the_problem() {
    let letter = scene("letter-single-grain.toml");
    let letter = letter.to_str().expect("path");
    // An unknown key.
    fails_with(
        edgran(&["run", letter, "--set", "field.bogus=1"]),
        &["field.bogus", "unknown key"],
    );
    // An unknown section.
    fails_with(
        edgran(&["run", letter, "--set", "fields.amplitude=1"]),
        &["fields.amplitude", "unknown section"],
    );
    // A value of the wrong type.
    fails_with(
        edgran(&["run", letter, "--set", "field.frequency=fast"]),
        &["field.frequency"],
    );
    fails_with(
        edgran(&["run", letter, "--set", "grains.count=1.5"]),
        &["grains.count"],
    );
    // A value out of range.
    fails_with(
        edgran(&["run", letter, "--set", "contact.plate_restitution=1.5"]),
        &["contact.plate_restitution"],
    );
    // A missing scene file.
    let tmp = Scratch::new("bad");
    let missing = tmp.path("no-such-scene.toml");
    fails_with(
        edgran(&["run".as_ref(), missing.as_os_str()]),
        &["no-such-scene.toml"],
    );
    // An events file that cannot be created (its folder would be a file;
    // a missing folder is made).
    std::fs::write(tmp.path("plain"), "a file").expect("file");
    let nowhere = tmp.path("plain").join("e.csv");
    fails_with(
        edgran(&[
            "run".as_ref(),
            letter.as_ref(),
            "--events".as_ref(),
            nowhere.as_os_str(),
        ]),
        &["e.csv"],
    );
}

#[test]
fn usage_errors_exit_2() {
    let letter = scene("letter-single-grain.toml");
    let letter = letter.to_str().expect("path");
    for args in [
        vec!["run", letter, "--bogus"],
        vec!["run"],
        vec!["fly", letter],
        vec!["run", letter, "--duration", "soon"],
        vec!["run", letter, "--seed", "-1"],
    ] {
        let out = edgran(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
    }
}

#[test]
fn shipped_scenes_pass_the_audit() {
    for name in [
        "letter-single-grain.toml",
        "dc-shuttle.toml",
        "near-threshold-chatter.toml",
        "drop.toml",
    ] {
        let out = edgran(&["run".as_ref(), scene(name).as_os_str(), "--audit".as_ref()]);
        ok(out);
    }
}

/// `--snapshots`: at each requested time a state CSV that loads as an init
/// file, a frame of the extended-XYZ trajectory and top views whose caption
/// gives the amplitude in force then (here a schedule lowers it from the
/// letter's 1.5 E1 to 1.2 E1 at 0.05 s).
#[test]
fn snapshots_write_states_frames_and_pictures_with_the_field_in_force() {
    let tmp = Scratch::new("snapshots");
    let text = std::fs::read_to_string(scene("letter-single-grain.toml")).expect("scene");
    let e1 = e1();
    let path = tmp.path("scheduled.toml");
    std::fs::write(
        &path,
        format!(
            "{text}\n[[field.schedule]]\nstart = 0.05\namplitude = {}\n",
            1.2 * e1
        ),
    )
    .expect("scene written");
    let dir = tmp.path("snap");
    ok(edgran(&[
        "run".as_ref(),
        path.as_os_str(),
        "--duration".as_ref(),
        "0.1".as_ref(),
        "--set".as_ref(),
        "run.snapshots=[0.02, 0.08]".as_ref(),
        "--snapshots".as_ref(),
        dir.as_os_str(),
    ]));
    let caption = |t: &str| {
        let svg = std::fs::read_to_string(dir.join(format!("top-t{t}.svg"))).expect("svg");
        assert!(dir.join(format!("top-t{t}.png")).is_file(), "png at {t}");
        svg
    };
    let before = format!("E0 = {:.3} E1", letter_amplitude() / e1);
    assert_eq!(before, "E0 = 1.500 E1");
    assert!(caption("0.02").contains(&before), "caption at 0.02 s");
    assert!(
        caption("0.08").contains("E0 = 1.200 E1"),
        "caption at 0.08 s"
    );
    let xyz = std::fs::read_to_string(dir.join("trajectory.xyz")).expect("xyz");
    assert_eq!(xyz.matches("Lattice=").count(), 2, "two frames:\n{xyz}");
    // The state loads as an init file and the run continues from it.
    let state = dir.join("state-t0.08.csv");
    let text = std::fs::read_to_string(&state).expect("state");
    assert!(text.contains("# time = 0.08"), "{text}");
    ok(edgran(&[
        "run".as_ref(),
        scene("letter-single-grain.toml").as_os_str(),
        "--duration".as_ref(),
        "0.01".as_ref(),
        "--set".as_ref(),
        "grains.init=file".as_ref(),
        "--set".as_ref(),
        format!("grains.file={}", state.display()).as_ref(),
    ]));
    // `edgran clusters --picture` draws the same top view from the file.
    let redrawn = tmp.path("redrawn.svg");
    ok(edgran(&[
        "clusters".as_ref(),
        state.as_os_str(),
        "--picture".as_ref(),
        redrawn.as_os_str(),
        "--amplitude".as_ref(),
        format!("{}", 1.2 * e1).as_ref(),
        "--e1".as_ref(),
        format!("{e1}").as_ref(),
    ]));
    let svg = std::fs::read_to_string(&redrawn).expect("redrawn svg");
    assert!(
        svg.contains("E0 = 1.200 E1") && svg.contains("t = 0.080 s"),
        "{svg}"
    );
    fails_with(
        edgran(&[
            "clusters".as_ref(),
            state.as_os_str(),
            "--picture".as_ref(),
            redrawn.as_os_str(),
            "--e1=0".as_ref(),
        ]),
        &["--e1", "positive"],
    );
}
