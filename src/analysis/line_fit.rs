//! Weighted least-squares straight lines `y = a + b x`, with standard
//! errors from the residuals.
//!
//! Owns the two line fits of the analyses: one line through points
//! ([`fit_line`]: the power laws of coarsening in log-log, the areas of
//! dissolving clusters against time), and parallel lines through groups of
//! points with one slope and an intercept per group
//! ([`fit_parallel_lines`]: the growth law `dR/dt = D/R_c - D (1/R)` when
//! `R_c` drifts from one pair of snapshots to the next). The weights are
//! relative (`w_i` proportional to `1/sigma_i^2`); the scale of the errors
//! comes from the scatter of the points about the lines (the reduced
//! chi-square).

use std::collections::BTreeMap;

/// A fitted line `y = a + b x` and its covariance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineFit {
    /// Intercept `a`.
    pub intercept: f64,
    /// Slope `b`.
    pub slope: f64,
    /// Variance of `a` (NaN with two points).
    pub var_intercept: f64,
    /// Variance of `b` (NaN with two points).
    pub var_slope: f64,
    /// Covariance of `a` and `b` (NaN with two points).
    pub covariance: f64,
    /// Points used.
    pub points: usize,
    /// Root-mean-square residual `sqrt(sum w r^2 / sum w)`, in units of `y`.
    pub rms_residual: f64,
}

impl LineFit {
    /// Standard error of the intercept.
    pub fn intercept_error(&self) -> f64 {
        self.var_intercept.sqrt()
    }

    /// Standard error of the slope.
    pub fn slope_error(&self) -> f64 {
        self.var_slope.sqrt()
    }

    /// The line at `x`.
    pub fn value(&self, x: f64) -> f64 {
        self.intercept + self.slope * x
    }
}

