//! The area of each dissolving cluster against time before it vanishes.
//!
//! Owns the selection and the fits. In the interface-limited law
//! `dR/dt = D (1/R_c - 1/R)` the area `A = pi R^2` of a cluster moves as
//! `dA/dt = 2 pi R dR/dt = 2 pi D (R/R_c - 1)`, which tends to `-2 pi D` as
//! `R -> 0`: a shrinking cluster's area falls on a straight line at the end
//! (diffusion-limited ripening would bend it). For every track that
//! dissolves (it has a `death` row) the points are its last rows with
//! `R <= below * <R>` (`<R>` of the same snapshot), taken back from its last
//! row while the condition holds; over them `dA/dt` lies between
//! `-2 pi D` and `-2 pi D (1 - below)`. A straight line is fitted to
//! `A(t)` (unweighted) when there are at least three.

use super::tracking::{TrackEnd, Tracks};
use super::Window;
use crate::analysis::line_fit::{fit_line, LineFit};
use std::f64::consts::PI;

/// The straight-line fit of one dissolving cluster's area.
#[derive(Debug, Clone, PartialEq)]
pub struct DissolutionFit {
    /// The track.
    pub track: usize,
    /// Time of its last row, s.
    pub last_seen: f64,
    /// Time of its `death` row (first snapshot without it), s.
    pub gone: f64,
    /// The points `(t, A)`, s and m^2.
    pub points: Vec<(f64, f64)>,
    /// The line `A = a + b t`.
    pub line: LineFit,
}

impl DissolutionFit {
    /// `dA/dt`, m^2/s.
    pub fn slope(&self) -> f64 {
        self.line.slope
    }

    /// The rms residual over the first (largest) area of the fit.
    pub fn relative_residual(&self) -> f64 {
        self.line.rms_residual / self.points.first().map_or(f64::NAN, |p| p.1)
    }

    /// When the line reaches `A = 0`, s; NaN when it does not fall (a
    /// cluster that keeps its area until it goes at once).
    pub fn vanishing_time(&self) -> f64 {
        if self.line.slope < 0.0 {
            -self.line.intercept / self.line.slope
        } else {
            f64::NAN
        }
    }
}

/// The fits of the tracks that dissolve with their last row in `window`,
/// and the number of such tracks with fewer than three points (not
/// fitted).
pub fn dissolution_fits(
    tracks: &Tracks,
    window: &Window,
    below: f64,
) -> (Vec<DissolutionFit>, usize) {
    let mut fits = Vec::new();
    let mut too_short = 0;
    for track in tracks
        .tracks
        .iter()
        .filter(|t| t.end == TrackEnd::Dissolved)
    {
        let Some(&last) = track.rows.last() else {
            continue;
        };
        if !window.contains(tracks.rows[last].time) {
            continue;
        }
        let mut points: Vec<(f64, f64)> = track
            .rows
            .iter()
            .rev()
            .map(|&r| &tracks.rows[r])
            .take_while(|r| r.radius <= below * tracks.mean_radius[r.snapshot])
            .map(|r| (r.time, PI * r.radius * r.radius))
            .collect();
        points.reverse();
        let line = if points.len() >= 3 {
            fit_line(points.iter().map(|&(t, a)| (t, a, 1.0)))
        } else {
            None
        };
        let Some(line) = line else {
            too_short += 1;
            continue;
        };
        let gone = tracks
            .times
            .get(tracks.rows[last].snapshot + 1)
            .copied()
            .unwrap_or(f64::NAN);
        fits.push(DissolutionFit {
            track: track.id,
            last_seen: tracks.rows[last].time,
            gone,
            points,
            line,
        });
    }
    (fits, too_short)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::line_fit::fit_line;

    fn fit_of(points: Vec<(f64, f64)>) -> DissolutionFit {
        let line = fit_line(points.iter().map(|&(t, a)| (t, a, 1.0))).unwrap();
        DissolutionFit {
            track: 0,
            last_seen: points.last().unwrap().0,
            gone: points.last().unwrap().0 + 1.0,
            points,
            line,
        }
    }

    #[test]
    fn a_falling_area_vanishes_where_its_line_crosses_zero() {
        // A = 2 - t/2 reaches 0 at t = 4.
        let fit = fit_of(vec![(1.0, 1.5), (2.0, 1.0), (3.0, 0.5)]);
        assert!((fit.vanishing_time() - 4.0).abs() < 1e-12);
    }

    #[test]
    fn a_constant_area_has_no_vanishing_time() {
        // A cluster that keeps its size until it goes at once.
        let fit = fit_of(vec![(1.0, 3e-9), (2.0, 3e-9), (3.0, 3e-9)]);
        assert!(fit.vanishing_time().is_nan());
    }
}
