//! Pictures of hysteresis loops and of the phase diagram, as PNG or SVG.
//!
//! Owns their layout: the gas fraction against `E0` for both directions of a
//! loop, and the `(f, E0)` plane with the solid, coarsening and gas-only
//! regions bounded by the measured E1(f) and E2(f), the model's lines over
//! them (like the letter's Fig. 2). Fields are drawn in kV/cm, the letter's
//! unit. Text uses the embedded font of [`crate::output::picture`].

use crate::error::{Error, Result};
use crate::experiments::hysteresis::{Direction, HysteresisLoop, ModelThresholds, PhasePoint};
use crate::output::legend::{legend_below, Entry, Mark};
use crate::output::picture::{write_drawing, Drawing};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Plot size, px.
const SIZE: (u32, u32) = (1000, 780);
/// V/m per kV/cm.
const KV_PER_CM: f64 = 1e5;

type DrawResult<DB> =
    std::result::Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Font size of the legends below the charts, px.
const LEGEND_FONT: u32 = 15;

fn draw_loop<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    lp: &HysteresisLoop,
    model: &ModelThresholds,
    medium: &str,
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
    let mut legend = vec![
        Entry::new(
            Mark::Dot {
                color: RED,
                filled: true,
                r: 5,
            },
            "amplitude up",
        ),
        Entry::new(
            Mark::Dot {
                color: BLUE,
                filled: false,
                r: 5,
            },
            "amplitude down",
        ),
        Entry::new(
            Mark::Line(BLACK),
            format!("model E1 = {:.3} kV/cm", kv(model.e1)),
        ),
    ];
    if model.e2 != model.e1 {
        legend.push(Entry::new(
            Mark::Line(RGBColor(128, 128, 128)),
            format!("model E2 = E1/sqrt(chi_min) = {:.3} kV/cm", kv(model.e2)),
        ));
    }
    let area = legend_below(root, &legend, 2, LEGEND_FONT)?;
    let mut chart = ChartBuilder::on(&area)
        .caption(
            format!("hysteresis loop at f = {} Hz{medium}", lp.frequency),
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
        chart.draw_series(points.iter().map(|&p| Circle::new(p, 5, style)))?;
    }
    Ok(())
}

/// The model's E1 (and E2 where it differs) as vertical lines over a loop.
fn draw_model_markers<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    model: &ModelThresholds,
) -> DrawResult<DB> {
    let kv = |e: f64| e / KV_PER_CM;
    let vertical = |x: f64, style: ShapeStyle| PathElement::new(vec![(x, 0.0), (x, 1.05)], style);
    chart.draw_series(std::iter::once(vertical(
        kv(model.e1),
        BLACK.stroke_width(1),
    )))?;
    if model.e2 != model.e1 {
        chart.draw_series(std::iter::once(vertical(
            kv(model.e2),
            RGBColor(128, 128, 128).stroke_width(1),
        )))?;
    }
    Ok(())
}

/// Writes the gas fraction against `E0` of a loop, both directions, with the
/// model's E1 and E2 marked, to `path` (PNG or SVG by the extension);
/// `medium` ends the caption ([`crate::model::drag::MediumConfig::caption`]).
pub fn write_loop_plot(
    path: &Path,
    lp: &HysteresisLoop,
    model: &ModelThresholds,
    medium: &str,
) -> Result<()> {
    if lp.steps.is_empty() {
        return Err(Error::Output(format!(
            "{}: nothing to plot: no step was completed",
            path.display()
        )));
    }
    struct Loop<'a>(&'a HysteresisLoop, &'a ModelThresholds, &'a str);
    impl Drawing for Loop<'_> {
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
            draw_loop(root, self.0, self.1, self.2)
        }
    }
    write_drawing(path, SIZE, &Loop(lp, model, medium))
}

fn draw_phase<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    points: &[PhasePoint],
    model: &ModelThresholds,
    range: [f64; 2],
    medium: &str,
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
    let area = legend_below(root, &phase_legend(points, model), 2, LEGEND_FONT)?;
    let mut chart = ChartBuilder::on(&area)
        .caption(
            format!("phase diagram in the (f, E0) plane{medium}"),
            ("sans-serif", 26),
        )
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
    draw_measured_thresholds(&mut chart, points, kv(ymax))?;
    draw_model_thresholds(&mut chart, model, [fmin, fmax])?;
    Ok(())
}

/// `1 frequency`, `3 frequencies`.
fn frequencies_text(n: usize) -> String {
    if n == 1 {
        "1 frequency".into()
    } else {
        format!("{n} frequencies")
    }
}

/// The colours of the phase-diagram regions: solid, coarsening, gas only.
const REGIONS: [(RGBColor, &str); 3] = [
    (
        RGBColor(200, 200, 200),
        "solid (way up: all grains at rest)",
    ),
    (RGBColor(250, 210, 160), "coarsening (clusters and gas)"),
    (RGBColor(190, 215, 245), "gas only"),
];

