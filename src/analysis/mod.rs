//! Analysis of snapshots and time series: clusters of resting grains, the
//! power laws of their coarsening and the diagnostics of their ripening.
//!
//! Owns no simulation state: every function here reads a
//! [`crate::output::State`], plain disks or a time series, so the engine,
//! the output sinks and the `edgran clusters`, `edgran coarsening` and
//! `edgran ripening` commands share one definition of a cluster.

pub mod accuracy;
pub mod clusters;
pub mod coarsening;
pub mod line_fit;
pub mod ripening;

pub use clusters::{
    cluster_radius, cluster_turnover, find_clusters, resting_neighbor_counts, state_clusters,
    summarize, Cluster, ClusterSummary, ClusterTurnover, PlaneDisk, HEXAGONAL_FRACTION,
};
pub use coarsening::{
    fit_coarsening, fit_power_law, parse_series_csv, read_series_csv, CoarseningFit,
    CoarseningSeries, PowerLawFit,
};
