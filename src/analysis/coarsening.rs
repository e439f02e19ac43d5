//! Coarsening laws: power-law fits of the number of clusters `N(t)` and
//! their mean radius `<R>(t)` (the letter reports `<R> ~ t^(1/2)` and
//! `N ~ t^(-1)` in vacuum).
//!
//! Owns the reading of a run's time-series CSV (the columns `t`, `clusters`
//! and `mean_radius`, found by name) and the least-squares fit of
//! `log y = a + b log t` with standard errors from the residuals.

use crate::analysis::line_fit::fit_line;
use crate::error::{Error, Result};
use std::path::Path;

/// The columns of a time series that the coarsening fit uses.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CoarseningSeries {
    /// Time `t`, s (column `t`).
    pub t: Vec<f64>,
    /// Number of clusters `N` (column `clusters`).
    pub clusters: Vec<f64>,
    /// Mean cluster radius `<R>`, m (column `mean_radius`).
    pub mean_radius: Vec<f64>,
}

impl CoarseningSeries {
    /// The same series with time counted from `origin` (`t - origin`),
    /// e.g. from a quench: power laws of coarsening hold in the time since
    /// the field was changed, not since the run began.
    pub fn counted_from(&self, origin: f64) -> CoarseningSeries {
        CoarseningSeries {
            t: self.t.iter().map(|t| t - origin).collect(),
            ..self.clone()
        }
    }
}

/// A fit `y = A t^b`, from least squares on `log y = a + b log t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerLawFit {
    /// Exponent `b`.
    pub exponent: f64,
    /// Standard error of `b` from the residuals (NaN with two points).
    pub exponent_error: f64,
    /// Intercept `a = ln A`.
    pub log_prefactor: f64,
    /// Standard error of `a` (NaN with two points).
    pub log_prefactor_error: f64,
    /// Points used.
    pub points: usize,
    /// Earliest and latest time used, s.
    pub span: [f64; 2],
}

impl PowerLawFit {
    /// Prefactor `A = exp(a)`.
    pub fn prefactor(&self) -> f64 {
        self.log_prefactor.exp()
    }

    /// The fitted `A t^b`.
    pub fn value(&self, t: f64) -> f64 {
        (self.log_prefactor + self.exponent * t.ln()).exp()
    }
}

/// The fits of both series over one window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoarseningFit {
    /// `N(t) ~ t^b` (`None` with fewer than two usable points).
    pub clusters: Option<PowerLawFit>,
    /// `<R>(t) ~ t^b` (`None` with fewer than two usable points).
    pub mean_radius: Option<PowerLawFit>,
}

/// Reads the time-series CSV in the file `path` (see [`parse_series_csv`]).
pub fn read_series_csv(path: &Path) -> Result<CoarseningSeries> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_series_csv(&text, &path.display().to_string())
}

/// Parses a time-series CSV; `origin` names it in errors. The header names
/// the columns; `t`, `clusters` and `mean_radius` are required, any others
/// are ignored. Lines starting with `#` and blank lines are skipped. A
/// value that is empty or `nan` is kept as NaN (and skipped by the fit);
/// any other text that is not a number is an error.
pub fn parse_series_csv(text: &str, origin: &str) -> Result<CoarseningSeries> {
    let err = |m: String| Error::Input(format!("{origin}: {m}"));
    let mut reader = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .flexible(false)
        .from_reader(text.as_bytes());
    let header = reader
        .headers()
        .map_err(|e| err(format!("bad header: {e}")))?
        .clone();
    let column = |name: &str| {
        header.iter().position(|h| h == name).ok_or_else(|| {
            err(format!(
                "no column `{name}` in the header (need t, clusters, mean_radius)"
            ))
        })
    };
    let cols = [column("t")?, column("clusters")?, column("mean_radius")?];
    let mut series = CoarseningSeries::default();
    for record in reader.records() {
        let record = record.map_err(|e| err(e.to_string()))?;
        let line = record.position().map_or(0, |p| p.line());
        let mut v = [0.0; 3];
        for (k, &c) in cols.iter().enumerate() {
            let text = record.get(c).unwrap_or("");
            v[k] = if text.is_empty() {
                f64::NAN
            } else {
                text.parse::<f64>().map_err(|_| {
                    err(format!(
                        "line {line}: column `{}`: not a number: `{text}`",
                        header.get(c).unwrap_or("")
                    ))
                })?
            };
        }
        series.t.push(v[0]);
        series.clusters.push(v[1]);
        series.mean_radius.push(v[2]);
    }
    Ok(series)
}

/// Least-squares fit of `log y = a + b log t` over the points with `t` in
/// `[from, to]`, skipping those with `t <= 0`, `y <= 0` or a value that is
/// not finite. `None` with fewer than two such points or when all of them
/// share one `t`.
pub fn fit_power_law(t: &[f64], y: &[f64], from: f64, to: f64) -> Option<PowerLawFit> {
    let points: Vec<(f64, f64, f64)> = t
        .iter()
        .zip(y)
        .filter(|(&t, &y)| {
            t.is_finite() && y.is_finite() && t > 0.0 && y > 0.0 && t >= from && t <= to
        })
        .map(|(&t, &y)| (t, t.ln(), y.ln()))
        .collect();
    // Equal weights: the unweighted least-squares line in log-log.
    let line = fit_line(points.iter().map(|p| (p.1, p.2, 1.0)))?;
    let t_min = points.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let t_max = points.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
    Some(PowerLawFit {
        exponent: line.slope,
        exponent_error: line.slope_error(),
        log_prefactor: line.intercept,
        log_prefactor_error: line.intercept_error(),
        points: line.points,
        span: [t_min, t_max],
    })
}

/// Fits `N(t)` and `<R>(t)` over `t` in `[from, to]` (rows where `N = 0`
/// or `<R> = 0` are skipped).
pub fn fit_coarsening(series: &CoarseningSeries, from: f64, to: f64) -> CoarseningFit {
    // Both fits use the same rows: those with clusters.
    let keep = |k: usize| series.clusters[k] > 0.0 && series.mean_radius[k] > 0.0;
    let n = series
        .t
        .len()
        .min(series.clusters.len())
        .min(series.mean_radius.len());
    let rows: Vec<usize> = (0..n).filter(|&k| keep(k)).collect();
    let pick = |v: &[f64]| rows.iter().map(|&k| v[k]).collect::<Vec<f64>>();
    let t = pick(&series.t);
    CoarseningFit {
        clusters: fit_power_law(&t, &pick(&series.clusters), from, to),
        mean_radius: fit_power_law(&t, &pick(&series.mean_radius), from, to),
    }
}
