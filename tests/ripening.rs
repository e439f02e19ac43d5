//! The ripening diagnostics (`edgran ripening`, docs/coarsening.md,
//! "Ripening diagnostics") on synthetic cluster histories with known laws:
//! an LSW ensemble evolved in the test gives the growth law, the Wagner
//! form and linear dissolution back; hand-built mergers and splits are
//! recorded; a non-Wagner law is rejected; the command runs on state files.

use edgran::analysis::ripening::{
    analyse, equal_windows, ks_critical, ks_distance, ClusterRecord, RipeningOptions, ScaledSizes,
    SnapshotCounts, TrackEnd, TrackEvent, Tracker, Tracks, WagnerLaw, Window, WindowReport,
};
use edgran::output::{GrainState, State};
use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Normal};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::path::Path;

mod common;
use common::{edgran, fails_with, ok, Scratch};

/// The 2D interface-limited Wagner form, unnormalised, written here from
/// the law (not taken from the crate).
fn wagner(u: f64) -> f64 {
    if u <= 0.0 || u >= 2.0 {
        0.0
    } else {
        u * (2.0 - u).powi(-4) * (-2.0 * u / (2.0 - u)).exp()
    }
}

/// The Wagner CDF on a grid by the trapezoid rule (200 000 cells), and its
/// inverse by bisection in the table: the test's own quadrature.
struct WagnerSampler {
    u: Vec<f64>,
    cdf: Vec<f64>,
}

impl WagnerSampler {
    fn new() -> Self {
        let cells = 200_000;
        let h = 2.0 / cells as f64;
        let u: Vec<f64> = (0..=cells).map(|k| k as f64 * h).collect();
        let mut cdf = vec![0.0; cells + 1];
        for k in 0..cells {
            cdf[k + 1] = cdf[k] + 0.5 * h * (wagner(u[k]) + wagner(u[k + 1]));
        }
        let norm = cdf[cells];
        cdf.iter_mut().for_each(|c| *c /= norm);
        WagnerSampler { u, cdf }
    }

    /// `G^-1(p)`, linear between the nodes.
    fn inverse(&self, p: f64) -> f64 {
        let k = self
            .cdf
            .partition_point(|&c| c < p)
            .clamp(1, self.u.len() - 1);
        let (c0, c1) = (self.cdf[k - 1], self.cdf[k]);
        let f = if c1 > c0 { (p - c0) / (c1 - c0) } else { 0.0 };
        self.u[k - 1] + f * (self.u[k] - self.u[k - 1])
    }
}

#[test]
fn the_wagner_law_is_normalised_with_mean_one() {
    let law = WagnerLaw::new();
    // Simpson's rule on [0, 2] with 20 000 cells.
    let cells = 20_000;
    let h = 2.0 / cells as f64;
    let (mut mass, mut mean) = (0.0, 0.0);
    for k in 0..cells {
        let (a, m, b) = (k as f64 * h, (k as f64 + 0.5) * h, (k + 1) as f64 * h);
        mass += h / 6.0 * (law.density(a) + 4.0 * law.density(m) + law.density(b));
        mean += h / 6.0 * (a * law.density(a) + 4.0 * m * law.density(m) + b * law.density(b));
    }
    assert!((mass - 1.0).abs() < 1e-9, "{mass}");
    assert!((mean - 1.0).abs() < 1e-9, "{mean}");
    assert_eq!(law.density(2.5), 0.0);
    // The crate's CDF against the test's own table.
    let own = WagnerSampler::new();
    for p in [0.01, 0.1, 0.5, 0.9, 0.99] {
        assert!((law.cdf(own.inverse(p)) - p).abs() < 1e-6, "{p}");
    }
}

