//! The `edgran` command line.
//!
//! Owns argument parsing, files, progress and Ctrl-C; every command is a
//! thin shell around the library.

mod accuracy;
mod clusters;
mod coarsening;
mod run;
mod sampling;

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
    /// Print the clusters of resting grains in a state CSV.
    Clusters(clusters::ClustersArgs),
    /// Fit N(t) and `<R>(t)` of a time series to power laws and plot them.
    Coarsening(coarsening::CoarseningArgs),
    /// Measure error against wall time of both integrators (CSV + picture).
    Accuracy(accuracy::AccuracyArgs),
}

/// Parses the arguments, runs the command, and maps errors to exit code 1
/// (clap exits with 2 on usage errors).
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) => run::run(args),
        Command::Clusters(args) => clusters::run(args),
        Command::Coarsening(args) => coarsening::run(args),
        Command::Accuracy(args) => accuracy::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
