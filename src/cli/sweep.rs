//! `edgran sweep SCENE --vary ...` and `edgran merge A.csv B.csv ...`.

use crate::error::{Error, Result};
use crate::experiments::sweep::{self, merge_results, Shard, SweepEnd, SweepGrid, Vary};
use crate::output::counted;
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `edgran sweep`.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// A varied key: `section.key=A:B:N` (N values from A to B, both
    /// included) or `section.key=v1,v2,...` (repeatable; the first varies
    /// slowest).
    #[arg(long = "vary", value_name = "SECTION.KEY=A:B:N|V1,V2,...")]
    pub vary: Vec<String>,
    /// Runs per grid point, each with its own seed.
    #[arg(long, value_name = "K", default_value_t = 1)]
    pub seeds: usize,
    /// Simulated duration of every run, s (overrides `run.duration`).
    #[arg(long, value_name = "T")]
    pub duration: Option<f64>,
    /// Override a scene key in every run, e.g. `--set grains.count=200`
    /// (repeatable; applied before the varied keys).
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    pub set: Vec<String>,
    /// Run only slice I of N (0 <= I < N): the runs whose index is I modulo
    /// N. Merge the shard files with `edgran merge`.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub jobs: Option<u64>,
    /// The results CSV.
    #[arg(short, long, value_name = "PATH")]
    pub output: PathBuf,
}

/// Arguments of `edgran merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// The shard files, in any order.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// The merged CSV: the file the unsharded sweep writes.
    #[arg(short, long, value_name = "PATH")]
    pub output: PathBuf,
}

/// Checks the whole sweep, then runs the shard and writes its rows.
pub fn run(args: SweepArgs) -> Result<()> {
    let shard = match &args.shard {
        Some(text) => Shard::parse(text)?,
        None => Shard::WHOLE,
    };
    let varies = args
        .vary
        .iter()
        .map(|spec| Vary::parse(spec))
        .collect::<Result<Vec<_>>>()?;
    let grid = SweepGrid::new(varies, args.seeds)?;
    let mut sets = args.set.clone();
    if let Some(d) = args.duration {
        sets.push(format!("run.duration={d:?}"));
    }
    let prepared = sweep::prepare_sweep(&args.scene, &sets, grid)?;
    super::outputs::check_file(&args.output)?;
    let file = std::fs::File::create(&args.output).map_err(|source| Error::Io {
        path: args.output.clone(),
        source,
    })?;
    let stop = super::progress::interrupt_flag();
    let planned = (0..prepared.grid.run_count())
        .filter(|&k| shard.holds(k))
        .count();
    let bar = super::progress::progress_bar(
        planned as u64,
        "{elapsed_precise} [{bar:40}] {pos}/{len} runs, eta {eta}",
    );
    let started = Instant::now();
    let jobs = args.jobs.map(|n| n as usize);
    let report = sweep::run_sweep(
        &prepared,
        shard,
        jobs,
        std::io::BufWriter::new(file),
        &stop,
        &mut |_, _| {
            if let Some(bar) = &bar {
                bar.inc(1);
            }
        },
    );
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let report = report?;
    let wall = started.elapsed().as_secs_f64();
    // A shard is named only when the sweep is sharded.
    let of_sweep = if shard == Shard::WHOLE {
        String::new()
    } else {
        format!(
            " (shard {}/{} of a sweep of {})",
            shard.index,
            shard.count,
            counted(prepared.grid.run_count() as u64, "run")
        )
    };
    let _ = writeln!(
        std::io::stderr(),
        "wrote {} of {}{of_sweep} to {} in {wall:.3} s wall, {:.3} s of run time",
        report.written,
        counted(report.planned as u64, "run"),
        args.output.display(),
        report.run_wall_time,
    );
    match report.end {
        SweepEnd::Completed => Ok(()),
        SweepEnd::Interrupted => Err(Error::Interrupted(format!(
            "{} holds the first {} of {} rows",
            args.output.display(),
            report.written,
            report.planned
        ))),
    }
}

/// Reads the shard files, checks them and writes the merged file.
pub fn merge(args: MergeArgs) -> Result<()> {
    super::outputs::check_file(&args.output)?;
    let files = args
        .files
        .iter()
        .map(|path| {
            std::fs::read_to_string(path)
                .map(|text| (path.display().to_string(), text))
                .map_err(|source| Error::Io {
                    path: path.clone(),
                    source,
                })
        })
        .collect::<Result<Vec<_>>>()?;
    let merged = merge_results(&files)?;
    std::fs::write(&args.output, merged).map_err(|source| Error::Io {
        path: args.output.clone(),
        source,
    })
}