/// The LSW ensemble: `n` radii drawn from the Wagner form with mean
/// `r0`, evolved by `dR/dt = D (1/R_c - 1/R)`.
///
/// Area conservation fixes `R_c`: the clustered area `sum pi R^2` moves as
/// `2 pi sum R dR/dt = 2 pi D sum (R/R_c - 1) = 2 pi D (sum R / R_c - N)`,
/// which vanishes for `R_c = sum R / N = <R>` over the surviving clusters
/// (a cluster removed at `R -> 0` takes no area with it). The law is
/// integrated in `R^2`, `d(R^2)/dt = 2 D (R/R_c - 1)`, regular at `R -> 0`
/// (forward Euler, steps a hundredth of the snapshot interval); a cluster
/// whose `R^2` reaches 0 is removed. With `<R>^2 = D t / 2` (the law's
/// scaling), the ensemble starts at `t = 2 r0^2 / D`.
struct Ensemble {
    radius: Vec<f64>,
    alive: Vec<bool>,
    d: f64,
}

impl Ensemble {
    fn mean_radius(&self) -> f64 {
        let (s, n) = self
            .radius
            .iter()
            .zip(&self.alive)
            .filter(|p| *p.1)
            .fold((0.0, 0), |(s, n), (r, _)| (s + r, n + 1));
        s / n as f64
    }

    fn step(&mut self, dt: f64) {
        let rc = self.mean_radius();
        for (r, alive) in self.radius.iter_mut().zip(self.alive.iter_mut()) {
            if *alive {
                let r2 = *r * *r + 2.0 * self.d * dt * (*r / rc - 1.0);
                if r2 <= 0.0 {
                    *alive = false;
                    *r = 0.0;
                } else {
                    *r = r2.sqrt();
                }
            }
        }
    }

    /// The cluster table: cluster `j` owns grains `j * BLOCK ..` as many as
    /// `R^2 / r0^2 * 20` (its size, so that the fit's weights see a cluster
    /// made of grains); the centres are not used.
    fn table(&self, grains_per_r2: f64) -> Vec<ClusterRecord> {
        const BLOCK: usize = 1 << 20;
        (0..self.radius.len())
            .filter(|&j| self.alive[j])
            .map(|j| {
                let s = ((self.radius[j].powi(2) * grains_per_r2).round() as usize).max(1);
                ClusterRecord {
                    members: (j * BLOCK..j * BLOCK + s).collect(),
                    radius: self.radius[j],
                    centre: [0.0, 0.0],
                }
            })
            .collect()
    }
}

/// The tracks of the LSW ensemble (1500 radii with `D = 1`, `<R> = 1` at
/// `t = 2`, snapshots every 0.01 to `t = 8`), its grain counts and its own
/// `(t, <R>)` at every snapshot.
fn lsw_history(d: f64, r0: f64) -> (Tracks, Vec<SnapshotCounts>, Vec<(f64, f64)>) {
    let n = 1500;
    let sampler = WagnerSampler::new();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(21);
    let radius: Vec<f64> = (0..n)
        .map(|_| r0 * sampler.inverse(rng.random::<f64>()))
        .collect();
    let mut ensemble = Ensemble {
        alive: vec![true; n],
        radius,
        d,
    };
    let (t_start, t_end, every, substeps) = (2.0 * r0 * r0 / d, 8.0 * r0 * r0 / d, 0.01, 100);
    let mut tracker = Tracker::new(0.25).unwrap();
    let mut counts = Vec::new();
    let mut history = Vec::new();
    let snapshots = ((t_end - t_start) / every).round() as usize;
    for k in 0..=snapshots {
        let t = t_start + k as f64 * every;
        if k > 0 {
            for _ in 0..substeps {
                ensemble.step(every / substeps as f64);
            }
        }
        tracker.push(t, &ensemble.table(20.0 / (r0 * r0))).unwrap();
        counts.push(SnapshotCounts {
            time: t,
            grains: 100_000,
            resting: 90_000,
            box_area: 1.0,
        });
        history.push((t, ensemble.mean_radius()));
    }
    (tracker.finish(), counts, history)
}

