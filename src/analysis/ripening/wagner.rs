//! The scaled size distribution of clusters against the two-dimensional
//! interface-limited Wagner form, and its Kolmogorov-Smirnov distance.
//!
//! Owns the Wagner law `g(u) ∝ u (2-u)^-4 exp(-2u/(2-u))` for `0 < u < 2`
//! and 0 beyond, `u = R/<R>` (normalised here by quadrature; its mean is 1),
//! the histogram of measured `u` and the KS distance to the law's CDF
//! with its critical value.
//!
//! Where the form comes from: with `dR/dt = D (1/R_c - 1/R)` and
//! `R_c^2 = D t / 2` (area conservation in 2D makes `R_c = <R>`), the
//! scaled radius `u = R/R_c` moves as `du/d ln R_c = -(u-2)^2/u`; a
//! stationary `f(u) N(t)` with `N ∝ R_c^-2` solves
//! `-2 P = d(v P)/du`, giving `P ∝ u (2-u)^-4 exp(-4/(2-u))`, the form above
//! up to the constant `e^2` (docs/coarsening.md, "Ripening diagnostics").

/// Cells of the quadrature grid on `[0, 2]`.
const GRID: usize = 4096;

/// Width of a histogram bin in `u`.
pub const BIN_WIDTH: f64 = 0.1;

/// The unnormalised Wagner form `u (2-u)^-4 exp(-2u/(2-u))` (0 outside
/// `0 < u < 2`); evaluated as one exponential so that it goes to 0 at
/// `u -> 2` without an overflow.
pub fn wagner_shape(u: f64) -> f64 {
    if u > 0.0 && u < 2.0 {
        let w = 2.0 - u;
        u * (-2.0 * u / w - 4.0 * w.ln()).exp()
    } else {
        0.0
    }
}

/// The normalised Wagner law: density and CDF from a cumulative Simpson
/// table on `[0, 2]`.
#[derive(Debug, Clone, PartialEq)]
pub struct WagnerLaw {
    /// The integral of the shape from 0 to each grid node.
    cumulative: Vec<f64>,
    /// The integral of the shape over `[0, 2]`.
    norm: f64,
}

impl Default for WagnerLaw {
    fn default() -> Self {
        WagnerLaw::new()
    }
}

impl WagnerLaw {
    /// The law, its table computed once (Simpson's rule on each of 4096
    /// cells, relative error below 1e-10).
    pub fn new() -> WagnerLaw {
        let h = 2.0 / GRID as f64;
        let mut cumulative = Vec::with_capacity(GRID + 1);
        cumulative.push(0.0);
        let mut sum = 0.0;
        for k in 0..GRID {
            let (u0, u1) = (k as f64 * h, (k + 1) as f64 * h);
            let mid = 0.5 * (u0 + u1);
            sum += h / 6.0 * (wagner_shape(u0) + 4.0 * wagner_shape(mid) + wagner_shape(u1));
            cumulative.push(sum);
        }
        WagnerLaw {
            norm: sum,
            cumulative,
        }
    }

    /// The normalised density `g(u)`.
    pub fn density(&self, u: f64) -> f64 {
        wagner_shape(u) / self.norm
    }

    /// The CDF `G(u)`: 0 below 0, 1 above 2; between the grid nodes a
    /// Simpson step from the node below.
    pub fn cdf(&self, u: f64) -> f64 {
        if u.is_nan() || u <= 0.0 {
            return 0.0;
        }
        if u >= 2.0 {
            return 1.0;
        }
        let h = 2.0 / GRID as f64;
        let k = ((u / h) as usize).min(GRID - 1);
        let u0 = k as f64 * h;
        let d = u - u0;
        let part =
            d / 6.0 * (wagner_shape(u0) + 4.0 * wagner_shape(u0 + 0.5 * d) + wagner_shape(u));
        ((self.cumulative[k] + part) / self.norm).clamp(0.0, 1.0)
    }

    /// The mean probability density over `[lo, hi]`: `(G(hi) - G(lo)) /
    /// (hi - lo)`, what a histogram bin estimates.
    pub fn bin_density(&self, lo: f64, hi: f64) -> f64 {
        (self.cdf(hi) - self.cdf(lo)) / (hi - lo)
    }
}

/// The Kolmogorov-Smirnov distance `sup |F_n(u) - G(u)|` between the
/// empirical CDF of `samples` (any order) and `cdf`; 0 with no sample.
pub fn ks_distance(samples: &[f64], cdf: impl Fn(f64) -> f64) -> f64 {
    let mut u: Vec<f64> = samples.iter().copied().filter(|x| !x.is_nan()).collect();
    u.sort_by(f64::total_cmp);
    let n = u.len() as f64;
    u.iter().enumerate().fold(0.0, |d: f64, (i, &x)| {
        let g = cdf(x);
        d.max(g - i as f64 / n).max((i + 1) as f64 / n - g)
    })
}

