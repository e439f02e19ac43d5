//! Clustered mass and gas density against time, and the gas density's
//! excess over its coexistence value.
//!
//! Owns the per-snapshot bookkeeping of where the grains are: `N <R>^2`
//! (the clustered area up to `pi` in a monodisperse ensemble; constant in
//! Lifshitz-Slyozov-Wagner ripening), the summed cluster area `sum pi R^2`,
//! the grains in clusters, and the gas density `n` (grains not resting per
//! unit area of the box). The coexistence density `n_inf` is estimated as
//! the plateau the gas reaches late in the series: the mean of `n` over the
//! snapshots at or after a plateau time (by default the start of the last
//! quarter of the series' time span), with its standard error from the
//! scatter; the excess is `n - n_inf`.

use super::tracking::Tracks;
use std::f64::consts::PI;

/// The grain counts of one snapshot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SnapshotCounts {
    /// Snapshot time, s.
    pub time: f64,
    /// Grains in the state.
    pub grains: usize,
    /// Resting grains.
    pub resting: usize,
    /// Area `Lx Ly` of the box, m^2.
    pub box_area: f64,
}

impl SnapshotCounts {
    /// Gas density: grains not resting per unit area, 1/m^2.
    pub fn gas_density(&self) -> f64 {
        (self.grains - self.resting.min(self.grains)) as f64 / self.box_area
    }
}

/// Mass and gas at one snapshot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassPoint {
    /// Snapshot time, s.
    pub time: f64,
    /// Clusters `N`.
    pub clusters: usize,
    /// Their mean radius `<R>`, m.
    pub mean_radius: f64,
    /// `N <R>^2`, m^2.
    pub n_mean_r2: f64,
    /// `sum pi R^2` over the clusters, m^2.
    pub cluster_area: f64,
    /// Grains in clusters.
    pub in_clusters: usize,
    /// Gas density `n`, 1/m^2.
    pub gas_density: f64,
    /// `n - n_inf`, 1/m^2.
    pub gas_excess: f64,
}

/// The coexistence gas density, estimated as the late-time plateau.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GasPlateau {
    /// The plateau starts here, s.
    pub from: f64,
    /// Snapshots at or after `from`.
    pub snapshots: usize,
    /// Their mean gas density `n_inf`, 1/m^2.
    pub density: f64,
    /// Standard error of the mean (NaN with one snapshot).
    pub error: f64,
}

/// The default start of the plateau: the last quarter of the time span.
pub fn default_plateau_start(times: &[f64]) -> f64 {
    match (times.first(), times.last()) {
        (Some(&a), Some(&b)) => a + 0.75 * (b - a),
        _ => f64::NAN,
    }
}

/// The gas plateau over the snapshots at or after `from` (all of them if
/// none is that late).
pub fn gas_plateau(counts: &[SnapshotCounts], from: f64) -> GasPlateau {
    let mut late: Vec<f64> = counts
        .iter()
        .filter(|c| c.time >= from)
        .map(SnapshotCounts::gas_density)
        .collect();
    if late.is_empty() {
        late = counts.iter().map(SnapshotCounts::gas_density).collect();
    }
    let n = late.len() as f64;
    let mean = late.iter().sum::<f64>() / n.max(1.0);
    let error = if late.len() > 1 {
        (late.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt()
    } else {
        f64::NAN
    };
    GasPlateau {
        from,
        snapshots: late.len(),
        density: mean,
        error,
    }
}

/// The mass and gas of every snapshot (`counts[k]` belongs to snapshot `k`
/// of `tracks`), the excess over `plateau`.
pub fn mass_series(
    tracks: &Tracks,
    counts: &[SnapshotCounts],
    plateau: &GasPlateau,
) -> Vec<MassPoint> {
    counts
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let (mut n, mut area, mut grains) = (0usize, 0.0, 0usize);
            for row in tracks.clusters_at(k) {
                n += 1;
                area += PI * row.radius * row.radius;
                grains += row.size;
            }
            let mean = tracks.mean_radius.get(k).copied().unwrap_or(0.0);
            MassPoint {
                time: c.time,
                clusters: n,
                mean_radius: mean,
                n_mean_r2: n as f64 * mean * mean,
                cluster_area: area,
                in_clusters: grains,
                gas_density: c.gas_density(),
                gas_excess: c.gas_density() - plateau.density,
            }
        })
        .collect()
}