/// The growth fit of one window of the LSW ensemble against the law and
/// the ensemble's own `(t, <R>)`.
fn check_lsw_growth(w: &Window, report: &WindowReport, history: &[(f64, f64)], d: f64) {
    let in_w: Vec<f64> = history
        .iter()
        .filter(|h| w.contains(h.0))
        .map(|h| h.1)
        .collect();
    let (lo, hi) = in_w
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
    let mean = in_w.iter().sum::<f64>() / in_w.len() as f64;
    // D: the fit lets R_c drift from one pair of snapshots to the next,
    // so what remains is the discretisation of the finite differences:
    // over one interval R changes by dt |dR/dt| / R, a few percent for
    // the smallest clusters that carry weight (w ~ R^2), and the
    // trapezoid rule for the mean of 1/R errs at second order in that,
    // below 1% of D.
    let g = report.growth.expect("a growth fit");
    assert!(
        (g.d / d - 1.0).abs() <= 0.01 + 3.0 * g.d_error / d,
        "window {w:?}: D = {} +- {}",
        g.d,
        g.d_error
    );
    // R_c: the window's R_c is D over the mean of D / R_c(t), a mean of
    // R_c(t) = <R>(t) over the window, so it lies within the spread of
    // <R> over the window, as the mean <R> does.
    let drift = hi / lo - 1.0;
    let rc_tol = drift + 3.0 * g.critical_radius_error / mean + 0.01;
    assert!(
        g.critical_radius >= lo * (1.0 - 0.01) - 3.0 * g.critical_radius_error
            && g.critical_radius <= hi * (1.0 + 0.01) + 3.0 * g.critical_radius_error,
        "window {w:?}: R_c = {} +- {} outside <R> in [{lo}, {hi}]",
        g.critical_radius,
        g.critical_radius_error
    );
    assert!(
        (g.critical_radius / mean - 1.0).abs() <= rc_tol,
        "window {w:?}: R_c / <R> = {}",
        g.critical_radius / mean
    );
    assert!((report.mean_radius / mean - 1.0).abs() < 1e-12);
}

/// The scaled sizes and the dissolving areas of one window of the LSW
/// ensemble.
fn check_lsw_sizes_and_dissolution(
    w: &Window,
    report: &WindowReport,
    history: &[(f64, f64)],
    d: f64,
    below: f64,
) {
    // The scaled sizes stay Wagner (the law's attractor, drawn at the start).
    let s = &report.sizes;
    assert!(
        s.ks < s.critical,
        "window {w:?}: KS {} >= {}",
        s.ks,
        s.critical
    );
    assert!((s.mean() - 1.0).abs() < 1e-9, "mean u {}", s.mean());
    // Dissolving areas: dA/dt = 2 pi D (R/R_c - 1) lies in
    // [-2 pi D, -2 pi D (1 - below)] over the fitted points, and over
    // such a stretch the area departs from a straight line by at most
    // a fraction below / (4 (1 - below)) of its first value.
    let two_pi_d = 2.0 * std::f64::consts::PI * d;
    assert!(
        !report.dissolution.is_empty(),
        "window {w:?}: no dissolving cluster"
    );
    for f in &report.dissolution {
        let slope = f.slope();
        assert!(
            slope >= -two_pi_d * 1.01 && slope <= -two_pi_d * (1.0 - below) * 0.99,
            "track {}: dA/dt = {slope}",
            f.track
        );
        assert!(
            f.relative_residual() < below / (4.0 * (1.0 - below)),
            "track {}",
            f.track
        );
        // Sharper: the fitted slope is a mean of 2 pi D (u - 1) over the
        // stretch, u = R/<R> falling about linearly in t, so it is close to
        // 2 pi D (mean u - 1), with u from the ensemble's own <R>(t) (the
        // bend of u(t) and the weights of the least-squares slope: 3%).
        let u_mean = f
            .points
            .iter()
            .map(|&(t, a)| {
                let rc = history
                    .iter()
                    .find(|h| h.0 == t)
                    .expect("a snapshot time")
                    .1;
                (a / std::f64::consts::PI).sqrt() / rc
            })
            .sum::<f64>()
            / f.points.len() as f64;
        let want = two_pi_d * (u_mean - 1.0);
        assert!(
            (slope / want - 1.0).abs() < 0.03,
            "track {}: dA/dt = {slope}, 2 pi D (<u> - 1) = {want}",
            f.track
        );
    }
}

