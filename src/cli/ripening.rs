//! `edgran ripening SNAPSHOTS...`: clusters tracked across a run's state
//! snapshots and the diagnostics of interface-limited ripening, window by
//! window (a thin shell around [`crate::analysis::ripening`]: arguments,
//! files, the report).

use crate::analysis::ripening::{
    analyse, equal_windows, ClusterRecord, Ripening, RipeningOptions, SnapshotCounts, Tracker,
    Tracks, Window,
};
use crate::analysis::state_clusters;
use crate::error::{Error, Result};
use crate::output::plot::tick;
use crate::output::ripening_plot::write_ripening_plots;
use crate::output::ripening_tables::{write_ripening_tables, TABLES};
use crate::output::{counted, read_state_csv, State};
use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Arguments of `edgran ripening`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Outputs in --out DIR: tracks.csv (one row per cluster per snapshot: \
track, time, size, R, centre, event continue/birth/merge/split/death), windows.csv (one row per \
window: D, R_c, KS distances, mass and gas, dissolving clusters), growth.csv, distribution.csv, \
mass.csv, dissolution.csv, dissolution-fits.csv, and the pictures growth, distribution, mass and \
dissolution as .png and .svg. Formulas: docs/coarsening.md, \"Ripening diagnostics\"."
)]
pub struct RipeningArgs {
    /// Snapshot state files (`state-t*.csv` of `edgran run --snapshots`),
    /// or folders holding them; ordered by their `# time =` line, not by
    /// name. At least two snapshots of the same grains.
    #[arg(required = true, value_name = "SNAPSHOT_DIR_OR_FILES")]
    pub inputs: Vec<PathBuf>,
    /// Neighbour reach of the clusters, as for `edgran clusters`.
    #[arg(long, value_name = "R", default_value_t = crate::model::charge::DIPOLE_CLUSTER_REACH)]
    pub reach: f64,
    /// Smallest cluster (grains) tracked, as for `edgran clusters`.
    #[arg(long = "min-cluster", value_name = "N", default_value_t = 2)]
    pub min_cluster: usize,
    /// Number of equal time windows between the first and the last
    /// snapshot (linear in t unless --log-windows).
    #[arg(long, value_name = "K", default_value_t = 4)]
    pub windows: usize,
    /// Make the --windows equal in ln t instead of t (needs t > 0).
    #[arg(long = "log-windows")]
    pub log_windows: bool,
    /// An explicit window `T0,T1` (s, closed); repeatable; replaces
    /// --windows.
    #[arg(long = "window", value_name = "T0,T1", value_parser = parse_window)]
    pub window: Vec<Window>,
    /// A merger is two or more earlier clusters each giving at least this
    /// share of its grains to one later cluster (a split: its time
    /// reverse).
    #[arg(long, value_name = "F", default_value_t = 0.25)]
    pub share: f64,
    /// A dissolving cluster's area is fitted over its last snapshots with
    /// R <= F <R>.
    #[arg(long = "dissolve-below", value_name = "F", default_value_t = 0.5)]
    pub dissolve_below: f64,
    /// The coexistence gas density is the mean gas density from this time
    /// on, s (default: the last quarter of the snapshots' time span).
    #[arg(long = "plateau-from", value_name = "T")]
    pub plateau_from: Option<f64>,
    /// Folder of the CSV tables and pictures.
    #[arg(long, value_name = "DIR", default_value = "ripening")]
    pub out: PathBuf,
}

/// `T0,T1`: two finite times with `T0 < T1`.
fn parse_window(text: &str) -> std::result::Result<Window, String> {
    let bad = || format!("expected T0,T1 (two times in s, T0 < T1), got `{text}`");
    let (a, b) = text.split_once(',').ok_or_else(bad)?;
    let t0: f64 = a.trim().parse().map_err(|_| bad())?;
    let t1: f64 = b.trim().parse().map_err(|_| bad())?;
    if t0.is_finite() && t1.is_finite() && t0 < t1 {
        Ok(Window::closed(t0, t1))
    } else {
        Err(bad())
    }
}

