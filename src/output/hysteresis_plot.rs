//! Pictures of hysteresis loops and of the phase diagram, as PNG or SVG.
//!
//! Owns their layout: the gas fraction against `E0` for both directions of a
//! loop, and the `(f, E0)` plane with the solid, coarsening and gas-only
//! regions bounded by the measured E1(f) and E2(f), the model's lines over
//! them (like the letter's Fig. 2). Fields are drawn in kV/cm, the letter's
//! unit. Text uses the embedded font of [`crate::output::picture`].

use crate::error::{Error, Result};
use crate::experiments::hysteresis::{Direction, HysteresisLoop, ModelThresholds, PhasePoint};
use crate::output::picture::{write_drawing, Drawing};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Plot size, px.
const SIZE: (u32, u32) = (1000, 680);
/// V/m per kV/cm.
const KV_PER_CM: f64 = 1e5;

type DrawResult<DB> =
    std::result::Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// A vertical marker line at `x` over `[0, ymax]` with its legend entry.
fn vertical(
    x: f64,
    ymax: f64,
    style: ShapeStyle,
    label: String,
) -> (PathElement<(f64, f64)>, String, ShapeStyle) {
    (
        PathElement::new(vec![(x, 0.0), (x, ymax)], style),
        label,
        style,
    )
}

fn draw_loop<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    lp: &HysteresisLoop,
    model: &ModelThresholds,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let kv = |e: f64| e / KV_PER_CM;
    let (lo, hi) = lp
        .steps
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
            (a.min(kv(s.amplitude)), b.max(kv(s.amplitude)))
        });
    let lo = lo.min(kv(model.e1));
    let hi = hi.max(kv(model.e2));
    let pad = 0.04 * (hi - lo).max(1e-3);
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!("hysteresis loop at f = {} Hz", lp.frequency),
            ("sans-serif", 26),
        )
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(lo - pad..hi + pad, -0.02..1.05)?;
    chart
        .configure_mesh()
        .x_desc("E0 (kV/cm)")
        .y_desc("gas fraction (time average, 2nd half of each step)")
        .light_line_style(TRANSPARENT)
        .bold_line_style(BLACK.mix(0.15))
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 18))
        .draw()?;
    draw_loop_branches(&mut chart, lp)?;
    draw_model_markers(&mut chart, model)?;
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerRight)
        .draw()?;
    Ok(())
}

/// The chart of a loop or of the phase diagram.
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The gas fraction of a loop's steps against `E0` in kV/cm, the way up
/// in filled red circles, the way down in open blue ones.
fn draw_loop_branches<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    lp: &HysteresisLoop,
) -> DrawResult<DB> {
    let kv = |e: f64| e / KV_PER_CM;
    for (direction, color, filled) in [(Direction::Up, RED, true), (Direction::Down, BLUE, false)] {
        let points: Vec<(f64, f64)> = lp
            .steps
            .iter()
            .filter(|s| s.direction == direction)
            .map(|s| (kv(s.amplitude), s.gas_fraction))
            .collect();
        let style = if filled {
            color.filled()
        } else {
            color.stroke_width(2)
        };
        chart.draw_series(LineSeries::new(points.clone(), color.stroke_width(2)))?;
        chart
            .draw_series(points.iter().map(|&p| Circle::new(p, 5, style)))?
            .label(format!("amplitude {}", direction.name()))
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, style));
    }
    Ok(())
}

/// The model's E1 (and E2 where it differs) as vertical lines over a loop.
fn draw_model_markers<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    model: &ModelThresholds,
) -> DrawResult<DB> {
    let kv = |e: f64| e / KV_PER_CM;
    let mut markers = vec![vertical(
        kv(model.e1),
        1.05,
        BLACK.stroke_width(1),
        format!("model E1 = {:.3} kV/cm", kv(model.e1)),
    )];
    if model.e2 != model.e1 {
        markers.push(vertical(
            kv(model.e2),
            1.05,
            BLACK.mix(0.5).stroke_width(1),
            format!("model E2 = E1/sqrt(chi_min) = {:.3} kV/cm", kv(model.e2)),
        ));
    }
    for (line, label, style) in markers {
        chart
            .draw_series(std::iter::once(line))?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
    }
    Ok(())
}