#[test]
fn an_lsw_ensemble_gives_back_its_law() {
    let (d, r0) = (1.0, 1.0);
    let (t_start, t_end) = (2.0 * r0 * r0 / d, 8.0 * r0 * r0 / d);
    let (tracks, counts, history) = lsw_history(d, r0);
    // Pure ripening: no merger, no split.
    assert!(tracks
        .rows
        .iter()
        .all(|r| !matches!(r.event, TrackEvent::Merge | TrackEvent::Split)));
    // Windows equal in ln t: R_c ~ t^(1/2) changes by the same factor in each.
    let windows = equal_windows(t_start, t_end, 6, true).unwrap();
    let below = 0.3;
    let options = RipeningOptions {
        dissolve_below: below,
        plateau_from: None,
    };
    let r = analyse(&tracks, &counts, &windows, &options);
    for (w, report) in windows.iter().zip(&r.windows) {
        check_lsw_growth(w, report, &history, d);
        check_lsw_sizes_and_dissolution(w, report, &history, d, below);
    }
    // Area conservation: N <R>^2 ... the clustered area sum pi R^2 stays
    // (to the Euler steps' accuracy) what it was.
    let (a0, a1) = (
        r.mass[0].cluster_area,
        r.mass[r.mass.len() - 1].cluster_area,
    );
    assert!((a1 / a0 - 1.0).abs() < 0.01, "{a0} -> {a1}");
}

#[test]
fn a_non_wagner_law_is_rejected() {
    let law = WagnerLaw::new();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let n = 300;
    let scaled = |r: Vec<f64>| {
        let mean = r.iter().sum::<f64>() / r.len() as f64;
        r.iter().map(|x| x / mean).collect::<Vec<f64>>()
    };
    let uniform = scaled((0..n).map(|_| rng.random::<f64>()).collect());
    let normal = Normal::<f64>::new(0.0, 0.5).unwrap();
    let lognormal = scaled((0..n).map(|_| normal.sample(&mut rng).exp()).collect());
    let critical = ks_critical(n as f64, 0.01);
    for (name, u) in [("uniform", &uniform), ("log-normal", &lognormal)] {
        let d = ks_distance(u, |x| law.cdf(x));
        assert!(d > critical, "{name}: KS {d} <= {critical}");
        let sizes = ScaledSizes::new(u.clone(), 1, &law);
        assert!(sizes.ks > sizes.critical, "{name}");
    }
    // The positive control: the same size drawn from Wagner passes.
    let sampler = WagnerSampler::new();
    let wagner_u: Vec<f64> = (0..n)
        .map(|_| sampler.inverse(rng.random::<f64>()))
        .collect();
    assert!(ks_distance(&wagner_u, |x| law.cdf(x)) < critical);
}

fn record(members: std::ops::Range<usize>, radius: f64) -> ClusterRecord {
    ClusterRecord {
        members: members.collect(),
        radius,
        centre: [radius, 0.0],
    }
}

fn with(mut c: ClusterRecord, extra: std::ops::Range<usize>) -> ClusterRecord {
    c.members.extend(extra);
    c
}

/// Three snapshots built by hand: at t = 1 clusters A, B (to merge), C (to
/// dissolve), D (to split), F and G (G gives F 2 of its 20 grains: 10%, not
/// a merger); at t = 2 their successors and a new cluster; at t = 3 only
/// the merger and one half of D.
fn hand_built_tracks() -> Tracks {
    let mut tracker = Tracker::new(0.25).unwrap();
    let first = [
        record(0..20, 1.0),
        record(20..40, 1.0),
        record(100..110, 0.7),
        record(200..230, 1.2),
        record(500..540, 1.4),
        record(600..620, 1.0),
    ];
    tracker.push(1.0, &first).unwrap();
    let second = [
        record(0..40, 1.4),                     // A + B
        with(record(100..110, 0.72), 300..301), // C and a grain from the gas
        record(200..215, 0.85),                 // D, first half
        record(215..230, 0.85),                 // D, second half
        record(400..405, 0.5),                  // a new cluster
        with(record(500..540, 1.42), 600..602), // F and 2 grains of G
        record(602..620, 0.95),                 // G
    ];
    tracker.push(2.0, &second).unwrap();
    let third = [record(0..40, 1.4), record(200..215, 0.8)];
    tracker.push(3.0, &third).unwrap();
    assert!(tracker.push(3.0, &third).is_err(), "times must increase");
    tracker.finish()
}

