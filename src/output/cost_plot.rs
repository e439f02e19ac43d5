//! The log-log plot of the cost per event against the number of grains,
//! as PNG or SVG.
//!
//! Owns that plot's layout: one line of points per curve (e.g. one packing
//! fraction), and a dashed `log N` reference through the first point of the
//! first curve (the target: a cost per event growing no faster than
//! `log N`). The axes are those of [`crate::output::plot`].

use crate::error::{Error, Result};
use crate::output::legend::{legend_below, Entry, Mark};
use crate::output::picture::{write_drawing, Drawing, ImageFormat};
use crate::output::plot::log_log_chart;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Plot size, px.
const SIZE: (u32, u32) = (900, 680);

/// One measured curve: `(N, ns per event)` points under a label.
#[derive(Debug, Clone, PartialEq)]
pub struct CostCurve {
    /// Legend text.
    pub label: String,
    /// `(number of grains, wall time per event in ns)`, increasing `N`.
    pub points: Vec<(f64, f64)>,
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    curves: &[CostCurve],
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let all = curves.iter().flat_map(|c| c.points.iter());
    let (nmin, nmax, ymin, ymax) = all.fold(
        (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ),
        |(a, b, c, d), p| (a.min(p.0), b.max(p.0), c.min(p.1), d.max(p.1)),
    );
    // The log N reference through the first point of the first curve.
    let reference: Vec<(f64, f64)> = curves[0]
        .points
        .first()
        .map(|&(n0, y0)| {
            (0..=40)
                .map(|k| {
                    let n = n0 * (nmax / n0).powf(k as f64 / 40.0);
                    (n, y0 * n.ln() / n0.ln())
                })
                .collect()
        })
        .unwrap_or_default();
    let ymax = reference.iter().fold(ymax, |m, p| m.max(p.1));
    let colors = [BLUE, RED, GREEN, MAGENTA];
    let mut entries: Vec<Entry> = curves
        .iter()
        .enumerate()
        .map(|(k, c)| Entry::new(Mark::Line(colors[k % colors.len()]), c.label.as_str()))
        .collect();
    if !reference.is_empty() {
        entries.push(Entry::new(
            Mark::Dashed(RGBColor(100, 100, 100)),
            "grows like log N (target bound)",
        ));
    }
    let area = legend_below(root, &entries, 2, 16)?;
    let mut chart = log_log_chart(
        &area,
        title,
        (nmin, nmax),
        (ymin, ymax),
        ("number of grains N", "CPU time per event (ns)"),
    )?;
    for (k, curve) in curves.iter().enumerate() {
        let color = colors[k % colors.len()];
        chart.draw_series(LineSeries::new(
            curve.points.iter().copied(),
            color.stroke_width(2),
        ))?;
        chart.draw_series(
            curve
                .points
                .iter()
                .map(|&p| Circle::new(p, 4, color.filled())),
        )?;
    }
    if !reference.is_empty() {
        chart.draw_series(DashedLineSeries::new(
            reference,
            6,
            4,
            RGBColor(100, 100, 100).stroke_width(1),
        ))?;
    }
    Ok(())
}

/// Writes the plot of `curves` under `title` to `path` (PNG or SVG by the
/// extension). Curves without points, or none at all, are an error.
pub fn write_cost_plot(path: &Path, title: &str, curves: &[CostCurve]) -> Result<()> {
    ImageFormat::from_path(path)?;
    let positive =
        |c: &CostCurve| !c.points.is_empty() && c.points.iter().all(|p| p.0 > 1.0 && p.1 > 0.0);
    if curves.is_empty() || !curves.iter().all(positive) {
        return Err(Error::Output(format!(
            "{}: nothing to plot: every curve needs points with N > 1 and a positive cost",
            path.display()
        )));
    }
    struct Cost<'a>(&'a str, &'a [CostCurve]);
    impl Drawing for Cost<'_> {
        fn draw<DB: DrawingBackend>(
            &self,
            root: &DrawingArea<DB, Shift>,
        ) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
            draw(root, self.0, self.1)
        }
    }
    write_drawing(path, SIZE, &Cost(title, curves))
}