/// The weighted least-squares line through the points `(x, y, w)` whose
/// three values are finite and whose weight is positive. `None` with fewer
/// than two such points or when they all share one `x`.
pub fn fit_line(points: impl IntoIterator<Item = (f64, f64, f64)>) -> Option<LineFit> {
    let points: Vec<(f64, f64, f64)> = points
        .into_iter()
        .filter(|&(x, y, w)| x.is_finite() && y.is_finite() && w.is_finite() && w > 0.0)
        .collect();
    let n = points.len();
    if n < 2 {
        return None;
    }
    // Centred sums (stable for x far from 0, e.g. times).
    let s: f64 = points.iter().map(|p| p.2).sum();
    let mx = points.iter().map(|p| p.2 * p.0).sum::<f64>() / s;
    let my = points.iter().map(|p| p.2 * p.1).sum::<f64>() / s;
    let sxx: f64 = points.iter().map(|p| p.2 * (p.0 - mx).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| p.2 * (p.0 - mx) * (p.1 - my)).sum();
    if !(sxx > 0.0 && sxx.is_finite()) {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let chi2: f64 = points
        .iter()
        .map(|p| p.2 * (p.1 - intercept - slope * p.0).powi(2))
        .sum();
    let (var_intercept, var_slope, covariance) = if n > 2 {
        let s2 = chi2 / (n as f64 - 2.0);
        (s2 * (1.0 / s + mx * mx / sxx), s2 / sxx, -s2 * mx / sxx)
    } else {
        (f64::NAN, f64::NAN, f64::NAN)
    };
    Some(LineFit {
        intercept,
        slope,
        var_intercept,
        var_slope,
        covariance,
        points: n,
        rms_residual: (chi2 / s).sqrt(),
    })
}

/// Weighted sums of one group of points.
#[derive(Default, Clone, Copy)]
struct Sums {
    n: usize,
    w: f64,
    wx: f64,
    wy: f64,
}

/// Parallel lines `y = a_g + b x`, one intercept per group `g` and one
/// slope, through the points `(g, x, y, w)` (filtered as by [`fit_line`]):
/// `b` from the spread of `x` and `y` about each group's weighted means
/// (the within-group estimator), so a drift of the intercept from group to
/// group does not bias it. The returned line has that slope and the
/// weighted mean intercept `a = mean(y) - b mean(x)` over all points; its
/// variances are `s^2 / Sxx` (slope, `Sxx` within groups), `s^2 / sum w +
/// mean(x)^2 var b` (intercept) and covariance `-mean(x) var b`, with `s^2 =
/// chi^2 / (n - groups - 1)` (NaN with no degree of freedom left). `None`
/// when no group spreads in `x`.
pub fn fit_parallel_lines(
    points: impl IntoIterator<Item = (usize, f64, f64, f64)>,
) -> Option<LineFit> {
    let points: Vec<(usize, f64, f64, f64)> = points
        .into_iter()
        .filter(|&(_, x, y, w)| x.is_finite() && y.is_finite() && w.is_finite() && w > 0.0)
        .collect();
    let mut groups: BTreeMap<usize, Sums> = BTreeMap::new();
    for &(g, x, y, w) in &points {
        let s = groups.entry(g).or_default();
        s.n += 1;
        s.w += w;
        s.wx += w * x;
        s.wy += w * y;
    }
    let mean = |g: usize| {
        let s = groups[&g];
        (s.wx / s.w, s.wy / s.w)
    };
    let (mut sxx, mut sxy) = (0.0, 0.0);
    for &(g, x, y, w) in &points {
        let (mx, my) = mean(g);
        sxx += w * (x - mx).powi(2);
        sxy += w * (x - mx) * (y - my);
    }
    if !(sxx > 0.0 && sxx.is_finite()) {
        return None;
    }
    let slope = sxy / sxx;
    let chi2: f64 = points
        .iter()
        .map(|&(g, x, y, w)| {
            let (mx, my) = mean(g);
            w * (y - my - slope * (x - mx)).powi(2)
        })
        .sum();
    let total = groups.values().fold(Sums::default(), |a, s| Sums {
        n: a.n + s.n,
        w: a.w + s.w,
        wx: a.wx + s.wx,
        wy: a.wy + s.wy,
    });
    let (mx, my) = (total.wx / total.w, total.wy / total.w);
    let dof = points.len() as f64 - groups.len() as f64 - 1.0;
    let s2 = if dof > 0.0 { chi2 / dof } else { f64::NAN };
    let var_slope = s2 / sxx;
    Some(LineFit {
        intercept: my - slope * mx,
        slope,
        var_intercept: s2 / total.w + mx * mx * var_slope,
        var_slope,
        covariance: -mx * var_slope,
        points: points.len(),
        rms_residual: (chi2 / total.w).sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_line_is_recovered_and_errors_follow_the_scatter() {
        let fit = fit_line((0..10).map(|k| (k as f64, 3.0 - 2.0 * k as f64, 1.0))).unwrap();
        assert!((fit.intercept - 3.0).abs() < 1e-12 && (fit.slope + 2.0).abs() < 1e-12);
        assert!(fit.slope_error() < 1e-12 && fit.rms_residual < 1e-12);
        // (0, 1), (1, 0), (2, 3), (3, 2): Sxx = 5, Sxy = 3, so b = 0.6,
        // a = 1.5 - 0.6 * 1.5 = 0.6, and var b = chi2 / (n - 2) / Sxx.
        let pts = [
            (0.0, 1.0, 1.0),
            (1.0, 0.0, 1.0),
            (2.0, 3.0, 1.0),
            (3.0, 2.0, 1.0),
        ];
        let fit = fit_line(pts).unwrap();
        assert!((fit.slope - 0.6).abs() < 1e-12 && (fit.intercept - 0.6).abs() < 1e-12);
        let chi2: f64 = pts.iter().map(|p| (p.1 - 0.6 - 0.6 * p.0).powi(2)).sum();
        assert!((fit.slope_error() - (chi2 / 2.0 / 5.0).sqrt()).abs() < 1e-12);
        // Doubling every weight changes nothing.
        let heavy = fit_line(pts.map(|p| (p.0, p.1, 2.0))).unwrap();
        assert!((heavy.slope_error() - fit.slope_error()).abs() < 1e-12);
        assert!(fit_line([(1.0, 2.0, 1.0), (1.0, 3.0, 1.0)]).is_none());
        assert!(fit_line([(1.0, 2.0, 1.0)]).is_none());
    }

    #[test]
    fn parallel_lines_ignore_a_drifting_intercept() {
        // y = g - 0.5 x in group g: one line through them all would tilt.
        let pts: Vec<(usize, f64, f64, f64)> = (0..5)
            .flat_map(|g| {
                (0..4).map(move |k| {
                    (
                        g,
                        (g + k) as f64,
                        g as f64 * 3.0 - 0.5 * (g + k) as f64,
                        1.0,
                    )
                })
            })
            .collect();
        let fit = fit_parallel_lines(pts.iter().copied()).unwrap();
        assert!((fit.slope + 0.5).abs() < 1e-12, "{}", fit.slope);
        let pooled = fit_line(pts.iter().map(|p| (p.1, p.2, p.3))).unwrap();
        assert!((pooled.slope + 0.5).abs() > 0.1);
        // One point per group: no spread within groups.
        assert!(fit_parallel_lines([(0, 1.0, 1.0, 1.0), (1, 2.0, 5.0, 1.0)]).is_none());
    }
}