#[test]
fn hand_built_mergers_splits_births_and_deaths_are_recorded() {
    let t = hand_built_tracks();
    let at = |k: usize| {
        t.rows
            .iter()
            .filter(|r| r.snapshot == k)
            .collect::<Vec<_>>()
    };
    let first_rows = at(0);
    assert!(first_rows.iter().all(|r| r.event == TrackEvent::Birth));
    let id = |k: usize| first_rows[k].track;
    let second_rows = at(1);
    let events: Vec<(TrackEvent, Vec<usize>)> = second_rows
        .iter()
        .map(|r| (r.event, r.from.clone()))
        .collect();
    assert_eq!(
        events,
        vec![
            (TrackEvent::Merge, vec![id(0), id(1)]),
            (TrackEvent::Continue, vec![id(2)]),
            (TrackEvent::Split, vec![id(3)]),
            (TrackEvent::Split, vec![id(3)]),
            (TrackEvent::Birth, vec![]),
            (TrackEvent::Continue, vec![id(4)]),
            (TrackEvent::Continue, vec![id(5)]),
        ]
    );
    assert_eq!(second_rows[1].track, id(2));
    assert_eq!(second_rows[5].track, id(4));
    assert_eq!(t.tracks[id(0)].end, TrackEnd::Merged);
    assert_eq!(t.tracks[id(1)].end, TrackEnd::Merged);
    assert_eq!(t.tracks[id(3)].end, TrackEnd::Split);
    assert!(t.tracks[second_rows[0].track].in_merger() && t.tracks[id(0)].in_merger());
    assert!(!t.tracks[id(2)].in_merger());
    // t = 3: C, the second half of D, the new cluster, F and G are gone
    // (death rows, size 0, by track id); the merger and the first half stay.
    let third_rows = at(2);
    let deaths: Vec<usize> = third_rows
        .iter()
        .filter(|r| r.event == TrackEvent::Death)
        .map(|r| r.track)
        .collect();
    let mut want = vec![
        id(2),
        second_rows[3].track,
        second_rows[4].track,
        id(4),
        id(5),
    ];
    want.sort_unstable();
    assert_eq!(deaths, want);
    assert!(third_rows
        .iter()
        .filter(|r| r.event == TrackEvent::Death)
        .all(|r| r.size == 0 && r.radius == 0.0));
    assert_eq!(
        third_rows[..2].iter().map(|r| r.event).collect::<Vec<_>>(),
        vec![TrackEvent::Continue, TrackEvent::Continue]
    );
    assert_eq!(t.tracks[id(2)].end, TrackEnd::Dissolved);
}

const A: f64 = 17.5e-6;

/// Resting grains on a hexagonal patch of `shells` rings (spacing `2a`).
fn patch(centre: [f64; 2], shells: i32) -> Vec<GrainState> {
    let mut grains = Vec::new();
    for q in -shells..=shells {
        for r in -shells..=shells {
            if (q + r).abs() > shells {
                continue;
            }
            let x = centre[0] + 2.0 * A * (q as f64 + 0.5 * r as f64);
            let y = centre[1] + 2.0 * A * (3f64.sqrt() / 2.0) * r as f64;
            grains.push(GrainState {
                position: Vector3::new(x, y, A),
                velocity: Vector3::zeros(),
                radius: A,
                charge: 0.0,
                resting: true,
            });
        }
    }
    // Innermost rings first, so that a shrinking patch keeps its first grains.
    grains.sort_by(|a, b| {
        let d = |g: &GrainState| (g.position.x - centre[0]).hypot(g.position.y - centre[1]);
        d(a).total_cmp(&d(b))
    });
    grains
}

/// Grain `g` lifted into the gas.
fn fly(mut g: GrainState, k: usize) -> GrainState {
    g.position.z = 2e-4 + 1e-6 * k as f64;
    g.velocity = Vector3::new(0.0, 0.0, 0.1);
    g.resting = false;
    g
}

