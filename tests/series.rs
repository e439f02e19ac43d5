//! The time series (`edgran run --series`) against the event stream of the
//! same run (`--events`): every row's counts and sums are those of the
//! events in its interval, and its state columns follow from them.

use std::f64::consts::PI;

mod common;
use common::{e1, edgran, ok, Scratch, A, RHO};

/// A row of the event stream: time, kind, grain, charge after.
struct Event {
    t: f64,
    kind: String,
    i: usize,
    j: Option<usize>,
    q: f64,
}

fn events(text: &str) -> Vec<Event> {
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,kind,i,j,x,y,z,vx,vy,vz,q,vn"));
    lines
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            assert_eq!(f.len(), 12, "{line}");
            Event {
                t: f[0].parse().unwrap(),
                kind: f[1].to_string(),
                i: f[2].parse().unwrap(),
                j: (!f[3].is_empty()).then(|| f[3].parse().unwrap()),
                q: f[10].parse().unwrap(),
            }
        })
        .collect()
}

/// The series as named columns of numbers.
fn series(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

#[test]
fn series_columns_are_the_sums_of_the_event_stream() {
    // Sixty copper grains at rest at 1.5 E1, 10 Hz (slow enough for the
    // first flight to reach the top plate), with inelastic, rough plates:
    // grains lift, fly, collide, hit the top plate and settle.
    let n = 60;
    let (e0, f) = (1.5 * e1(), 10.0);
    let dir = Scratch::new("series");
    let scene = dir.path("gas.toml");
    std::fs::write(
        &scene,
        format!(
            "[cell]\ngap = 1.5e-3\nsize = [1e-3, 1e-3]\n\
             [field]\namplitude = {e0:?}\nfrequency = {f:?}\n\
             [grains]\ncount = {n}\nradius = {A:?}\ndensity = {RHO:?}\n\
             [contact]\nplate_restitution = 0.3\ngrain_restitution = 0.8\nsettle_speed = 0.03\n\
             plate_roughness = 0.3\n\
             [run]\nduration = 0.5\nsample_interval = 0.02\nseed = 4\n"
        ),
    )
    .unwrap();
    let (events_path, series_path) = (dir.path("events.csv"), dir.path("series.csv"));
    ok(edgran(&[
        "run".as_ref(),
        scene.as_os_str(),
        "--events".as_ref(),
        events_path.as_os_str(),
        "--series".as_ref(),
        series_path.as_os_str(),
    ]));
    let events = events(&std::fs::read_to_string(&events_path).unwrap());
    let (header, rows) = series(&std::fs::read_to_string(&series_path).unwrap());
    let col = |name: &str| header.iter().position(|h| h == name).expect(name);
    let (t, field, resting, flying) = (col("t"), col("field"), col("resting"), col("flying"));
    let (charge, current, collisions) = (col("charge_to_top"), col("current"), col("collisions"));
    assert_eq!(rows.len(), 26, "rows at 0, 20 ms, ..., 500 ms");
    assert_eq!(rows[0][resting], n as f64, "all at rest at t = 0");

    // The charge each grain carries, updated event by event: a top-plate
    // hit delivers the charge before it minus the charge after it.
    let mut q = vec![0.0; n];
    let mut next = 0;
    let mut totals = [0u64; 4];
    for k in 1..rows.len() {
        let (t0, t1) = (rows[k - 1][t], rows[k][t]);
        assert!((t1 - 0.02 * k as f64).abs() < 1e-12, "row {k} at {t1}");
        let (mut lifts, mut settles, mut pairs, mut delivered, mut scale) = (0, 0, 0, 0.0, 0.0);
        while next < events.len() && events[next].t <= t1 {
            let e = &events[next];
            assert!(e.t > t0 || k == 1, "events in time order");
            match e.kind.as_str() {
                "liftoff" => lifts += 1,
                "settle" => settles += 1,
                "collision" if e.j.is_some_and(|j| e.i < j) => pairs += 1,
                "top" => {
                    delivered += q[e.i] - e.q;
                    scale += q[e.i].abs() + e.q.abs();
                }
                _ => {}
            }
            q[e.i] = e.q;
            next += 1;
        }
        let row = &rows[k];
        let before = rows[k - 1][resting];
        assert_eq!(
            row[resting],
            before + settles as f64 - lifts as f64,
            "row {k}"
        );
        assert_eq!(row[resting] + row[flying], n as f64, "row {k}");
        assert_eq!(row[collisions], pairs as f64, "row {k}");
        assert!(
            (row[charge] - delivered).abs() <= 1e-12 * scale,
            "row {k}: charge to the top {} vs {delivered}",
            row[charge]
        );
        assert!(
            (row[current] - row[charge] / (t1 - t0)).abs() <= 1e-12 * row[current].abs(),
            "row {k}: current"
        );
        let e = e0 * (2.0 * PI * f * t1).sin();
        assert!(
            (row[field] - e).abs() <= 1e-9 * e0,
            "row {k}: field {} vs {e}",
            row[field]
        );
        totals[0] += lifts;
        totals[1] += settles;
        totals[2] += pairs;
        totals[3] += (scale > 0.0) as u64;
    }
    assert_eq!(next, events.len(), "no event after the last row");
    // The run exercised every column.
    assert!(totals[0] > 100 && totals[1] > 50, "{totals:?}");
    assert!(totals[2] > 10 && totals[3] > 10, "{totals:?}");
}
