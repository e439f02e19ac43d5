//! The speed-against-error picture of `edgran accuracy`: one log-log panel
//! per case, error against wall time, the event-driven engine in blue and
//! the time-stepped integrator in red, each point labelled with its knob.
//!
//! Owns the layout only; the numbers come from
//! [`crate::analysis::accuracy`] through the command line. Axis helpers and
//! the embedded font are shared with [`crate::output::plot`].

use crate::error::{Error, Result};
use crate::output::legend::{draw_legend_strip, legend_below, Entry, Mark};
use crate::output::picture::{write_drawing, Drawing, ImageFormat};
use crate::output::plot::{log_range, log_ticks, tick};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::ops::Range;
use std::path::Path;

/// One measured point.
#[derive(Debug, Clone, PartialEq)]
pub struct AccuracyPoint {
    /// `event` or `timestep`.
    pub method: String,
    /// Short label drawn beside the point (the knob).
    pub label: String,
    /// Wall time, s.
    pub wall_time: f64,
    /// Error (the panel says of what); 0 is drawn at the bottom edge.
    pub error: f64,
    /// Standard error of `error`, if it has one.
    pub error_bar: Option<f64>,
}

/// One panel: a case and its points.
#[derive(Debug, Clone, PartialEq)]
pub struct AccuracyPanel {
    /// Title above the panel.
    pub title: String,
    /// Name of the error on the y axis.
    pub y_name: String,
    /// The points.
    pub points: Vec<AccuracyPoint>,
    /// The measurements that gave no point (failed, skipped), each with
    /// its reason: written under the panel.
    pub missing: Vec<String>,
}

/// Panel size, px.
const PANEL: (u32, u32) = (700, 560);
/// Height of the legend strip above the panels, px.
const LEGEND_HEIGHT: u32 = 60;

/// Blue for the event engine, red for the time stepper, grey for
/// references and noise floors.
fn color_of(method: &str) -> RGBColor {
    match method {
        "event" => RGBColor(31, 90, 200),
        "timestep" => RGBColor(200, 40, 40),
        _ => RGBColor(110, 110, 110),
    }
}

/// The log ranges of a panel's points, wall time and error (error bars
/// included), and the floor at which an error of 0 is drawn: a third of the
/// least positive error.
fn panel_ranges(usable: &[&AccuracyPoint]) -> (Range<f64>, Range<f64>, f64) {
    let fold = |f: &dyn Fn(&AccuracyPoint) -> f64| {
        usable
            .iter()
            .map(|p| f(p))
            .filter(|v| *v > 0.0 && v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            })
    };
    let (wmin, wmax) = fold(&|p| p.wall_time);
    let (mut emin, mut emax) = fold(&|p| p.error);
    let (bmin, bmax) = fold(&|p| p.error + p.error_bar.unwrap_or(0.0));
    emax = emax.max(bmax);
    if !emin.is_finite() {
        // Every error is 0.
        emin = bmin.min(1e-16);
        emax = emax.max(emin * 10.0);
    }
    let floor = emin / 3.0;
    let xr = log_range(wmin, wmax * 3.0);
    let yr = log_range(floor, emax);
    (xr, yr, floor)
}

/// The methods of the points, in the order they first appear.
fn methods_of<'p>(usable: &[&'p AccuracyPoint]) -> Vec<&'p str> {
    let mut methods: Vec<&str> = Vec::new();
    for &p in usable {
        if !methods.contains(&p.method.as_str()) {
            methods.push(p.method.as_str());
        }
    }
    methods
}

