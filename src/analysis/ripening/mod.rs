//! Ripening diagnostics: clusters tracked across a series of snapshots and
//! the checks of interface-limited (Lifshitz-Slyozov-Wagner) ripening in
//! two dimensions, window by window (docs/coarsening.md, "Ripening
//! diagnostics").
//!
//! Owns the assembly of the diagnostics; each idea has its own file:
//!
//! - [`tracking`]: clusters followed by shared grains, with births,
//!   deaths, mergers and splits;
//! - [`growth`]: `dR/dt` of surviving clusters against `1/R` and the fit of
//!   `dR/dt = D (1/R_c - 1/R)`;
//! - [`wagner`]: the scaled size distribution against the 2D Wagner form
//!   and its Kolmogorov-Smirnov distance;
//! - [`mass`]: the clustered area `N <R>^2` and the gas density's excess
//!   over its late-time plateau;
//! - [`dissolution`]: the area of each dissolving cluster against time;
//!
//! Everything here works on cluster tables ([`ClusterRecord`]), so it can be
//! checked on synthetic histories; `edgran ripening` feeds it the clusters
//! of state files.

pub mod dissolution;
pub mod growth;
pub mod mass;
pub mod tracking;
pub mod wagner;

pub use dissolution::{dissolution_fits, DissolutionFit};
pub use growth::{fit_growth, growth_points, GrowthFit, GrowthPoint};
pub use mass::{
    default_plateau_start, gas_plateau, mass_series, GasPlateau, MassPoint, SnapshotCounts,
};
pub use tracking::{ClusterRecord, Track, TrackEnd, TrackEvent, TrackRow, Tracker, Tracks};
pub use wagner::{
    ks_critical, ks_distance, wagner_shape, ScaledSizes, WagnerLaw, BIN_WIDTH, KS_ALPHA,
};

use crate::error::{Error, Result};

/// A time window `[from, to]` (`to` excluded unless `closed`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    /// Start, s.
    pub from: f64,
    /// End, s.
    pub to: f64,
    /// Whether `to` itself belongs to the window.
    pub closed: bool,
}

impl Window {
    /// A closed window `[from, to]`.
    pub fn closed(from: f64, to: f64) -> Window {
        Window {
            from,
            to,
            closed: true,
        }
    }

    /// Whether time `t` lies in the window.
    pub fn contains(&self, t: f64) -> bool {
        t >= self.from && (t < self.to || (self.closed && t == self.to))
    }
}

/// `count` windows tiling `[first, last]`, equal in `t` or, with `log`, in
/// `ln t` (then `first` must be positive); each holds its start, the last
/// also its end.
pub fn equal_windows(first: f64, last: f64, count: usize, log: bool) -> Result<Vec<Window>> {
    if count == 0 {
        return Err(Error::Input("--windows must be at least 1".into()));
    }
    if !(first.is_finite() && last.is_finite() && last > first) {
        return Err(Error::Input(format!(
            "the snapshots span no time: [{first:?}, {last:?}] s"
        )));
    }
    if log && first <= 0.0 {
        return Err(Error::Input(format!(
            "--log-windows needs a first snapshot at t > 0, got {first:?} s (use linear windows or --window)"
        )));
    }
    let at = |k: usize| {
        let f = k as f64 / count as f64;
        if k == count {
            last
        } else if log {
            (first.ln() + f * (last.ln() - first.ln())).exp()
        } else {
            first + f * (last - first)
        }
    };
    Ok((0..count)
        .map(|k| Window {
            from: at(k),
            to: at(k + 1),
            closed: k + 1 == count,
        })
        .collect())
}

/// Settings of the diagnostics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RipeningOptions {
    /// A dissolving cluster's area is fitted over its last rows with
    /// `R <= dissolve_below * <R>`.
    pub dissolve_below: f64,
    /// Start of the gas plateau, s (`None`: the last quarter of the span).
    pub plateau_from: Option<f64>,
}

impl Default for RipeningOptions {
    fn default() -> Self {
        RipeningOptions {
            dissolve_below: 0.5,
            plateau_from: None,
        }
    }
}

/// Means over the snapshots of a window of the mass and gas columns.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MassWindow {
    /// Mean `N <R>^2`, m^2.
    pub n_mean_r2: f64,
    /// Mean grains in clusters.
    pub in_clusters: f64,
    /// Mean gas density, 1/m^2.
    pub gas_density: f64,
    /// Mean excess over the plateau, 1/m^2.
    pub gas_excess: f64,
}

