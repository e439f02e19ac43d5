//! The `edgran` command line.
//!
//! Owns argument parsing, files, progress and Ctrl-C; every command is a
//! thin shell around the library.

mod accuracy;
mod clusters;
mod coarsening;
mod hysteresis;
mod long_run;
mod outputs;
mod progress;
mod ripening;
mod run;
mod sampling;
mod sweep;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Exact event-driven simulator of electrostatically driven granular media.
#[derive(Debug, Parser)]
#[command(name = "edgran", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a scene and stream its events.
    Run(run::RunArgs),
    /// Continue a run from its checkpoint (`run --checkpoint`), bit for
    /// bit as if it had not stopped.
    Resume(long_run::ResumeArgs),
    /// Print the clusters of resting grains in a state CSV.
    Clusters(clusters::ClustersArgs),
    /// Fit N(t) and `<R>(t)` of a time series to power laws and plot them.
    Coarsening(coarsening::CoarseningArgs),
    /// Track clusters across snapshots and test interface-limited ripening:
    /// dR/dt against 1/R, the Wagner size distribution, clustered mass and
    /// gas, dissolving areas, per time window.
    Ripening(ripening::RipeningArgs),
    /// Run a scene over a grid of parameters and seeds, one CSV row per run.
    Sweep(sweep::SweepArgs),
    /// Join the results files of the shards of a sweep.
    Merge(sweep::MergeArgs),
    /// Ramp the amplitude up from rest and back down; report E1, E2 and
    /// where clusters nucleate, and draw the gas fraction against E0.
    Hysteresis(hysteresis::HysteresisArgs),
    /// Map E1(f) and E2(f) over frequencies (runs in parallel) like the
    /// letter's Fig. 2.
    PhaseDiagram(hysteresis::PhaseDiagramArgs),
    /// Measure error against wall time of both integrators (CSV + picture).
    Accuracy(accuracy::AccuracyArgs),
}

/// Parses the arguments, runs the command, and maps errors to exit code 1
/// (clap exits with 2 on usage errors) and an interruption by SIGINT or
/// SIGTERM to 130 or 143.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    // The long-running commands see SIGINT and SIGTERM from the start (a
    // signal before the run begins stops it at its first check); the
    // quick ones keep the signals' default meaning.
    if !matches!(
        cli.command,
        Command::Clusters(_) | Command::Coarsening(_) | Command::Ripening(_) | Command::Merge(_)
    ) {
        progress::interrupt_flag();
    }
    let result = match cli.command {
        Command::Run(args) => run::run(args),
        Command::Resume(args) => long_run::resume(args),
        Command::Clusters(args) => clusters::run(args),
        Command::Coarsening(args) => coarsening::run(args),
        Command::Ripening(args) => ripening::run(args),
        Command::Sweep(args) => sweep::run(args),
        Command::Merge(args) => sweep::merge(args),
        Command::Hysteresis(args) => hysteresis::run_hysteresis(args),
        Command::PhaseDiagram(args) => hysteresis::run_phase_diagram(args),
        Command::Accuracy(args) => accuracy::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // SIGINT or SIGTERM: what was written is whole; 128 + the signal.
        Err(e @ crate::error::Error::Interrupted(_)) => {
            eprintln!("{e}");
            ExitCode::from(progress::interrupted_exit_code())
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
