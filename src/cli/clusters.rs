//! `edgran clusters STATE.csv [--since EARLY.csv]`: the cluster table of a
//! state file, and the grains exchanged between clusters and gas since an
//! earlier state of the same run; `--picture` draws its top view.

use crate::analysis::{cluster_turnover, state_clusters, summarize};
use crate::error::{Error, Result};
use crate::output::{counted, read_state_csv, write_top_view, GrainState, PictureOptions, State};
use std::fmt::Write as _;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `edgran clusters`.
#[derive(Debug, clap::Args)]
pub struct ClustersArgs {
    /// The state CSV (a snapshot, or any init file with a `radius` column).
    pub state: PathBuf,
    /// Neighbour reach: resting grains are connected when their centres lie
    /// within (a_i + a_j)(1 + reach) in the plane. Default 2^(1/3) - 1 =
    /// 0.26, the reach of the dipole kernel (a neighbour screens with at
    /// least half a contact's weight); the step kernel's own neighbours are
    /// those within its `screening.reach` (0.1 in the shipped scenes).
    #[arg(long, value_name = "R", default_value_t = crate::model::charge::DIPOLE_CLUSTER_REACH)]
    pub reach: f64,
    /// Smallest cluster (grains) listed and counted in the summary.
    #[arg(long = "min-cluster", value_name = "N", default_value_t = 2)]
    pub min_cluster: usize,
    /// The periodic box, m (overrides the file's `# box = Lx Ly H` line;
    /// needed when the file has none).
    #[arg(long = "box", value_name = "LX,LY", value_parser = parse_box)]
    pub cell: Option<[f64; 2]>,
    /// An earlier state of the same run (same grains, same order): also
    /// print how many grains moved between clusters and gas since then.
    #[arg(long, value_name = "EARLY.csv")]
    pub since: Option<PathBuf>,
    /// Also draw the state's top view (`.png` or `.svg`) like a snapshot's:
    /// each cluster of at least `--min-cluster` grains in its own colour,
    /// other resting grains black, fliers open, time and field in the
    /// caption.
    #[arg(long, value_name = "PICTURE")]
    pub picture: Option<PathBuf>,
    /// With `--picture`: the amplitude `E0` (V/m) for the caption (the
    /// amplitude in force at the state's time); without it the caption
    /// gives the file's instantaneous field `E(t)`.
    #[arg(long, value_name = "E0", requires = "picture")]
    pub amplitude: Option<f64>,
    /// With `--picture`: the lift-off field `E1` (V/m), to give the field in
    /// units of `E1`.
    #[arg(long, value_name = "E1", requires = "picture")]
    pub e1: Option<f64>,
}

/// `LX,LY`: two positive finite numbers.
fn parse_box(text: &str) -> std::result::Result<[f64; 2], String> {
    let bad = || format!("expected LX,LY (two positive sizes in m), got `{text}`");
    let (a, b) = text.split_once(',').ok_or_else(bad)?;
    let lx: f64 = a.trim().parse().map_err(|_| bad())?;
    let ly: f64 = b.trim().parse().map_err(|_| bad())?;
    if lx > 0.0 && ly > 0.0 && lx.is_finite() && ly.is_finite() {
        Ok([lx, ly])
    } else {
        Err(bad())
    }
}

/// The text `edgran clusters` prints: a CSV table `id,size,radius,x,y`
/// of the clusters of at least `min_cluster` grains (largest first), with
/// `#` lines before (the file, time, grain counts, settings) and after (the
/// summary).
pub fn clusters_report(state: &State, origin: &str, reach: f64, min_cluster: usize) -> String {
    let clusters = state_clusters(state, reach);
    let summary = summarize(&clusters, min_cluster);
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# {origin}: t = {:?} s, {}, {} resting; box {:?} x {:?} m; reach {reach:?}, min cluster {min_cluster}",
        state.time,
        counted(state.grains.len() as u64, "grain"),
        summary.resting,
        state.cell[0],
        state.cell[1],
    );
    out.push_str("id,size,radius,x,y\n");
    for (k, c) in clusters
        .iter()
        .filter(|c| c.size() >= min_cluster)
        .enumerate()
    {
        let _ = writeln!(
            out,
            "{},{},{:?},{:?},{:?}",
            k + 1,
            c.size(),
            c.radius,
            c.centre[0],
            c.centre[1]
        );
    }
    let _ = writeln!(
        out,
        "# clusters of at least {}: {}; mean radius {:?} m; largest {}; {} of {} in them",
        counted(min_cluster as u64, "grain"),
        summary.clusters,
        summary.mean_radius,
        counted(summary.largest as u64, "grain"),
        summary.in_clusters,
        counted(summary.resting as u64, "resting grain"),
    );
    out
}

