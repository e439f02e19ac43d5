//! Evenly spaced values between two decimals, computed so that they print
//! as the decimals a user would write: the grids of sweeps (`--vary
//! key=A:B:N`), hysteresis staircases and phase diagrams.
//!
//! Owns the arithmetic of such grids only; nothing here reads a scene.
//!
//! `a + k (b - a) / n` in floating point rounds three times (the
//! difference, the quotient, the sum) and lands a few units in the last
//! place away from the decimal it stands for: `0.1 + 2 (0.9 - 0.1) / 8`
//! is `0.30000000000000004`. The interpolation `(a (n - k) + b k) / n`
//! rounds fewer times but is not exact either. Both ends, though, are
//! decimals as the user typed them: `a = A / 10^d`, `b = B / 10^d` with
//! integers `A`, `B` (`d` the fewest decimals that give back the double
//! exactly). Point `k` is then the rational number
//! `(A (n - k) + B k) / (n 10^d)`, whose numerator and denominator are
//! integers computed without error. One floating-point division of two
//! integers below `2^53` (exact as doubles) is correctly rounded, so it
//! gives the double nearest to the exact grid value, and a grid value that
//! is a short decimal (`0.3`) prints as that decimal in shortest
//! round-trip form. Ends that are not short decimals (or grids whose
//! integers would not stay below `2^53`) fall back to the interpolation
//! formula.

/// Integers below this are exact as doubles.
const EXACT: i128 = 1 << 53;

/// The most decimals tried for an end of a grid.
const MAX_DECIMALS: u32 = 15;

/// `x` as `m / 10^d` with the fewest decimals `d` (at most 15) for which
/// the nearest double to that decimal is `x` itself.
fn as_decimal(x: f64) -> Option<(i128, u32)> {
    if !x.is_finite() {
        return None;
    }
    (0..=MAX_DECIMALS).find_map(|d| {
        let scale = 10f64.powi(d as i32);
        let m = (x * scale).round();
        (m.abs() < EXACT as f64 && m / scale == x).then_some((m as i128, d))
    })
}

/// Greatest common divisor of `|a|` and `|b|`.
fn gcd(a: i128, b: i128) -> i128 {
    let (mut a, mut b) = (a.abs(), b.abs());
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

/// The double nearest to `num / den` (`den > 0`) when both fit in 53 bits
/// after reduction.
fn ratio(num: i128, den: i128) -> Option<f64> {
    let g = gcd(num, den).max(1);
    let (num, den) = (num / g, den / g);
    (num.abs() < EXACT && den < EXACT).then(|| num as f64 / den as f64)
}

/// `n` equal intervals from `from` to `to`: the points `from + k (to -
/// from) / n` for integer `k` (also outside `0..=n`, e.g. the start times
/// `k dwell` of a staircase as `EvenGrid::new(0.0, dwell, 1)`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EvenGrid {
    /// The value at `k = 0`.
    pub from: f64,
    /// The value at `k = intervals`.
    pub to: f64,
    /// Number of intervals, at least 1.
    pub intervals: usize,
    /// `from = a / scale`, `to = b / scale` as integers, when both are
    /// short decimals.
    exact: Option<(i128, i128, i128)>,
}

impl EvenGrid {
    /// The grid of `intervals` (at least 1) intervals from `from` to `to`.
    pub fn new(from: f64, to: f64, intervals: usize) -> Self {
        let intervals = intervals.max(1);
        let exact = as_decimal(from)
            .zip(as_decimal(to))
            .map(|((a, da), (b, db))| {
                let d = da.max(db);
                let scale = 10i128.pow(d);
                (a * 10i128.pow(d - da), b * 10i128.pow(d - db), scale)
            });
        EvenGrid {
            from,
            to,
            intervals,
            exact,
        }
    }

    /// Point `k`: `from` at 0, `to` at `intervals`.
    pub fn point(&self, k: usize) -> f64 {
        let n = self.intervals as i128;
        let k_int = k as i128;
        let exact = self.exact.and_then(|(a, b, scale)| {
            let num = a
                .checked_mul(n - k_int)?
                .checked_add(b.checked_mul(k_int)?)?;
            ratio(num, n.checked_mul(scale)?)
        });
        exact.unwrap_or_else(|| {
            let n = self.intervals as f64;
            (self.from * (n - k as f64) + self.to * k as f64) / n
        })
    }

    /// The spacing `(to - from) / intervals`.
    pub fn spacing(&self) -> f64 {
        let n = self.intervals as i128;
        let exact = self
            .exact
            .and_then(|(a, b, scale)| ratio(b - a, n.checked_mul(scale)?));
        exact.unwrap_or((self.to - self.from) / self.intervals as f64)
    }

    /// The points `0..=intervals`, both ends exact.
    pub fn points(&self) -> Vec<f64> {
        (0..=self.intervals).map(|k| self.point(k)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Shortest round-trip texts.
    fn texts(values: &[f64]) -> Vec<String> {
        values.iter().map(|v| format!("{v}")).collect()
    }

    #[test]
    fn grids_of_decimals_print_as_decimals() {
        assert_eq!(
            texts(&EvenGrid::new(0.8, 1.2, 4).points()),
            ["0.8", "0.9", "1", "1.1", "1.2"]
        );
        assert_eq!(
            texts(&EvenGrid::new(0.1, 0.9, 8).points()),
            ["0.1", "0.2", "0.3", "0.4", "0.5", "0.6", "0.7", "0.8", "0.9"]
        );
        assert_eq!(
            texts(&EvenGrid::new(0.85, 1.15, 5).points()),
            ["0.85", "0.91", "0.97", "1.03", "1.09", "1.15"]
        );
        assert_eq!(format!("{}", EvenGrid::new(0.8, 1.2, 4).spacing()), "0.1");
        assert_eq!(
            texts(&EvenGrid::new(1.5e5, 2.5e5, 4).points()),
            ["150000", "175000", "200000", "225000", "250000"]
        );
        // Start times k dwell.
        let dwell = EvenGrid::new(0.0, 0.05, 1);
        assert_eq!(texts(&[dwell.point(3), dwell.point(7)]), ["0.15", "0.35"]);
    }

    #[test]
    fn a_grid_value_is_the_double_nearest_to_the_exact_value() {
        // 1/3 is no decimal: the nearest double to it, as 1.0 / 3.0 is.
        let g = EvenGrid::new(0.0, 1.0, 3);
        assert_eq!(g.point(1), 1.0 / 3.0);
        assert_eq!(g.point(2), 2.0 / 3.0);
        // Ends that are no short decimal keep the interpolation.
        let third = 1.0 / 3.0;
        let g = EvenGrid::new(third, 1.0, 2);
        assert_eq!(g.point(0), third);
        assert_eq!(g.point(2), 1.0);
        assert_eq!(g.point(1), (third + 1.0) / 2.0);
        // Negative ends.
        assert_eq!(
            texts(&EvenGrid::new(-0.3, 0.3, 3).points()),
            ["-0.3", "-0.1", "0.1", "0.3"]
        );
    }
}