/// The legend of the phase diagram: regions, measured and model lines,
/// and the thresholds a loop did not reach (drawn open at the top of the
/// scan).
fn phase_legend(points: &[PhasePoint], model: &ModelThresholds) -> Vec<Entry> {
    let kv = |e: f64| e / KV_PER_CM;
    let mut v: Vec<Entry> = REGIONS
        .iter()
        .map(|&(c, name)| Entry::new(Mark::Swatch(c), name))
        .collect();
    v.push(Entry::new(
        Mark::Dot {
            color: RED,
            filled: true,
            r: 5,
        },
        "measured E1 (first lift-off, way up)",
    ));
    v.push(Entry::new(
        Mark::Triangle {
            color: BLUE,
            filled: true,
        },
        "measured E2 (last cluster dissolves, way up)",
    ));
    v.push(Entry::new(
        Mark::Cross(GREEN),
        "clusters nucleate (way down)",
    ));
    v.push(Entry::new(
        Mark::Dashed(BLACK),
        format!("model E1 = {:.3} kV/cm", kv(model.e1)),
    ));
    if model.e2 != model.e1 {
        v.push(Entry::new(
            Mark::Dashed(RGBColor(128, 128, 128)),
            format!("model E2 = E1/sqrt(chi_min) = {:.3} kV/cm", kv(model.e2)),
        ));
    }
    let missing =
        |pick: fn(&PhasePoint) -> Option<f64>| points.iter().filter(|p| pick(p).is_none()).count();
    for (n, mark, what) in [
        (
            missing(|p| p.measured.e1),
            Mark::Dot {
                color: RED,
                filled: false,
                r: 5,
            },
            "E1",
        ),
        (
            missing(|p| p.measured.e2),
            Mark::Triangle {
                color: BLUE,
                filled: false,
            },
            "E2",
        ),
    ] {
        if n > 0 {
            v.push(Entry::new(
                mark,
                format!(
                    "{what} not reached within the scan at {} (drawn at its top)",
                    frequencies_text(n)
                ),
            ));
        }
    }
    let none = missing(|p| p.measured.nucleation);
    if none > 0 {
        v.push(Entry::new(
            Mark::Note,
            format!(
                "no nucleation on the way down at {}",
                frequencies_text(none)
            ),
        ));
    }
    v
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
    for ((lower, upper), (color, _)) in [(&floor, &e1), (&e1, &e2), (&e2, &roof)]
        .into_iter()
        .zip(REGIONS)
    {
        chart.draw_series(std::iter::once(Polygon::new(
            band(lower, upper),
            color.mix(0.8).filled(),
        )))?;
    }
    Ok(())
}

/// The measured E1 and E2 against the frequency, and where clusters
/// nucleate on the way down; a threshold a loop did not reach is drawn
/// open at `top` (kV/cm, the top of the scan).
fn draw_measured_thresholds<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    points: &[PhasePoint],
    top: f64,
) -> DrawResult<DB> {
    let kv = |e: f64| e / KV_PER_CM;
    let measured = |pick: fn(&PhasePoint) -> Option<f64>| -> Vec<(f64, f64)> {
        points
            .iter()
            .filter_map(|p| pick(p).map(|e| (p.frequency, kv(e))))
            .collect()
    };
    let unreached = |pick: fn(&PhasePoint) -> Option<f64>| -> Vec<(f64, f64)> {
        points
            .iter()
            .filter(|p| pick(p).is_none())
            .map(|p| (p.frequency, top))
            .collect()
    };
    let e1_points = measured(|p| p.measured.e1);
    chart.draw_series(LineSeries::new(e1_points.clone(), RED.stroke_width(2)))?;
    chart.draw_series(e1_points.iter().map(|&p| Circle::new(p, 5, RED.filled())))?;
    chart.draw_series(
        unreached(|p| p.measured.e1)
            .into_iter()
            .map(|p| Circle::new(p, 5, RED.stroke_width(2))),
    )?;
    let e2_points = measured(|p| p.measured.e2);
    chart.draw_series(LineSeries::new(e2_points.clone(), BLUE.stroke_width(2)))?;
    chart.draw_series(
        e2_points
            .iter()
            .map(|&p| TriangleMarker::new(p, 7, BLUE.filled())),
    )?;
    chart.draw_series(
        unreached(|p| p.measured.e2)
            .into_iter()
            .map(|p| TriangleMarker::new(p, 7, BLUE.stroke_width(2))),
    )?;
    let nucleation = measured(|p| p.measured.nucleation);
    chart.draw_series(
        nucleation
            .iter()
            .map(|&p| Cross::new(p, 6, GREEN.stroke_width(2))),
    )?;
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
    chart.draw_series(DashedLineSeries::new(
        line(model.e1),
        6,
        4,
        BLACK.stroke_width(2),
    ))?;
    if model.e2 != model.e1 {
        chart.draw_series(DashedLineSeries::new(
            line(model.e2),
            14,
            6,
            RGBColor(128, 128, 128).stroke_width(2),
        ))?;
    }
    Ok(())
}

/// Writes the phase diagram of `points` to `path` (PNG or SVG by the
/// extension); `range` (V/m) is the span of the scanned amplitudes,
/// `medium` ends the caption.
pub fn write_phase_diagram_plot(
    path: &Path,
    points: &[PhasePoint],
    model: &ModelThresholds,
    range: [f64; 2],
    medium: &str,
) -> Result<()> {
    if points.is_empty() {
        return Err(Error::Output(format!(
            "{}: nothing to plot: no frequency was completed",
            path.display()
        )));
    }
    struct Phase<'a>(&'a [PhasePoint], &'a ModelThresholds, [f64; 2], &'a str);
    impl Drawing for Phase<'_> {
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
            draw_phase(root, self.0, self.1, self.2, self.3)
        }
    }
    write_drawing(path, SIZE, &Phase(points, model, range, medium))
}
