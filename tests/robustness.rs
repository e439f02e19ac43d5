//! Long runs that fail loudly and early (issue: long runs that survive):
//! no NaN charges, no Zeno stall of a grain pressed onto others, no hang
//! of a run whose clock stops, a non-finite state named at the event that
//! made it, outputs checked and memory estimated before the run, a full
//! disk leaving whole rows, shards of an edited scene refused by `merge`.
//! Each test failed before its fix.

mod common;
use common::{edgran, fails_with, grains_csv, ok, resting_sized, Events, Row, Scratch, A, RHO};
use edgran::engine::{Simulation, Unmonitored};
use edgran::model::events::EventKind;
use edgran::model::params::Parameters;

/// A scene of `count` grains resting in a 4 mm cell, with `extra` lines.
fn scene_text(count: usize, extra: &str) -> String {
    format!(
        "[cell]\ngap = 1.5e-3\nsize = [4e-3, 4e-3]\n[field]\namplitude = 3e5\nfrequency = 40.0\n\
         [grains]\ncount = {count}\nradius = 17.5e-6\ndensity = 8960.0\ninit = \"rest\"\n\
         [run]\nduration = 0.05\nseed = 3\nsnapshots = []\n{extra}"
    )
}

#[test]
fn threshold_scatter_without_gravity_gives_finite_contact_charges() {
    // Without gravity E1 = 0: every resting grain lifts as soon as the
    // field is nonzero, with the contact charge chi kq a^2 E (the scatter
    // of a zero threshold is zero). Before the fix the charge factor was
    // 0 / 0: NaN charges, exit 0.
    let text = scene_text(
        4,
        "[physics]\ngravity = 0.0\n[screening]\nenabled = true\nthreshold_scatter = 0.05\n",
    );
    let dir = std::env::temp_dir();
    let scene = edgran::scene::from_toml_str(&text, "scatter", &dir, &[]).unwrap();
    let mut sim = Simulation::new(&scene).unwrap();
    let mut events = Events::default();
    sim.run(&mut events, &mut Unmonitored).unwrap();
    let lifts: Vec<_> = events
        .0
        .iter()
        .filter(|e| e.kind == EventKind::Liftoff)
        .collect();
    assert!(!lifts.is_empty());
    let kq = 2.0 * std::f64::consts::PI.powi(3) / 3.0 * common::EPS0;
    for e in &events.0 {
        assert!(e.charge.is_finite(), "{e:?}");
    }
    for e in lifts {
        // Four grains 4 mm apart have no resting neighbour: chi = 1.
        let field = 3e5 * (2.0 * std::f64::consts::PI * 40.0 * e.time).sin();
        let want = kq * A * A * field;
        assert!(
            (e.charge - want).abs() <= 1e-9 * want.abs(),
            "{e:?} vs {want}"
        );
    }
}

/// Three resting grains at the corners of a triangle and a fourth in the
/// pocket they make, dropped from `drop` above it; `z` of the pocket.
fn pocket(drop: f64) -> (Vec<Row>, f64) {
    let (cx, cy) = (1e-3, 1e-3);
    let r = 2.0 * A / 3f64.sqrt();
    let mut rows: Vec<Row> = (0..3)
        .map(|k| {
            let th = 2.0 * std::f64::consts::PI * k as f64 / 3.0;
            resting_sized(cx + r * th.cos(), cy + r * th.sin(), RHO, A)
        })
        .collect();
    let z = A + (4.0 * A * A - r * r).sqrt();
    rows.push(Row {
        r: [cx, cy, z + drop],
        v: [0.0; 3],
        rho: RHO,
        radius: A,
    });
    (rows, z)
}

#[test]
fn a_grain_dropped_into_a_pocket_hops_instead_of_stalling_the_run() {
    // Inelastic grains, no field: the grain bounces in the pocket with
    // shrinking speeds until it is pressed onto the grains below by
    // gravity with no speed to part (a Zeno sequence). Before the fix the
    // run stopped there with "pressed together". Now the pair hops apart
    // to h = a / 100 along its normal, at sqrt(2 A h), A = g n_z the
    // pressing acceleration: the grain stays in the pocket, never higher
    // than h above it, and the run reaches its end.
    let dir = Scratch::new("pocket");
    let (rows, z) = pocket(2e-6);
    std::fs::write(dir.path("pocket.csv"), grains_csv(&rows)).unwrap();
    let text = "[cell]\ngap = 1.5e-3\nsize = [2e-3, 2e-3]\n[field]\namplitude = 0.0\n\
                [grains]\nradius = 17.5e-6\ndensity = 8960.0\ninit = \"file\"\nfile = \"pocket.csv\"\n\
                [contact]\nplate_restitution = 0.5\ngrain_restitution = 0.5\nsettle_speed = 1e-3\n\
                [run]\nduration = 0.05\nseed = 1\nsnapshots = []\n";
    let scene = edgran::scene::from_toml_str(text, "pocket", dir.dir(), &[]).unwrap();
    let mut sim = Simulation::new(&scene).unwrap();
    sim.set_audit(true);
    let mut events = Events::default();
    sim.run(&mut events, &mut Unmonitored).unwrap();
    assert_eq!(sim.time(), 0.05);
    assert!(sim.counters().pressed_hops > 0);
    let h = 0.01 * A;
    let top = events
        .0
        .iter()
        .filter(|e| e.grain == 3)
        .map(|e| e.position.z)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(top <= z + 2e-6 + 1e-12, "{top} vs {z}");
    // At the end it is in the pocket, at most a hop above it.
    let (r, _) = sim.state_of(3, sim.time());
    assert!(r.z >= z - 1e-9 * A && r.z <= z + h, "{} vs {z}", r.z);
}