/// A patch of 37 grains that stays, one of 19 that shrinks to 7 and then
/// dissolves, one of 7 that dissolves at once; 63 grains in all, the lost
/// ones flying.
fn write_snapshots(dir: &Path) {
    let big = patch([1.5e-3, 1.5e-3], 3);
    let mid = patch([5e-3, 2e-3], 2);
    let small = patch([3e-3, 5.5e-3], 1);
    // (time, grains of `mid` still resting, `small` resting)
    for (time, mid_kept, small_kept) in [
        (1.0, 19, true),
        (2.0, 7, false),
        (5.0, 0, false),
        (10.0, 0, false),
    ] {
        let mut grains = big.clone();
        grains.extend(
            mid.iter()
                .enumerate()
                .map(|(k, &g)| if k < mid_kept { g } else { fly(g, k) }),
        );
        grains.extend(
            small
                .iter()
                .enumerate()
                .map(|(k, &g)| if small_kept { g } else { fly(g, k) }),
        );
        let state = State {
            time,
            field: 0.0,
            cell: [7e-3, 7e-3, 1.5e-3],
            grains,
        };
        state
            .write_csv_file(&dir.join(format!("state-t{time:?}.csv")))
            .unwrap();
    }
}

/// The `(time, event, size)` of every row of a tracks CSV, checking its
/// header and that the rows run in time order.
fn track_events(path: &Path) -> Vec<(String, String, String)> {
    let tracks = std::fs::read_to_string(path).unwrap();
    let rows: Vec<&str> = tracks.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(rows[0], "track,snapshot,time,event,size,radius,x,y,from");
    let cells: Vec<Vec<&str>> = rows[1..].iter().map(|r| r.split(',').collect()).collect();
    let times: Vec<f64> = cells.iter().map(|c| c[2].parse().unwrap()).collect();
    assert!(times.windows(2).all(|p| p[0] <= p[1]), "{tracks}");
    cells
        .iter()
        .map(|c| (c[2].to_string(), c[3].to_string(), c[4].to_string()))
        .collect()
}

/// Every picture of `edgran ripening` in `out` is a PNG and an SVG.
fn assert_pictures(out: &Path) {
    for name in ["growth", "distribution", "mass", "dissolution"] {
        let png = std::fs::read(out.join(format!("{name}.png"))).unwrap();
        assert!(
            png.starts_with(b"\x89PNG") && png.len() > 1000,
            "{name}.png"
        );
        let svg = std::fs::read_to_string(out.join(format!("{name}.svg"))).unwrap();
        assert!(svg.contains("<svg"), "{name}.svg");
    }
}

/// The bytes of every table of `edgran ripening` in `out`.
fn tables(out: &Path) -> Vec<Vec<u8>> {
    edgran::output::ripening_tables::TABLES
        .iter()
        .map(|n| std::fs::read(out.join(n)).unwrap())
        .collect()
}

#[test]
fn the_command_tracks_state_files_and_writes_every_output() {
    let scratch = Scratch::new("ripening-command");
    let snaps = scratch.path("snap");
    std::fs::create_dir_all(&snaps).unwrap();
    write_snapshots(&snaps);
    let out = scratch.path("out");
    let run = || {
        ok(edgran(&[
            "ripening".as_ref(),
            snaps.as_os_str(),
            "--windows".as_ref(),
            "2".as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
        ]))
    };
    let text = String::from_utf8(run()).unwrap();
    assert!(
        text.contains("4 snapshots from t = 1.0 to 10.0 s"),
        "{text}"
    );
    assert!(text.contains("deaths 2"), "{text}");
    assert!(text.contains("window 2"), "{text}");
    // Window 2 sees one or two clusters per snapshot: the 1% critical
    // value 1.628 / (sqrt n + 0.12 + 0.11 / sqrt n) exceeds 1 for n below
    // about 2.2, and a KS distance never does, so the test cannot reject.
    let window2 = text.split("window 2").nth(1).unwrap();
    assert!(
        window2.contains("all clusters") && window2.contains("no verdict (too few clusters"),
        "{text}"
    );
    // Ordered by time, not by name (state-t10.0.csv sorts before state-t2.0.csv).
    let events = |t: &str| -> Vec<(String, String)> {
        track_events(&out.join("tracks.csv"))
            .into_iter()
            .filter(|c| c.0 == t)
            .map(|c| (c.1, c.2))
            .collect()
    };
    let pair = |e: &str, s: &str| (e.to_string(), s.to_string());
    assert_eq!(
        events("1.0"),
        vec![pair("birth", "37"), pair("birth", "19"), pair("birth", "7")]
    );
    assert_eq!(
        events("2.0"),
        vec![
            pair("continue", "37"),
            pair("continue", "7"),
            pair("death", "0")
        ]
    );
    assert_eq!(
        events("5.0"),
        vec![pair("continue", "37"), pair("death", "0")]
    );
    assert_eq!(events("10.0"), vec![pair("continue", "37")]);
    // The gas: 63 - 37 - 7 = 19 grains flying at t = 2 over 49 mm^2.
    let mass = std::fs::read_to_string(out.join("mass.csv")).unwrap();
    let row2 = mass.lines().find(|l| l.starts_with("2.0,")).unwrap();
    let gas: f64 = row2.split(',').nth(6).unwrap().parse().unwrap();
    assert!((gas - 19.0 / 49e-6).abs() < 1e-6 * gas, "{row2}");
    assert_pictures(&out);
    // Same input, same bytes.
    let before = tables(&out);
    assert_eq!(String::from_utf8(run()).unwrap(), text);
    assert!(before == tables(&out));
}

