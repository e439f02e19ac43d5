//! Runs stopped before their end (SIGINT, SIGTERM, or a monitor that says
//! stop): what `run`, `sweep`, `hysteresis`, `phase-diagram` and
//! `accuracy` wrote is whole rows, flushed, the reports say the run was
//! interrupted, and every command exits alike, with 128 + the signal's
//! number (130 after SIGINT, 143 after SIGTERM), as a shell reports a
//! process the signal killed.
//!
//! The commands are stopped with a signal once they have started writing;
//! the library paths by a [`RunMonitor`] that returns false.

use edgran::engine::{Counters, RunEnd, RunMonitor, Simulation};
use edgran::output::EventCsvWriter;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{e1, Scratch, A, RHO};

/// A byte buffer that stays readable while a writer owns a handle to it.
#[derive(Clone, Default)]
struct Shared(std::rc::Rc<std::cell::RefCell<Vec<u8>>>);

impl std::io::Write for Shared {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.borrow_mut().extend_from_slice(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// Stops the run at its `after`-th tick.
struct StopAfter {
    ticks: u32,
    after: u32,
}

impl RunMonitor for StopAfter {
    fn tick(&mut self, _time: f64, _counters: &Counters) -> bool {
        self.ticks += 1;
        self.ticks < self.after
    }
}

/// A busy scene: `n` copper grains at rest at 1.3 E1, 40 Hz, rough
/// inelastic plates, a separation floor (pressed pairs would stop the
/// run), for `duration` seconds.
fn busy_scene(n: usize, duration: f64, sample_interval: f64) -> String {
    let e0 = 1.3 * e1();
    format!(
        "[cell]\ngap = 1.5e-3\nsize = [3e-3, 3e-3]\n\
         [field]\namplitude = {e0:?}\nfrequency = 40.0\n\
         [grains]\ncount = {n}\nradius = {A:?}\ndensity = {RHO:?}\n\
         [contact]\nplate_restitution = 0.5\ngrain_restitution = 0.8\nsettle_speed = 5e-3\n\
         plate_roughness = 0.3\nmin_separation_speed = 5e-3\n\
         [screening]\nenabled = true\n\
         [run]\nduration = {duration:?}\nsample_interval = {sample_interval:?}\nseed = 1\n"
    )
}

/// The rows of a CSV file (comment lines, `#`, left out), asserting that
/// it ends with a whole line and that every row has as many
/// comma-separated fields as the first.
fn whole_rows(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).expect("written");
    assert!(
        text.ends_with('\n'),
        "{}: a cut row at the end",
        path.display()
    );
    let lines: Vec<String> = rows_of(&text).map(String::from).collect();
    let fields = lines[0].split(',').count();
    for (k, line) in lines.iter().enumerate() {
        assert_eq!(
            line.split(',').count(),
            fields,
            "{}: line {} is not a whole row: {line}",
            path.display(),
            k + 1
        );
    }
    lines
}

/// The lines of `text` that are not comments.
fn rows_of(text: &str) -> impl Iterator<Item = &str> {
    text.lines().filter(|l| !l.starts_with('#'))
}

/// The number of whole rows in `path` (0 while it does not exist).
fn line_count(path: &Path) -> usize {
    let text = std::fs::read(path).unwrap_or_default();
    let whole = text.iter().rposition(|&c| c == b'\n').map_or(0, |k| k + 1);
    rows_of(&String::from_utf8_lossy(&text[..whole])).count()
}

/// Starts `edgran args`, waits until `ready()` (at most a minute), sends
/// `signal`, and returns the stderr of the command once it has ended,
/// after checking its exit code: 130 for SIGINT, 143 for SIGTERM. A
/// command still running `patience` after the signal is killed, and the
/// test fails.
fn signal(
    args: &[&std::ffi::OsStr],
    ready: impl Fn() -> bool,
    patience: Duration,
    signal: libc::c_int,
) -> String {
    let mut child: Child = Command::new(env!("CARGO_BIN_EXE_edgran"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    let started = Instant::now();
    while !ready() {
        let ended = child.try_wait().unwrap();
        if ended.is_some() || started.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            let out = child.wait_with_output().unwrap();
            panic!(
                "the command ended ({ended:?}) or was not ready in a minute:\n{}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    // SAFETY: a signal to the child this test started and has not reaped.
    let sent = unsafe { libc::kill(child.id() as libc::pid_t, signal) };
    assert_eq!(sent, 0, "signal {signal} sent");
    let signalled = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if signalled.elapsed() > patience {
            let _ = child.kill();
            let _ = child.wait();
            panic!("the command was still running {patience:?} after SIGINT: killed");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().expect("the command ends");
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    let code = if signal == libc::SIGINT { 130 } else { 143 };
    assert_eq!(out.status.code(), Some(code), "stderr:\n{err}");
    err
}

/// `edgran run` of a busy scene with events, series and summary files,
/// stopped by SIGINT once rows are on disk; returns the scratch folder
/// and the command's stderr.
fn interrupted_run(name: &str, sample_interval: f64) -> (Scratch, String) {
    interrupted_run_by(name, sample_interval, libc::SIGINT)
}

/// [`interrupted_run`] stopped by `sig`.
fn interrupted_run_by(name: &str, sample_interval: f64, sig: libc::c_int) -> (Scratch, String) {
    let dir = Scratch::new(name);
    let scene = dir.path("busy.toml");
    std::fs::write(&scene, busy_scene(500, 20.0, sample_interval)).unwrap();
    let (events, series, summary) = (
        dir.path("events.csv"),
        dir.path("series.csv"),
        dir.path("summary.json"),
    );
    let args = [
        "run".as_ref(),
        scene.as_os_str(),
        "--events".as_ref(),
        events.as_os_str(),
        "--series".as_ref(),
        series.as_os_str(),
        "--summary".as_ref(),
        summary.as_os_str(),
    ];
    // The event writer flushes 64 KiB at a time: rows on disk mean the run
    // is under way.
    let ready = || line_count(&events) > 10 && line_count(&series) >= 2;
    let err = signal(&args, ready, Duration::from_secs(30), sig);
    (dir, err)
}

#[test]
fn an_interrupted_run_writes_whole_rows_and_says_so() {
    for (name, sig) in [("run", libc::SIGINT), ("run-sigterm", libc::SIGTERM)] {
        run_stopped_by(name, sig);
    }
}

/// A run stopped by `sig`: whole rows, the summary marked interrupted.
fn run_stopped_by(name: &str, sig: libc::c_int) {
    // Samples 50 ms apart: tens of thousands of events between samples.
    let (dir, err) = interrupted_run_by(name, 0.05, sig);
    let (events, series, summary) = (
        dir.path("events.csv"),
        dir.path("series.csv"),
        dir.path("summary.json"),
    );
    assert!(err.contains("(interrupted)"), "stderr:\n{err}");
    let rows = whole_rows(&events);
    assert_eq!(rows[0], "t,kind,i,j,x,y,z,vx,vy,vz,q,vn");
    let times: Vec<f64> = rows[1..]
        .iter()
        .map(|r| r.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(times.windows(2).all(|w| w[0] <= w[1]), "time order");
    whole_rows(&series);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    assert_eq!(json["interrupted"], serde_json::Value::Bool(true));
    let t = json["simulated_time"].as_f64().unwrap();
    let last = *times.last().unwrap();
    assert!(
        t >= last && t < 20.0,
        "simulated {t} s, last event at {last} s"
    );
    // Every event the summary counts is in the stream: it was flushed.
    let counted: u64 = json["events"]
        .as_object()
        .unwrap()
        .values()
        .map(|v| v.as_u64().unwrap())
        .sum();
    assert_eq!(counted as usize, times.len());
}

/// The monitor is asked every 4096 calendar entries counted across the
/// engine's runs from sample to sample, so close samples do not hide a
/// Ctrl-C.
#[test]
fn an_interrupted_run_with_close_samples_stops() {
    // Samples 1 ms apart: fewer than 4096 calendar entries between two.
    let (_dir, err) = interrupted_run("run-close-samples", 0.001);
    assert!(err.contains("(interrupted)"), "stderr:\n{err}");
}

#[test]
fn an_interrupted_sweep_keeps_the_rows_of_its_finished_runs() {
    for (name, sig) in [("sweep", libc::SIGINT), ("sweep-sigterm", libc::SIGTERM)] {
        sweep_stopped_by(name, sig);
    }
}

/// A sweep stopped by `sig`: the rows of its finished runs, in order.
fn sweep_stopped_by(name: &str, sig: libc::c_int) {
    let dir = Scratch::new(name);
    let scene = dir.path("busy.toml");
    std::fs::write(&scene, busy_scene(300, 0.5, 0.005)).unwrap();
    let out = dir.path("sweep.csv");
    let args = [
        "sweep".as_ref(),
        scene.as_os_str(),
        "--vary".as_ref(),
        "field.frequency=30:50:40".as_ref(),
        "--jobs".as_ref(),
        "1".as_ref(),
        "-o".as_ref(),
        out.as_os_str(),
    ];
    let err = signal(
        &args,
        || line_count(&out) >= 2,
        Duration::from_secs(60),
        sig,
    );
    assert!(err.contains("interrupted"), "stderr:\n{err}");
    let rows = whole_rows(&out);
    let written = rows.len() - 1;
    assert!((1..40).contains(&written), "{written} rows");
    assert!(
        err.contains(&format!("holds the first {written} of 40 rows")),
        "stderr:\n{err}"
    );
    for (k, row) in rows[1..].iter().enumerate() {
        assert_eq!(
            row.split(',').next(),
            Some(k.to_string().as_str()),
            "run order"
        );
    }
}

#[test]
fn an_interrupted_hysteresis_loop_keeps_its_finished_steps() {
    for (name, sig) in [
        ("hysteresis", libc::SIGINT),
        ("hysteresis-sigterm", libc::SIGTERM),
    ] {
        hysteresis_stopped_by(name, sig);
    }
}

/// A hysteresis loop stopped by `sig`: its finished steps, whole.
fn hysteresis_stopped_by(name: &str, sig: libc::c_int) {
    let dir = Scratch::new(name);
    let scene = dir.path("busy.toml");
    std::fs::write(&scene, busy_scene(300, 1.0, 0.01)).unwrap();
    let out = dir.path("loop.csv");
    let args = [
        "hysteresis".as_ref(),
        scene.as_os_str(),
        "--from".as_ref(),
        "1.2".as_ref(),
        "--to".as_ref(),
        "1.6".as_ref(),
        "--steps".as_ref(),
        "50".as_ref(),
        "--dwell".as_ref(),
        "0.5".as_ref(),
        "--e1-units".as_ref(),
        "-o".as_ref(),
        out.as_os_str(),
    ];
    let err = signal(
        &args,
        || line_count(&out) >= 2,
        Duration::from_secs(60),
        sig,
    );
    assert!(err.contains("(interrupted)"), "stderr:\n{err}");
    let rows = whole_rows(&out);
    assert!(rows[0].starts_with("direction,amplitude"), "{}", rows[0]);
    assert!((2..101).contains(&rows.len()), "{} steps", rows.len() - 1);
}

#[test]
fn an_interrupted_phase_diagram_keeps_its_finished_frequencies() {
    for (k, sig) in [libc::SIGINT, libc::SIGTERM].into_iter().enumerate() {
        let dir = Scratch::new(&format!("phase-diagram-{k}"));
        let scene = dir.path("busy.toml");
        std::fs::write(&scene, busy_scene(300, 1.0, 0.01)).unwrap();
        let out = dir.path("pd.csv");
        let args = [
            "phase-diagram".as_ref(),
            scene.as_os_str(),
            "--fmin".as_ref(),
            "20".as_ref(),
            "--fmax".as_ref(),
            "60".as_ref(),
            "--points".as_ref(),
            "20".as_ref(),
            "--from".as_ref(),
            "1.2".as_ref(),
            "--to".as_ref(),
            "1.6".as_ref(),
            "--steps".as_ref(),
            "50".as_ref(),
            "--dwell".as_ref(),
            "0.5".as_ref(),
            "--e1-units".as_ref(),
            "--threads".as_ref(),
            "1".as_ref(),
            "-o".as_ref(),
            out.as_os_str(),
        ];
        // The table is written at the end: stop once the output exists
        // and the loops are under way.
        let started = Instant::now();
        let ready = || out.exists() && started.elapsed() > Duration::from_millis(500);
        let err = signal(&args, ready, Duration::from_secs(60), sig);
        assert!(err.contains("interrupted"), "stderr:\n{err}");
        let rows = whole_rows(&out);
        assert!(rows.len() < 21, "{} rows of 20 frequencies", rows.len() - 1);
    }
}

#[test]
fn an_interrupted_accuracy_study_keeps_its_finished_cases() {
    for (k, sig) in [libc::SIGINT, libc::SIGTERM].into_iter().enumerate() {
        let dir = Scratch::new(&format!("accuracy-{k}"));
        let out = dir.path("out");
        let csv = out.join("accuracy.csv");
        let args: Vec<&std::ffi::OsStr> = vec![
            "accuracy".as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
            "--tolerances".as_ref(),
            "0,1e-6".as_ref(),
            "--dts".as_ref(),
            "1e-5".as_ref(),
            "--hits".as_ref(),
            "10".as_ref(),
            "--gas-grains".as_ref(),
            "30".as_ref(),
            "--gas-seeds".as_ref(),
            "2".as_ref(),
            "--gas-duration".as_ref(),
            "0.005".as_ref(),
            "--chaos-hits".as_ref(),
            "20".as_ref(),
            "--chaos-duration".as_ref(),
            "0.01".as_ref(),
        ];
        // Stopped after its first case: the CSV holds whole rows.
        let err = signal(&args, || csv.exists(), Duration::from_secs(120), sig);
        assert!(err.contains("interrupted"), "stderr:\n{err}");
        // Quoted notes hold commas: read as CSV, every record whole.
        let text = std::fs::read_to_string(&csv).unwrap();
        assert!(text.ends_with('\n'), "a cut row at the end");
        let records: Vec<csv::StringRecord> = csv::Reader::from_reader(text.as_bytes())
            .records()
            .collect::<Result<_, _>>()
            .expect("whole records of as many fields as the header");
        assert!(!records.is_empty(), "the first case's rows");
        assert!(
            !out.join("accuracy.png").exists(),
            "stopped before the picture"
        );
    }
}

#[test]
fn a_monitor_that_says_stop_ends_runs_sweeps_and_loops_as_interrupted() {
    let text = busy_scene(300, 100.0, 1.0);
    let scene = edgran::scene::from_toml_str(&text, "busy", Path::new("."), &[]).unwrap();
    // A run: the stream written so far is whole rows once flushed.
    let mut sim = Simulation::new(&scene).unwrap();
    let buffer = Shared::default();
    let mut csv = EventCsvWriter::new(std::io::BufWriter::new(buffer.clone())).unwrap();
    let end = sim
        .run(&mut csv, &mut StopAfter { ticks: 0, after: 3 })
        .unwrap();
    assert_eq!(end, RunEnd::Interrupted);
    assert!(sim.time() < 100.0);
    csv.flush().unwrap();
    let text = String::from_utf8(buffer.0.borrow().clone()).unwrap();
    assert!(text.ends_with('\n'));
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len() as u64, csv.rows() + 1, "header and every row");
    assert!(csv.rows() > 0);
    assert!(lines.iter().all(|l| l.split(',').count() == 12));
    // A hysteresis loop stops at the step it is in and says so.
    let stairs = edgran::experiments::hysteresis::Staircase {
        from: 1.2,
        to: 1.6,
        unit: e1(),
        steps: 5,
        dwell: 0.5,
        frequency: 40.0,
        samples: 2,
    };
    let mut steps = 0;
    let lp = edgran::experiments::hysteresis::run_loop(
        &scene,
        &stairs,
        &mut |_| {
            steps += 1;
            Ok(())
        },
        &mut StopAfter { ticks: 0, after: 3 },
    )
    .unwrap();
    assert!(lp.interrupted);
    assert!(lp.steps.len() < 10);
    assert_eq!(lp.steps.len(), steps);
}
