//! Growth rates of surviving clusters against their curvature, fitted to
//! the interface-limited law `dR/dt = D (1/R_c - 1/R)`.
//!
//! Owns the finite differences and the fit. A point is one track between
//! two consecutive snapshots `k, k+1` (a track never crosses a merger or a
//! split, so these are surviving clusters), counted in the window that
//! holds the midpoint of the interval:
//!
//! - `dR/dt = (R_{k+1} - R_k) / (t_{k+1} - t_k)`,
//! - `1/R` the mean of `1/R_k` and `1/R_{k+1}` (the trapezoid rule for the
//!   mean of `1/R` over the interval, which the law's integral needs),
//! - weight `w = dt^2 / (dR_k^2 + dR_{k+1}^2)` with `dR ∝ 1/R`: one grain
//!   of area `pi a^2` changes `R^2` by `a^2 / phi` (`phi` the packing
//!   fraction), so `R` by `a^2 / (2 phi R)`, the resolution of the
//!   difference (only relative weights matter).
//!
//! `R_c` grows within a window, and one straight line through the pooled
//! points would tilt with that drift (small and large clusters are not
//! sampled alike early and late), so the fit is
//! [`fit_parallel_lines`]: `dR/dt = a_k + b (1/R)` with one intercept per
//! pair of snapshots and a common slope. It gives `D = -b` and, from the
//! weighted mean intercept `a`, the window's `R_c = -b / a` (defined when
//! `a > 0`), their standard errors from the covariance of `(a, b)`
//! (first-order propagation).

use super::tracking::Tracks;
use super::Window;
use crate::analysis::line_fit::{fit_parallel_lines, LineFit};

/// One finite difference of one track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GrowthPoint {
    /// The track.
    pub track: usize,
    /// The snapshot the interval starts at.
    pub interval: usize,
    /// Midpoint of the interval, s.
    pub time: f64,
    /// Mean of the radii at both ends, m.
    pub radius: f64,
    /// Mean of `1/R` at both ends, 1/m.
    pub inverse_radius: f64,
    /// `dR/dt`, m/s.
    pub rate: f64,
    /// Relative weight of the point in the fit.
    pub weight: f64,
}

/// The finite differences of every track over consecutive snapshots whose
/// midpoint lies in `window`.
pub fn growth_points(tracks: &Tracks, window: &Window) -> Vec<GrowthPoint> {
    let mut points = Vec::new();
    for track in &tracks.tracks {
        for pair in track.rows.windows(2) {
            let (r0, r1) = (&tracks.rows[pair[0]], &tracks.rows[pair[1]]);
            let mid = 0.5 * (r0.time + r1.time);
            let dt = r1.time - r0.time;
            if !(window.contains(mid) && dt > 0.0 && r0.radius > 0.0 && r1.radius > 0.0) {
                continue;
            }
            let dr2 = r0.radius.powi(-2) + r1.radius.powi(-2);
            points.push(GrowthPoint {
                track: track.id,
                interval: r0.snapshot,
                time: mid,
                radius: 0.5 * (r0.radius + r1.radius),
                inverse_radius: 0.5 * (1.0 / r0.radius + 1.0 / r1.radius),
                rate: (r1.radius - r0.radius) / dt,
                weight: dt * dt / dr2,
            });
        }
    }
    points.sort_by(|a, b| a.time.total_cmp(&b.time).then(a.track.cmp(&b.track)));
    points
}

/// The fit of `dR/dt = D (1/R_c - 1/R)` over a window's points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GrowthFit {
    /// The line `dR/dt = a + b / R` (`a` the mean of the intercepts of the
    /// window's pairs of snapshots).
    pub line: LineFit,
    /// `D = -b`, m^2/s.
    pub d: f64,
    /// Standard error of `D`.
    pub d_error: f64,
    /// `R_c = -b/a`, m (NaN when `a <= 0`: no cluster grows at any size).
    pub critical_radius: f64,
    /// Standard error of `R_c` (NaN with it).
    pub critical_radius_error: f64,
}

/// Fits the growth law to `points`; `None` when no pair of snapshots has
/// two points at distinct `1/R`.
pub fn fit_growth(points: &[GrowthPoint]) -> Option<GrowthFit> {
    let line = fit_parallel_lines(
        points
            .iter()
            .map(|p| (p.interval, p.inverse_radius, p.rate, p.weight)),
    )?;
    let (a, b) = (line.intercept, line.slope);
    let (critical_radius, critical_radius_error) = if a > 0.0 {
        // R_c = -b/a: dR_c/db = -1/a, dR_c/da = b/a^2.
        let (gb, ga) = (-1.0 / a, b / (a * a));
        let var = gb * gb * line.var_slope
            + ga * ga * line.var_intercept
            + 2.0 * ga * gb * line.covariance;
        (-b / a, var.max(0.0).sqrt())
    } else {
        (f64::NAN, f64::NAN)
    };
    Some(GrowthFit {
        line,
        d: -b,
        d_error: line.slope_error(),
        critical_radius,
        critical_radius_error,
    })
}