#[test]
fn a_nan_restitution_is_an_error_at_the_first_collision_naming_the_grains() {
    // The engine's parameters are built from a valid scene, then broken:
    // the first collision makes NaN velocities. Before, the run went on
    // with NaN rows (exit 0).
    let dir = Scratch::new("nan");
    let (rows, _) = pocket(2e-6);
    std::fs::write(dir.path("pocket.csv"), grains_csv(&rows)).unwrap();
    let text = "[cell]\ngap = 1.5e-3\nsize = [2e-3, 2e-3]\n[field]\namplitude = 0.0\n\
                [grains]\nradius = 17.5e-6\ndensity = 8960.0\ninit = \"file\"\nfile = \"pocket.csv\"\n\
                [run]\nduration = 0.05\nseed = 1\nsnapshots = []\n";
    let mut scene = edgran::scene::from_toml_str(text, "nan", dir.dir(), &[]).unwrap();
    let init = scene.initial_grains().unwrap();
    scene.contact.grain_restitution = f64::NAN;
    let mut sim = Simulation::from_grains(Parameters::from_scene(&scene), &init).unwrap();
    let mut events = Events::default();
    let err = sim
        .run(&mut events, &mut Unmonitored)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("non-finite velocity") && err.contains("contact."),
        "{err}"
    );
    assert!(err.contains("grain 3") || err.contains("grain 0"), "{err}");
    assert!(events
        .0
        .iter()
        .all(|e| e.velocity.iter().all(|v| v.is_finite())));
}

#[test]
fn a_grain_too_fast_for_the_clock_stops_the_run_instead_of_hanging() {
    // A lone grain at 1e200 m/s between elastic plates: its plate hits
    // come 1e-203 s apart, and soon closer than the clock resolves. Before,
    // the run hung; now the speed check (or the watchdog) stops it.
    let dir = Scratch::new("fast");
    let rows = [Row {
        r: [1e-3, 1e-3, 7.5e-4],
        v: [0.0, 0.0, 1e200],
        rho: RHO,
        radius: A,
    }];
    std::fs::write(dir.path("fast.csv"), grains_csv(&rows)).unwrap();
    let text = "[cell]\ngap = 1.5e-3\nsize = [2e-3, 2e-3]\n[field]\namplitude = 0.0\n\
                [grains]\nradius = 17.5e-6\ndensity = 8960.0\ninit = \"file\"\nfile = \"fast.csv\"\n\
                [run]\nduration = 1.0\nseed = 1\nsnapshots = []\n";
    let scene = edgran::scene::from_toml_str(text, "fast", dir.dir(), &[]).unwrap();
    let mut sim = Simulation::new(&scene).unwrap();
    let err = sim
        .run(&mut edgran::model::events::NoOutput, &mut Unmonitored)
        .unwrap_err()
        .to_string();
    assert!(err.contains("grain 0"), "{err}");
    assert!(
        err.contains("round-off of the clock") || err.contains("without simulated time advancing"),
        "{err}"
    );
}

#[test]
fn grains_that_cannot_fit_in_memory_are_refused_naming_the_count() {
    let dir = std::env::temp_dir();
    let scene = edgran::scene::from_toml_str(&scene_text(1000, ""), "mem", &dir, &[]).unwrap();
    scene.check_memory(Some(1 << 30)).unwrap();
    let err = scene.check_memory(Some(1 << 19)).unwrap_err().to_string();
    assert!(err.starts_with("grains.count: 1000 grains need"), "{err}");
}