/// One snapshot read: its file, clusters and grain counts.
struct Snapshot {
    path: PathBuf,
    clusters: Vec<ClusterRecord>,
    counts: SnapshotCounts,
}

/// The state files named by `inputs`: files as given, and in each folder
/// every `state-t*.csv`; an error for a folder with none.
fn snapshot_files(inputs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for input in inputs {
        if !input.is_dir() {
            files.push(input.clone());
            continue;
        }
        let entries = std::fs::read_dir(input).map_err(|source| Error::Io {
            path: input.clone(),
            source,
        })?;
        let mut found: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with("state-t") && n.ends_with(".csv"))
            })
            .collect();
        if found.is_empty() {
            return Err(Error::Input(format!(
                "{}: no snapshot in it (no state-t*.csv file)",
                input.display()
            )));
        }
        found.sort();
        files.append(&mut found);
    }
    Ok(files)
}

/// Reads one snapshot and finds its clusters of at least `min_cluster`.
fn read_snapshot(path: &Path, reach: f64, min_cluster: usize) -> Result<(f64, Snapshot)> {
    let file = read_state_csv(path)?;
    let time = file.time.ok_or_else(|| {
        Error::Input(format!(
            "{}: no `# time = ...` line: snapshots are ordered by it",
            path.display()
        ))
    })?;
    let cell = file
        .cell
        .ok_or_else(|| Error::Input(format!("{}: no `# box = Lx Ly H` line", path.display())))?;
    let state = State {
        time,
        field: file.field.unwrap_or(f64::NAN),
        cell,
        grains: file.grains,
    };
    let clusters: Vec<ClusterRecord> = state_clusters(&state, reach)
        .iter()
        .filter(|c| c.size() >= min_cluster)
        .map(ClusterRecord::from)
        .collect();
    let counts = SnapshotCounts {
        time,
        grains: state.grains.len(),
        resting: state.resting_count(),
        box_area: cell[0] * cell[1],
    };
    let snapshot = Snapshot {
        path: path.to_path_buf(),
        clusters,
        counts,
    };
    Ok((time, snapshot))
}

/// Reads every snapshot, orders them by time and tracks their clusters;
/// errors name the file (fewer than two snapshots, equal times, other
/// grains).
fn track_snapshots(
    files: &[PathBuf],
    args: &RipeningArgs,
) -> Result<(Tracks, Vec<SnapshotCounts>)> {
    let mut snapshots = files
        .iter()
        .map(|p| read_snapshot(p, args.reach, args.min_cluster))
        .collect::<Result<Vec<_>>>()?;
    if snapshots.len() < 2 {
        return Err(Error::Input(format!(
            "{}: one snapshot only: ripening needs at least two times",
            files
                .first()
                .map_or(String::new(), |p| p.display().to_string())
        )));
    }
    snapshots.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut tracker = Tracker::new(args.share)?;
    let mut counts = Vec::with_capacity(snapshots.len());
    let grains = snapshots[0].1.counts.grains;
    for pair in snapshots.windows(2) {
        if pair[0].0 == pair[1].0 {
            return Err(Error::Input(format!(
                "{} and {}: the same time {:?} s",
                pair[0].1.path.display(),
                pair[1].1.path.display(),
                pair[0].0
            )));
        }
    }
    for (time, s) in &snapshots {
        if s.counts.grains != grains {
            return Err(Error::Input(format!(
                "{}: {} but {} has {}: not snapshots of the same run",
                s.path.display(),
                counted(s.counts.grains as u64, "grain"),
                snapshots[0].1.path.display(),
                grains
            )));
        }
        tracker.push(*time, &s.clusters)?;
        counts.push(s.counts);
    }
    Ok((tracker.finish(), counts))
}