#[test]
fn bad_snapshot_inputs_name_the_file() {
    let scratch = Scratch::new("ripening-errors");
    let empty = scratch.path("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let out = scratch.path("out");
    let run = |inputs: &[&Path]| {
        let mut args: Vec<&std::ffi::OsStr> = vec!["ripening".as_ref()];
        args.extend(inputs.iter().map(|p| p.as_os_str()));
        args.extend(["--out".as_ref(), out.as_os_str()]);
        edgran(&args)
    };
    let e = empty.display().to_string();
    fails_with(run(&[empty.as_path()]), &["no snapshot", &e]);
    let snaps = scratch.path("snap");
    std::fs::create_dir_all(&snaps).unwrap();
    write_snapshots(&snaps);
    let one = snaps.join("state-t1.0.csv");
    fails_with(
        run(&[one.as_path()]),
        &["one snapshot only", &one.display().to_string()],
    );
    let bad = snaps.join("state-t3.0.csv");
    std::fs::write(&bad, "# time = 3.0\nx,y\n1,2\n").unwrap();
    fails_with(
        run(&[snaps.as_path()]),
        &[&bad.display().to_string(), "missing column"],
    );
    let missing = snaps.join("state-t99.csv");
    fails_with(
        run(&[one.as_path(), missing.as_path()]),
        &[&missing.display().to_string()],
    );
    std::fs::remove_file(&bad).unwrap();
    // An output folder that cannot be made: a file in its way (the failed
    // runs above made the folder, empty).
    std::fs::remove_dir_all(&out).unwrap();
    std::fs::write(&out, "in the way").unwrap();
    fails_with(run(&[snaps.as_path()]), &[&out.display().to_string()]);
    // Windows: none, backwards, or in ln t from t <= 0.
    std::fs::remove_file(&out).unwrap();
    let with = |extra: &[&str]| {
        let mut args: Vec<&std::ffi::OsStr> = vec!["ripening".as_ref(), snaps.as_os_str()];
        args.extend(extra.iter().map(std::ffi::OsStr::new));
        args.extend(["--out".as_ref(), out.as_os_str()]);
        edgran(&args)
    };
    fails_with(with(&["--windows", "0"]), &["--windows"]);
    assert_eq!(with(&["--window", "5,2"]).status.code(), Some(2));
    fails_with(with(&["--share", "0"]), &["--share"]);
    let text = String::from_utf8(ok(with(&["--window", "1,3", "--window", "2,10"]))).unwrap();
    assert!(
        text.contains("explicit windows") && text.contains("window 2: t in [2, 10] s, 3 snapshots"),
        "{text}"
    );
    let text = String::from_utf8(ok(with(&["--windows", "2", "--log-windows"]))).unwrap();
    assert!(text.contains("2 windows equal in ln t"), "{text}");
    let help = String::from_utf8(ok(edgran(&["ripening", "--help"]))).unwrap();
    assert!(
        help.contains("--window") && help.contains("Ripening diagnostics"),
        "{help}"
    );
}