/// The scene file of the CLI tests, in `dir`.
fn scene_file(dir: &Scratch, duration: f64) -> String {
    let path = dir.path("scene.toml");
    let text = scene_text(200, "").replace("duration = 0.05", &format!("duration = {duration}"));
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

#[test]
fn an_unwritable_summary_fails_before_the_run() {
    // A summary inside a regular file cannot be written. Before, the run
    // simulated its whole duration first (here a thousand simulated
    // seconds) and wrote the events; now it fails at once, leaving no
    // events file.
    let dir = Scratch::new("summary");
    let scene = scene_file(&dir, 1000.0);
    std::fs::write(dir.path("plain"), "a file").unwrap();
    let events = dir.path("events.csv");
    let summary = dir.path("plain/summary.json");
    let started = std::time::Instant::now();
    let out = edgran(&[
        "run",
        &scene,
        "--events",
        &events.display().to_string(),
        "--summary",
        &summary.display().to_string(),
    ]);
    fails_with(out, &["plain"]);
    assert!(!events.exists());
    assert!(started.elapsed().as_secs() < 30);
    // Folders of outputs are made.
    let deep = dir.path("new/folder/events.csv");
    let out = edgran(&[
        "run",
        &scene_file(&dir, 0.001),
        "--events",
        &deep.display().to_string(),
    ]);
    ok(out);
    assert!(deep.exists());
}

#[test]
fn a_full_device_names_the_event_file() {
    if !std::path::Path::new("/dev/full").exists() {
        return;
    }
    let dir = Scratch::new("full");
    let out = edgran(&["run", &scene_file(&dir, 0.05), "--events", "/dev/full"]);
    fails_with(out, &["/dev/full", "os error 28"]);
}

/// The event file cut short where a file-size limit stops its writes
/// (what a full disk does to them, at any byte count): the run fails
/// naming the file, and the file ends on a whole row.
#[test]
fn an_event_file_cut_short_ends_on_a_whole_row() {
    use std::os::unix::process::CommandExt;
    let dir = Scratch::new("file-size-limit");
    let scene = scene_file(&dir, 0.5);
    // Inside the header, inside the second and the third 64 KiB buffer.
    for limit in [40u64, 100_000, 150_001] {
        let events = dir.path(&format!("events-{limit}.csv"));
        let mut run = std::process::Command::new(env!("CARGO_BIN_EXE_edgran"));
        run.args(["run", &scene, "--events"]).arg(&events);
        // SAFETY: between fork and exec only async-signal-safe calls.
        unsafe {
            run.pre_exec(move || {
                // A write past the limit then fails with EFBIG instead of
                // killing the process with SIGXFSZ.
                libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
                let cap = libc::rlimit {
                    rlim_cur: limit,
                    rlim_max: limit,
                };
                if libc::setrlimit(libc::RLIMIT_FSIZE, &cap) == 0 {
                    Ok(())
                } else {
                    Err(std::io::Error::last_os_error())
                }
            });
        }
        let name = events.display().to_string();
        fails_with(run.output().unwrap(), &[&name, "last whole row"]);
        let text = std::fs::read_to_string(&events).unwrap();
        assert!(text.len() as u64 <= limit, "{limit}: {} bytes", text.len());
        assert!(
            text.is_empty() || text.ends_with('\n'),
            "{limit}: a cut row"
        );
        let fields = |line: &str| line.split(',').count();
        if let Some(header) = text.lines().next() {
            assert!(
                text.lines().all(|l| fields(l) == fields(header)),
                "{limit}: a row of another width"
            );
        }
        if limit > 1 << 16 {
            assert!(
                text.lines().count() > 100,
                "{limit}: the rows before the cut"
            );
        }
    }
}

#[test]
fn merge_refuses_shards_of_an_edited_scene() {
    // Two shards of one sweep, the scene file edited between them (same
    // path, same arguments). Before, they merged.
    let dir = Scratch::new("merge");
    let scene = scene_file(&dir, 0.01);
    let shard = |k: usize| {
        let out = dir.path(&format!("s{k}.csv"));
        let args = [
            "sweep",
            &scene,
            "--vary",
            "field.amplitude=2.2e5:2.6e5:2",
            "--shard",
            &format!("{k}/2"),
            "--set",
            "run.sample_interval=1e-3",
            "-o",
            &out.display().to_string(),
        ];
        ok(edgran(&args));
        out
    };
    let s0 = shard(0);
    let text = std::fs::read_to_string(&scene).unwrap();
    std::fs::write(&scene, text.replace("density = 8960.0", "density = 8900.0")).unwrap();
    let s1 = shard(1);
    let merged = dir.path("all.csv");
    let out = edgran(&[
        "merge",
        &s0.display().to_string(),
        &s1.display().to_string(),
        "-o",
        &merged.display().to_string(),
    ]);
    fails_with(out, &["heading differs", "# scene content:"]);
}