/// The arguments that are numbers in a range.
fn check_args(args: &RipeningArgs) -> Result<()> {
    let bad =
        |key: &str, want: &str, v: f64| Err(Error::Input(format!("{key} must be {want}, got {v}")));
    if !(args.reach >= 0.0 && args.reach.is_finite()) {
        return bad("--reach", "a non-negative number", args.reach);
    }
    if !(args.share > 0.0 && args.share <= 1.0) {
        return bad("--share", "in (0, 1]", args.share);
    }
    if !(args.dissolve_below > 0.0 && args.dissolve_below.is_finite()) {
        return bad("--dissolve-below", "a positive number", args.dissolve_below);
    }
    if let Some(t) = args.plateau_from.filter(|t| !t.is_finite()) {
        return bad("--plateau-from", "a finite time in s", t);
    }
    if args.min_cluster < 1 {
        return bad("--min-cluster", "at least 1", args.min_cluster as f64);
    }
    Ok(())
}

/// Runs `edgran ripening`.
pub fn run(args: RipeningArgs) -> Result<()> {
    check_args(&args)?;
    super::outputs::check_folder(&args.out)?;
    let outputs: Vec<PathBuf> = TABLES
        .iter()
        .map(|n| args.out.join(n))
        .chain(
            crate::output::ripening_plot::PICTURES
                .iter()
                .flat_map(|n| ["png", "svg"].map(|e| args.out.join(format!("{n}.{e}")))),
        )
        .collect();
    super::outputs::check_files(outputs.iter().map(PathBuf::as_path))?;
    let files = snapshot_files(&args.inputs)?;
    let (tracks, counts) = track_snapshots(&files, &args)?;
    let (first, last) = (tracks.times[0], tracks.times[tracks.times.len() - 1]);
    let windows = if args.window.is_empty() {
        equal_windows(first, last, args.windows, args.log_windows)?
    } else {
        args.window.clone()
    };
    let options = RipeningOptions {
        dissolve_below: args.dissolve_below,
        plateau_from: args.plateau_from,
    };
    let ripening = analyse(&tracks, &counts, &windows, &options);
    write_ripening_tables(&args.out, &tracks, &ripening)?;
    write_ripening_plots(&args.out, &ripening, args.dissolve_below)?;
    let text = ripening_report(&args, files.len(), &tracks, &ripening);
    let mut stdout = std::io::stdout().lock();
    stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush())
        .map_err(|e| Error::Output(format!("standard output: {e}")))
}

/// The text `edgran ripening` prints: the settings, the tracks, the gas
/// plateau and a block per window.
pub fn ripening_report(args: &RipeningArgs, files: usize, tracks: &Tracks, r: &Ripening) -> String {
    let mut out = String::new();
    let (first, last) = (tracks.times[0], tracks.times[tracks.times.len() - 1]);
    let kind = if !args.window.is_empty() {
        "explicit windows".to_string()
    } else if args.log_windows {
        format!("{} equal in ln t", counted(args.windows as u64, "window"))
    } else {
        format!("{} equal in t", counted(args.windows as u64, "window"))
    };
    let _ = writeln!(
        out,
        "# {} from t = {first:?} to {last:?} s; reach {:?}, min cluster {}, merger share {:?}; {kind}",
        counted(files as u64, "snapshot"),
        args.reach,
        args.min_cluster,
        args.share
    );
    let rows = |e: &str| {
        tracks
            .rows
            .iter()
            .filter(|row| row.event.name() == e)
            .count()
    };
    let _ = writeln!(
        out,
        "tracks: {}; births {} (every cluster of the first snapshot among them), deaths {}, mergers {}, split pieces {}",
        tracks.tracks.len(),
        rows("birth"),
        rows("death"),
        rows("merge"),
        rows("split")
    );
    let p = &r.plateau;
    // One snapshot has no spread to give an error from.
    let error = if p.error.is_finite() {
        format!("+- {:.2e}", p.error)
    } else {
        "(no error from one snapshot)".to_string()
    };
    let _ = writeln!(
        out,
        "gas plateau (coexistence estimate): n_inf = {:.4e} {error} 1/m^2, mean of {} from t = {:?} s",
        p.density,
        counted(p.snapshots as u64, "snapshot"),
        p.from
    );
    for (k, w) in r.windows.iter().enumerate() {
        window_block(&mut out, k + 1, w);
    }
    let _ = writeln!(
        out,
        "# tables and pictures in {} (docs/coarsening.md, \"Ripening diagnostics\")",
        args.out.display()
    );
    out
}