/// Runs `edgran clusters`.
pub fn run(args: ClustersArgs) -> Result<()> {
    if !(args.reach >= 0.0 && args.reach.is_finite()) {
        return Err(Error::Input(format!(
            "--reach must be a non-negative number, got {}",
            args.reach
        )));
    }
    if let Some(path) = &args.picture {
        super::outputs::check_file(path)?;
    }
    let state = load_state(&args.state, args.cell)?;
    for (key, value) in [("--amplitude", args.amplitude), ("--e1", args.e1)] {
        if value.is_some_and(|v| !(v.is_finite() && v > 0.0)) {
            return Err(Error::Input(format!(
                "{key} must be a positive field in V/m, got {}",
                value.unwrap_or_default()
            )));
        }
    }
    if let Some(path) = &args.picture {
        let options = PictureOptions {
            amplitude: args.amplitude,
            e1: args.e1,
            clusters: Some(crate::output::ClusterColours {
                reach: args.reach,
                min_cluster: args.min_cluster,
            }),
            ..PictureOptions::default()
        };
        write_top_view(&state, path, &options)?;
    }
    let text = clusters_report(
        &state,
        &args.state.display().to_string(),
        args.reach,
        args.min_cluster,
    );
    let text = match &args.since {
        None => text,
        Some(path) => {
            let early = load_state(path, args.cell)?;
            if early.grains.len() != state.grains.len() {
                return Err(Error::Input(format!(
                    "--since {}: {} grains, but {} has {}: not states of the same run",
                    path.display(),
                    early.grains.len(),
                    args.state.display(),
                    state.grains.len()
                )));
            }
            let t = cluster_turnover(&early, &state, args.reach, args.min_cluster);
            format!(
                "{text}# since {} (t = {:?} s): of {} in clusters then, {} in clusters, {} alone, {}; of {} in clusters now, {} flying then\n",
                path.display(),
                early.time,
                counted(t.early_in_clusters as u64, "grain"),
                verb(t.stayed, "is", "are"),
                verb(t.resting_alone, "rests", "rest"),
                verb(t.left, "flies", "fly"),
                counted(t.late_in_clusters as u64, "grain"),
                verb(t.arrived_from_gas, "was", "were"),
            )
        }
    };
    let mut stdout = std::io::stdout().lock();
    stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush())
        .map_err(|e| Error::Output(format!("standard output: {e}")))
}

/// `n` and the verb agreeing with it: `1 is`, `2 are`.
fn verb(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// Reads a state CSV with its box: `--box` or the file's `# box` line.
fn load_state(path: &std::path::Path, cell: Option<[f64; 2]>) -> Result<State> {
    let file = read_state_csv(path)?;
    let cell = match (cell, file.cell) {
        (Some([lx, ly]), file_cell) => [lx, ly, file_cell.map_or(f64::NAN, |c| c[2])],
        (None, Some(c)) => c,
        (None, None) => {
            return Err(Error::Input(format!(
                "{}: no `# box = Lx Ly H` line: give the box with --box LX,LY",
                path.display()
            )))
        }
    };
    let outside = |g: &GrainState| {
        !(0.0..cell[0]).contains(&g.position.x) || !(0.0..cell[1]).contains(&g.position.y)
    };
    if let Some(k) = file.grains.iter().position(outside) {
        eprintln!(
            "warning: {}: grain {} lies outside the box [0, {:?}) x [0, {:?}); wrapping it",
            path.display(),
            k + 1,
            cell[0],
            cell[1]
        );
    }
    Ok(State {
        time: file.time.unwrap_or(f64::NAN),
        field: file.field.unwrap_or(f64::NAN),
        cell,
        grains: file.grains,
    })
}