/// One panel: the points of each method joined by a line, with error bars
/// and knob labels.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &AccuracyPanel,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let usable: Vec<&AccuracyPoint> = panel
        .points
        .iter()
        .filter(|p| p.wall_time > 0.0 && p.wall_time.is_finite() && p.error.is_finite())
        .collect();
    if usable.is_empty() {
        area.titled(&format!("{} (no data)", panel.title), ("sans-serif", 20))?;
        return Ok(());
    }
    let missing: Vec<String> = panel
        .points
        .iter()
        .filter(|p| !usable.iter().any(|u| std::ptr::eq(*u, *p)))
        .map(|p| format!("{} {}: no finite error or wall time", p.method, p.label))
        .chain(panel.missing.iter().cloned())
        .collect();
    let notes: Vec<Entry> = missing
        .iter()
        .map(|m| Entry::new(Mark::Note, format!("not shown: {m}")))
        .collect();
    let area = legend_below(area, &notes, 1, 13)?;
    let (xr, yr, floor) = panel_ranges(&usable);
    let mut chart = ChartBuilder::on(&area)
        .caption(&panel.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(
            xr.clone().log_scale().with_key_points(log_ticks(&xr)),
            yr.clone().log_scale().with_key_points(log_ticks(&yr)),
        )?;
    chart
        .configure_mesh()
        .x_desc("wall time (s)")
        .y_desc(panel.y_name.as_str())
        .light_line_style(TRANSPARENT)
        .bold_line_style(BLACK.mix(0.15))
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()?;
    for method in methods_of(&usable) {
        let color = color_of(method);
        let mine: Vec<&&AccuracyPoint> = usable.iter().filter(|p| p.method == method).collect();
        if mine.is_empty() {
            continue;
        }
        let at = |p: &AccuracyPoint| (p.wall_time, p.error.max(floor));
        chart.draw_series(LineSeries::new(
            mine.iter().map(|p| at(p)),
            color.mix(0.5).stroke_width(1),
        ))?;
        for p in &mine {
            let (x, y) = at(p);
            if let Some(bar) = p.error_bar.filter(|b| b.is_finite() && *b > 0.0) {
                let lo = (p.error - bar).max(floor);
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(x, lo), (x, p.error + bar)],
                    color.stroke_width(1),
                )))?;
            }
            let style = if p.error > 0.0 {
                color.filled()
            } else {
                color.stroke_width(1)
            };
            chart.draw_series(std::iter::once(Circle::new((x, y), 4, style)))?;
            chart.draw_series(std::iter::once(Text::new(
                p.label.clone(),
                (x * 1.15, y),
                ("sans-serif", 12).into_font().color(&color),
            )))?;
        }
    }
    Ok(())
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panels: &[AccuracyPanel],
    columns: usize,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    // One legend for every panel, above them: the colours are the same.
    let legend = [
        Entry::new(
            Mark::Dot {
                color: color_of("event"),
                filled: true,
                r: 4,
            },
            "event engine (label: root tolerance)",
        ),
        Entry::new(
            Mark::Dot {
                color: color_of("timestep"),
                filled: true,
                r: 4,
            },
            "time stepper (label: dt, s)",
        ),
        Entry::new(
            Mark::Dot {
                color: color_of("reference"),
                filled: true,
                r: 4,
            },
            "reference (dd: double-double) or noise floor (E0(1+1e-13))",
        ),
        Entry::new(
            Mark::Dot {
                color: color_of("event"),
                filled: false,
                r: 4,
            },
            "open: error 0, drawn at the bottom edge",
        ),
    ];
    let (legend_area, root) = root.split_vertically(LEGEND_HEIGHT);
    draw_legend_strip(&legend_area, &legend, 2, 15)?;
    let rows = panels.len().div_ceil(columns);
    let areas = root.split_evenly((rows, columns));
    for (area, panel) in areas.iter().zip(panels) {
        draw_panel(area, panel)?;
    }
    Ok(())
}

/// Writes the panels, `columns` per row, to `path` (PNG or SVG by the
/// extension). Errors of 0 are drawn as open circles on the bottom edge.
pub fn write_accuracy_plot(path: &Path, panels: &[AccuracyPanel], columns: usize) -> Result<()> {
    ImageFormat::from_path(path)?;
    if panels.is_empty() || columns == 0 {
        return Err(Error::Output(format!(
            "{}: nothing to plot",
            path.display()
        )));
    }
    let rows = panels.len().div_ceil(columns) as u32;
    let size = (PANEL.0 * columns as u32, PANEL.1 * rows + LEGEND_HEIGHT);
    struct Panels<'a>(&'a [AccuracyPanel], usize);
    impl Drawing for Panels<'_> {
        fn draw<DB: DrawingBackend>(
            &self,
            root: &DrawingArea<DB, Shift>,
        ) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
            draw(root, self.0, self.1)
        }
    }
    write_drawing(path, size, &Panels(panels, columns))
}