/// The diagnostics of one window.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowReport {
    /// The window.
    pub window: Window,
    /// Snapshots in it.
    pub snapshots: usize,
    /// Mean over those snapshots of `<R>`, m (NaN with none).
    pub mean_radius: f64,
    /// Smallest and largest `<R>` of those snapshots, m.
    pub mean_radius_range: [f64; 2],
    /// `dR/dt` against `1/R`.
    pub growth_points: Vec<GrowthPoint>,
    /// Their fit (`None` with fewer than two points).
    pub growth: Option<GrowthFit>,
    /// Scaled sizes of every cluster.
    pub sizes: ScaledSizes,
    /// Scaled sizes without clusters that took part in a merger.
    pub sizes_without_mergers: ScaledSizes,
    /// Mass and gas means.
    pub mass: MassWindow,
    /// Fits of the dissolving clusters' areas.
    pub dissolution: Vec<DissolutionFit>,
    /// Dissolving clusters with fewer than three points to fit.
    pub dissolution_too_short: usize,
}

/// Every diagnostic of a tracked series.
#[derive(Debug, Clone, PartialEq)]
pub struct Ripening {
    /// Mass and gas of each snapshot.
    pub mass: Vec<MassPoint>,
    /// The coexistence gas density.
    pub plateau: GasPlateau,
    /// The windows.
    pub windows: Vec<WindowReport>,
}

/// The diagnostics of `tracks` (with `counts[k]` the grain counts of its
/// snapshot `k`) over `windows`.
pub fn analyse(
    tracks: &Tracks,
    counts: &[SnapshotCounts],
    windows: &[Window],
    options: &RipeningOptions,
) -> Ripening {
    let plateau_from = options
        .plateau_from
        .unwrap_or_else(|| default_plateau_start(&tracks.times));
    let plateau = gas_plateau(counts, plateau_from);
    let mass = mass_series(tracks, counts, &plateau);
    let law = WagnerLaw::new();
    let windows = windows
        .iter()
        .map(|w| window_report(tracks, &mass, w, options, &law))
        .collect();
    Ripening {
        mass,
        plateau,
        windows,
    }
}

/// The diagnostics of one window.
fn window_report(
    tracks: &Tracks,
    mass: &[MassPoint],
    window: &Window,
    options: &RipeningOptions,
    law: &WagnerLaw,
) -> WindowReport {
    let inside: Vec<usize> = (0..tracks.times.len())
        .filter(|&k| window.contains(tracks.times[k]))
        .collect();
    let (mut all, mut unmerged) = (Vec::new(), Vec::new());
    for &k in &inside {
        let mean = tracks.mean_radius[k];
        for row in tracks.clusters_at(k) {
            let u = row.radius / mean;
            all.push(u);
            if !tracks.track_of(row).in_merger() {
                unmerged.push(u);
            }
        }
    }
    let radii: Vec<f64> = inside.iter().map(|&k| tracks.mean_radius[k]).collect();
    let n = inside.len().max(1) as f64;
    let mean_of =
        |f: &dyn Fn(&MassPoint) -> f64| inside.iter().map(|&k| f(&mass[k])).sum::<f64>() / n;
    let growth_points = growth_points(tracks, window);
    let growth = fit_growth(&growth_points);
    let (dissolution, dissolution_too_short) =
        dissolution_fits(tracks, window, options.dissolve_below);
    WindowReport {
        window: *window,
        snapshots: inside.len(),
        mean_radius: if inside.is_empty() {
            f64::NAN
        } else {
            radii.iter().sum::<f64>() / n
        },
        mean_radius_range: radii
            .iter()
            .fold([f64::INFINITY, f64::NEG_INFINITY], |[a, b], &r| {
                [a.min(r), b.max(r)]
            }),
        growth_points,
        growth,
        sizes: ScaledSizes::new(all, inside.len(), law),
        sizes_without_mergers: ScaledSizes::new(unmerged, inside.len(), law),
        mass: MassWindow {
            n_mean_r2: mean_of(&|m| m.n_mean_r2),
            in_clusters: mean_of(&|m| m.in_clusters as f64),
            gas_density: mean_of(&|m| m.gas_density),
            gas_excess: mean_of(&|m| m.gas_excess),
        },
        dissolution,
        dissolution_too_short,
    }
}