/// The lines of one window of the report.
fn window_block(out: &mut String, k: usize, w: &crate::analysis::ripening::WindowReport) {
    let close = if w.window.closed { ']' } else { ')' };
    let _ = writeln!(
        out,
        "window {k}: t in [{}, {}{close} s, {}, <R> = {:.4e} m (from {:.4e} to {:.4e})",
        tick(&w.window.from),
        tick(&w.window.to),
        counted(w.snapshots as u64, "snapshot"),
        w.mean_radius,
        w.mean_radius_range[0],
        w.mean_radius_range[1]
    );
    match &w.growth {
        Some(g) => {
            let critical = if g.critical_radius.is_nan() {
                format!(
                    "no R_c (D/R_c = {:.2e} m/s <= 0: clusters of every size shrink)",
                    g.line.intercept
                )
            } else {
                format!(
                    "R_c = {:.4e} +- {:.2e} m, R_c/<R> = {:.3}",
                    g.critical_radius,
                    g.critical_radius_error,
                    g.critical_radius / w.mean_radius
                )
            };
            let _ = writeln!(
                out,
                "  growth dR/dt = D (1/R_c - 1/R): D = {:.4e} +- {:.2e} m^2/s, {critical} ({})",
                g.d,
                g.d_error,
                counted(g.line.points as u64, "point")
            );
        }
        None => {
            let _ = writeln!(out, "  growth: no fit (fewer than two finite differences)");
        }
    }
    for (name, s) in [
        ("all clusters", &w.sizes),
        ("without mergers", &w.sizes_without_mergers),
    ] {
        let verdict = if s.u.is_empty() {
            "no sample"
        } else if s.critical >= 1.0 {
            // A KS distance never exceeds 1: nothing could be rejected.
            "no verdict (too few clusters per snapshot for the test to reject any law)"
        } else if s.ks <= s.critical {
            "consistent with Wagner at 1%"
        } else {
            "not Wagner at 1%"
        };
        let _ = writeln!(
            out,
            "  sizes, {name}: {} u = R/<R> ({:.1} per snapshot), KS distance to Wagner {:.4} (critical {:.4}): {verdict}",
            s.u.len(),
            s.effective_n,
            s.ks,
            s.critical
        );
    }
    let _ = writeln!(
        out,
        "  mass: N<R>^2 = {:.4e} m^2, {:.1} grains in clusters; gas {:.4e} 1/m^2, excess over the plateau {:.4e} 1/m^2",
        w.mass.n_mean_r2, w.mass.in_clusters, w.mass.gas_density, w.mass.gas_excess
    );
    let n = w.dissolution.len();
    let mean = |f: &dyn Fn(&crate::analysis::ripening::DissolutionFit) -> f64| {
        w.dissolution.iter().map(f).sum::<f64>() / n as f64
    };
    let law = w.growth.map_or(String::new(), |g| {
        format!(" (-2 pi D = {:.4e})", -2.0 * std::f64::consts::PI * g.d)
    });
    if n == 0 {
        let _ = writeln!(
            out,
            "  dissolving: none fitted, {} with fewer than 3 points",
            w.dissolution_too_short
        );
        return;
    }
    let _ = writeln!(
        out,
        "  dissolving: {} fitted, {} with fewer than 3 points; mean dA/dt = {:.4e} m^2/s{law}, mean rms residual / A = {:.3}",
        counted(n as u64, "cluster"),
        w.dissolution_too_short,
        mean(&|f| f.slope()),
        mean(&|f| f.relative_residual())
    );
}