/// Writes the gas fraction against `E0` of a loop, both directions, with the
/// model's E1 and E2 marked, to `path` (PNG or SVG by the extension).
pub fn write_loop_plot(path: &Path, lp: &HysteresisLoop, model: &ModelThresholds) -> Result<()> {
    if lp.steps.is_empty() {
        return Err(Error::Output(format!(
            "{}: nothing to plot: no step was completed",
            path.display()
        )));
    }
    struct Loop<'a>(&'a HysteresisLoop, &'a ModelThresholds);
    impl Drawing for Loop<'_> {
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
            draw_loop(root, self.0, self.1)
        }
    }
    write_drawing(path, SIZE, &Loop(lp, model))
}

fn draw_phase<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    points: &[PhasePoint],
    model: &ModelThresholds,
    range: [f64; 2],
) -> DrawResult<DB> {
    let [ymin, ymax] = range;
    root.fill(&WHITE)?;
    let kv = |e: f64| e / KV_PER_CM;
    let fmax = points.iter().map(|p| p.frequency).fold(0.0, f64::max);
    let fmin = points
        .iter()
        .map(|p| p.frequency)
        .fold(f64::INFINITY, f64::min);
    let xr = 0.0..fmax * 1.04;
    let ytop = kv(ymax) * 1.05;
    let ybottom = kv(ymin) * 0.9;
    let mut chart = ChartBuilder::on(root)
        .caption("phase diagram in the (f, E0) plane", ("sans-serif", 26))
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(xr, ybottom..ytop)?;
    chart
        .configure_mesh()
        .x_desc("f (Hz)")
        .y_desc("E0 (kV/cm)")
        .light_line_style(TRANSPARENT)
        .bold_line_style(BLACK.mix(0.15))
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 18))
        .draw()?;
    draw_phase_regions(&mut chart, points, ymax, [ybottom, ytop])?;
    draw_measured_thresholds(&mut chart, points)?;
    draw_model_thresholds(&mut chart, model, [fmin, fmax])?;
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 15))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerRight)
        .draw()?;
    Ok(())
}

/// The solid, coarsening and gas-only regions of the phase diagram,
/// bounded by the measured E1 and E2 (V/m; `ymax` where one is missing)
/// and by the chart's `[bottom, top]` in kV/cm.
fn draw_phase_regions<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    points: &[PhasePoint],
    ymax: f64,
    [ybottom, ytop]: [f64; 2],
) -> DrawResult<DB> {
    let kv = |e: f64| e / KV_PER_CM;
    // Regions between the measured lines (where a line is missing, the top
    // of the scanned range stands in for it).
    let e1: Vec<(f64, f64)> = points
        .iter()
        .map(|p| (p.frequency, kv(p.measured.e1.unwrap_or(ymax))))
        .collect();
    let e2: Vec<(f64, f64)> = points
        .iter()
        .map(|p| (p.frequency, kv(p.measured.e2.unwrap_or(ymax))))
        .collect();
    let band = |lower: &[(f64, f64)], upper: &[(f64, f64)]| -> Vec<(f64, f64)> {
        let mut v: Vec<(f64, f64)> = lower.to_vec();
        v.extend(upper.iter().rev());
        v
    };
    let floor: Vec<(f64, f64)> = points.iter().map(|p| (p.frequency, ybottom)).collect();
    let roof: Vec<(f64, f64)> = points.iter().map(|p| (p.frequency, ytop)).collect();
    let solid = RGBColor(200, 200, 200);
    let coarsening = RGBColor(250, 210, 160);
    let gas = RGBColor(190, 215, 245);
    for (lower, upper, color, name) in [
        (&floor, &e1, solid, "solid (way up: all grains at rest)"),
        (&e1, &e2, coarsening, "coarsening (clusters and gas)"),
        (&e2, &roof, gas, "gas only"),
    ] {
        chart
            .draw_series(std::iter::once(Polygon::new(
                band(lower, upper),
                color.mix(0.8).filled(),
            )))?
            .label(name)
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], color.filled()));
    }
    Ok(())
}