/// The critical KS distance at significance `alpha` for `n` samples:
/// `c(alpha) / (sqrt n + 0.12 + 0.11 / sqrt n)` with `c = sqrt(-ln(alpha/2)
/// / 2)` (Stephens' form of the asymptotic law; 1.628 at 1%). Infinite for
/// `n <= 0`.
pub fn ks_critical(n: f64, alpha: f64) -> f64 {
    if n.is_nan() || n <= 0.0 {
        return f64::INFINITY;
    }
    let c = (-(alpha / 2.0).ln() / 2.0).sqrt();
    let s = n.sqrt();
    c / (s + 0.12 + 0.11 / s)
}

/// The significance of the KS test the report gives.
pub const KS_ALPHA: f64 = 0.01;

/// Scaled radii `u = R/<R>` pooled over the snapshots of a window, with
/// their histogram and KS distance to the Wagner law.
#[derive(Debug, Clone, PartialEq)]
pub struct ScaledSizes {
    /// Every `u`, ascending.
    pub u: Vec<f64>,
    /// Counts in bins of [`BIN_WIDTH`] from 0 (at least to `u = 3`).
    pub counts: Vec<usize>,
    /// The sample size the critical value uses: the mean number of
    /// clusters per snapshot (pooled snapshots see the same clusters again,
    /// so they are not independent samples; this is the conservative
    /// count).
    pub effective_n: f64,
    /// KS distance to the Wagner CDF.
    pub ks: f64,
    /// The critical distance at [`KS_ALPHA`] for `effective_n`.
    pub critical: f64,
}

impl ScaledSizes {
    /// The sample `u`, drawn from `snapshots` snapshots, against `law`.
    pub fn new(mut u: Vec<f64>, snapshots: usize, law: &WagnerLaw) -> ScaledSizes {
        u.retain(|x| x.is_finite());
        u.sort_by(f64::total_cmp);
        let top = u.last().copied().unwrap_or(0.0).max(3.0);
        let bins = ((top / BIN_WIDTH).floor() as usize + 1).max(30);
        let mut counts = vec![0; bins];
        for &x in &u {
            let k = ((x / BIN_WIDTH) as usize).min(bins - 1);
            counts[k] += 1;
        }
        let effective_n = if snapshots > 0 {
            u.len() as f64 / snapshots as f64
        } else {
            0.0
        };
        ScaledSizes {
            ks: ks_distance(&u, |x| law.cdf(x)),
            critical: ks_critical(effective_n, KS_ALPHA),
            effective_n,
            counts,
            u,
        }
    }

    /// The histogram's probability density in bin `k`.
    pub fn density(&self, k: usize) -> f64 {
        if self.u.is_empty() {
            0.0
        } else {
            self.counts.get(k).copied().unwrap_or(0) as f64 / (self.u.len() as f64 * BIN_WIDTH)
        }
    }

    /// The mean of `u` (1 when every snapshot's clusters are all in).
    pub fn mean(&self) -> f64 {
        self.u.iter().sum::<f64>() / self.u.len().max(1) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wagner_cdf_runs_from_0_to_1_and_matches_its_density() {
        let law = WagnerLaw::new();
        assert_eq!(law.cdf(0.0), 0.0);
        assert_eq!(law.cdf(2.0), 1.0);
        assert!((law.cdf(1.999_999) - 1.0).abs() < 1e-9);
        // dG/du = g at a few points.
        for u in [0.3, 0.8, 1.1, 1.5, 1.9] {
            let h = 1e-5;
            let slope = (law.cdf(u + h) - law.cdf(u - h)) / (2.0 * h);
            assert!(
                (slope - law.density(u)).abs() < 1e-6 * (1.0 + law.density(u)),
                "{u}"
            );
        }
    }

    #[test]
    fn ks_distance_of_a_perfect_grid_is_half_a_step() {
        // u_i at the midpoints of n equal CDF steps of the uniform law.
        let n = 100;
        let u: Vec<f64> = (0..n).map(|i| (i as f64 + 0.5) / n as f64).collect();
        let d = ks_distance(&u, |x| x.clamp(0.0, 1.0));
        assert!((d - 0.5 / n as f64).abs() < 1e-12, "{d}");
        assert!((ks_critical(100.0, 0.01) - 1.6276 / (10.0 + 0.12 + 0.011)).abs() < 1e-4);
    }
}