/// The measured E1 and E2 against the frequency, and where clusters
/// nucleate on the way down.
fn draw_measured_thresholds<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    points: &[PhasePoint],
) -> DrawResult<DB> {
    let kv = |e: f64| e / KV_PER_CM;
    let measured = |pick: fn(&PhasePoint) -> Option<f64>| -> Vec<(f64, f64)> {
        points
            .iter()
            .filter_map(|p| pick(p).map(|e| (p.frequency, kv(e))))
            .collect()
    };
    let e1_points = measured(|p| p.measured.e1);
    chart.draw_series(LineSeries::new(e1_points.clone(), RED.stroke_width(2)))?;
    chart
        .draw_series(e1_points.iter().map(|&p| Circle::new(p, 5, RED.filled())))?
        .label("measured E1 (first lift-off, way up)")
        .legend(|(x, y)| Circle::new((x + 10, y), 5, RED.filled()));
    let e2_points = measured(|p| p.measured.e2);
    chart.draw_series(LineSeries::new(e2_points.clone(), BLUE.stroke_width(2)))?;
    chart
        .draw_series(
            e2_points
                .iter()
                .map(|&p| TriangleMarker::new(p, 7, BLUE.filled())),
        )?
        .label("measured E2 (last cluster dissolves, way up)")
        .legend(|(x, y)| TriangleMarker::new((x + 10, y), 7, BLUE.filled()));
    let nucleation = measured(|p| p.measured.nucleation);
    chart
        .draw_series(
            nucleation
                .iter()
                .map(|&p| Cross::new(p, 6, GREEN.stroke_width(2))),
        )?
        .label("clusters nucleate (way down)")
        .legend(|(x, y)| Cross::new((x + 10, y), 6, GREEN.stroke_width(2)));
    Ok(())
}

/// The model's E1 (and E2 where it differs) as dashed lines across the
/// frequencies `[fmin, fmax]`.
fn draw_model_thresholds<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    model: &ModelThresholds,
    [fmin, fmax]: [f64; 2],
) -> DrawResult<DB> {
    let kv = |e: f64| e / KV_PER_CM;
    let line = |e: f64| vec![(fmin, kv(e)), (fmax, kv(e))];
    chart
        .draw_series(DashedLineSeries::new(
            line(model.e1),
            6,
            4,
            BLACK.stroke_width(2),
        ))?
        .label(format!("model E1 = {:.3} kV/cm", kv(model.e1)))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    if model.e2 != model.e1 {
        chart
            .draw_series(DashedLineSeries::new(
                line(model.e2),
                14,
                6,
                BLACK.mix(0.6).stroke_width(2),
            ))?
            .label(format!(
                "model E2 = E1/sqrt(chi_min) = {:.3} kV/cm",
                kv(model.e2)
            ))
            .legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.6).stroke_width(2))
            });
    }
    Ok(())
}

/// Writes the phase diagram of `points` to `path` (PNG or SVG by the
/// extension); `range` (V/m) is the span of the scanned amplitudes.
pub fn write_phase_diagram_plot(
    path: &Path,
    points: &[PhasePoint],
    model: &ModelThresholds,
    range: [f64; 2],
) -> Result<()> {
    if points.is_empty() {
        return Err(Error::Output(format!(
            "{}: nothing to plot: no frequency was completed",
            path.display()
        )));
    }
    struct Phase<'a>(&'a [PhasePoint], &'a ModelThresholds, [f64; 2]);
    impl Drawing for Phase<'_> {
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
            draw_phase(root, self.0, self.1, self.2)
        }
    }
    write_drawing(path, SIZE, &Phase(points, model, range))
}
