//! Log-log plots of the coarsening series `N(t)` and `<R>(t)` with their
//! fitted power laws, as PNG or SVG.
//!
//! Owns the plot layout: two panels side by side, the data as dots (filled
//! inside the fit window, open outside it) and each fit as a line over the
//! points it used, with its exponent in the legend. Text uses the embedded
//! font of [`crate::output::picture`].

use crate::analysis::coarsening::{CoarseningFit, CoarseningSeries, PowerLawFit};
use crate::error::{Error, Result};
use crate::output::legend::{legend_below, Entry, Mark};
use crate::output::picture::{write_drawing, Drawing, ImageFormat};
use plotters::coord::combinators::{LogCoord, WithKeyPoints};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Plot size, px.
const SIZE: (u32, u32) = (1400, 720);

/// A compact axis label: `0.01`, `2.5`, `300`, `1e-4`, `1.25e-4` (as many
/// digits as the tick has, up to six).
pub(crate) fn tick(x: &f64) -> String {
    let a = x.abs();
    if a == 0.0 {
        "0".into()
    } else if (1e-2..1e4).contains(&a) {
        let s = format!("{x:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        // Six significant digits at most, shortest form: 1.2e-4, not 1.2000e-4.
        let rounded: f64 = format!("{x:.5e}").parse().unwrap_or(*x);
        format!("{rounded:e}")
    }
}

/// A range around `[lo, hi]` with some room on a log axis.
pub(crate) fn log_range(lo: f64, hi: f64) -> std::ops::Range<f64> {
    if lo < hi {
        let f = (hi / lo).powf(0.05);
        lo / f..hi * f
    } else {
        lo / 1.5..hi * 1.5
    }
}

/// Tick values on a log axis over `range`: the decades, with 2 and 5
/// times them (or every digit) when the range holds few decades; within
/// less than a decade, evenly spaced round values (1, 2 or 5 times a power
/// of ten apart), so that an axis always carries at least three labels.
pub(crate) fn log_ticks(range: &std::ops::Range<f64>) -> Vec<f64> {
    let (lo, hi) = (range.start, range.end);
    let ticks = |mantissas: &[f64]| -> Vec<f64> {
        let mut v = Vec::new();
        let k0 = lo.log10().floor() as i32;
        let k1 = hi.log10().ceil() as i32;
        for k in k0..=k1 {
            for &m in mantissas {
                let x = m * 10f64.powi(k);
                if x >= lo && x <= hi {
                    v.push(x);
                }
            }
        }
        v
    };
    for mantissas in [
        &[1.0][..],
        &[1.0, 2.0, 5.0],
        &[1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0],
    ] {
        let v = ticks(mantissas);
        if v.len() >= 3 {
            return v;
        }
    }
    linear_ticks(lo, hi)
}

/// Round values from `lo` to `hi`, 1, 2 or 5 times a power of ten apart,
/// at least three and at most about eight.
fn linear_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return vec![lo];
    }
    let p = 10f64.powf(((hi - lo) / 3.0).log10().floor());
    let step = [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&d| (hi - lo) / d >= 3.0)
        .unwrap_or(p);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last)
        .map(|k| {
            // The decimal nearest the round value, not k * step's round-off.
            let x = k as f64 * step;
            format!("{x:.12e}").parse().unwrap_or(x)
        })
        .collect()
}

/// A log axis with ticks at the decades (and 2, 5 times them when few).
pub(crate) type LogAxis = WithKeyPoints<LogCoord<f64>>;

/// A log-log chart on a drawing backend.
pub(crate) type LogLogChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<LogAxis, LogAxis>>;

/// A titled log-log chart on `area` covering `x` and `y` (`(min, max)`, with
/// some room), its mesh drawn with the axis names `desc = (x, y)`.
pub(crate) fn log_log_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: &str,
    x: (f64, f64),
    y: (f64, f64),
    desc: (&str, &str),
) -> std::result::Result<LogLogChart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    let axis = |(lo, hi): (f64, f64)| {
        let r = log_range(lo, hi);
        let ticks = log_ticks(&r);
        r.log_scale().with_key_points(ticks)
    };
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 26))
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(axis(x), axis(y))?;
    chart
        .configure_mesh()
        .x_desc(desc.0)
        .y_desc(desc.1)
        .light_line_style(TRANSPARENT)
        .bold_line_style(BLACK.mix(0.15))
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 20))
        .draw()?;
    Ok(chart)
}

/// One panel: `y(t)` with its fit, and its legend below the chart. `rows`
/// are every row's `(t, y)`; those with `t <= 0` cannot be drawn on a log
/// axis and those with `y = 0` (no cluster counted) are drawn as open
/// triangles on the time axis, both explained in the legend.
fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    y_name: &str,
    rows: &[(f64, f64)],
    window: [f64; 2],
    fit: Option<&PowerLawFit>,
    time_axis: &str,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let drawable = |p: &&(f64, f64)| p.0.is_finite() && p.0 > 0.0 && p.1.is_finite();
    let points: Vec<(f64, f64)> = rows
        .iter()
        .filter(drawable)
        .filter(|p| p.1 > 0.0)
        .copied()
        .collect();
    let empty: Vec<f64> = rows
        .iter()
        .filter(drawable)
        .filter(|p| p.1 <= 0.0)
        .map(|p| p.0)
        .collect();
    let not_drawable = rows.len() - points.len() - empty.len();
    let inside = |t: f64| t >= window[0] && t <= window[1];
    let mut entries = vec![Entry::new(
        Mark::Dot {
            color: BLUE,
            filled: true,
            r: 3,
        },
        "data (in fit window)",
    )];
    if points.iter().any(|p| !inside(p.0)) {
        entries.push(Entry::new(
            Mark::Dot {
                color: BLUE,
                filled: false,
                r: 3,
            },
            "data (outside the fit window)",
        ));
    }
    if let Some(f) = fit {
        entries.push(Entry::new(
            Mark::Line(RED),
            format!(
                "fit: t^({:.3} \u{b1} {:.3}), {} points",
                f.exponent, f.exponent_error, f.points
            ),
        ));
    }
    if !empty.is_empty() {
        entries.push(Entry::new(
            Mark::Triangle {
                color: BLUE,
                filled: false,
            },
            format!(
                "no cluster counted at {} (N = 0: not on a log axis), marked on the t axis",
                crate::output::counted(empty.len() as u64, "time")
            ),
        ));
    }
    if not_drawable > 0 {
        entries.push(Entry::new(
            Mark::Note,
            format!(
                "{} with t <= 0 not drawn (log axis)",
                crate::output::counted(not_drawable as u64, "row")
            ),
        ));
    }
    let chart_area = legend_below(area, &entries, 1, 16)?;
    let t_all = points.iter().map(|p| p.0).chain(empty.iter().copied());
    let (tmin, tmax) = t_all.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
        (a.min(t), b.max(t))
    });
    let (ymin, ymax) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    let (ymin, ymax) = if ymin.is_finite() {
        (ymin, ymax)
    } else {
        (1.0, 10.0)
    };
    // The fit line stays inside the chart: its ends widen the range.
    let (ymin, ymax) = fit.map_or((ymin, ymax), |f| {
        f.span
            .iter()
            .map(|&t| f.value(t))
            .filter(|v| v.is_finite() && *v > 0.0)
            .fold((ymin, ymax), |(a, b), v| (a.min(v), b.max(v)))
    });
    let mut chart = log_log_chart(
        &chart_area,
        title,
        (tmin, tmax),
        (ymin, ymax),
        (time_axis, y_name),
    )?;
    chart.draw_series(
        points
            .iter()
            .filter(|p| inside(p.0))
            .map(|&p| Circle::new(p, 3, BLUE.filled())),
    )?;
    chart.draw_series(
        points
            .iter()
            .filter(|p| !inside(p.0))
            .map(|&p| Circle::new(p, 3, BLUE.stroke_width(1))),
    )?;
    let bottom = chart.y_range().start;
    chart.draw_series(
        empty
            .iter()
            .map(|&t| TriangleMarker::new((t, bottom), 6, BLUE.stroke_width(1))),
    )?;
    if let Some(f) = fit {
        let [t0, t1] = f.span;
        let n = 50;
        let line = (0..=n).map(|k| {
            let t = t0 * (t1 / t0).powf(k as f64 / n as f64);
            (t, f.value(t))
        });
        chart.draw_series(LineSeries::new(line, RED.stroke_width(2)))?;
    }
    Ok(())
}

/// Draws both panels on `root`.
fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    series: &CoarseningSeries,
    fit: &CoarseningFit,
    window: [f64; 2],
    time_axis: &str,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let rows = |y: &[f64]| -> Vec<(f64, f64)> {
        series.t.iter().copied().zip(y.iter().copied()).collect()
    };
    let panels = root.split_evenly((1, 2));
    panel(
        &panels[0],
        "number of clusters N(t)",
        "N",
        &rows(&series.clusters),
        window,
        fit.clusters.as_ref(),
        time_axis,
    )?;
    panel(
        &panels[1],
        "mean cluster radius <R>(t)",
        "<R> (m)",
        &rows(&series.mean_radius),
        window,
        fit.mean_radius.as_ref(),
        time_axis,
    )?;
    Ok(())
}

/// Writes the log-log plot of `N(t)` and `<R>(t)` with their fits to
/// `path` (PNG or SVG by the extension). `window = [from, to]` is the fit
/// window (points inside it are filled); `time_axis` labels the time axis
/// (e.g. `t (s)`). Rows with `N = 0` (no cluster) are marked on the time
/// axis, rows with `t <= 0` counted in the legend; with no row that has
/// clusters at `t > 0`, this is an error.
pub fn write_coarsening_plot(
    path: &Path,
    series: &CoarseningSeries,
    fit: &CoarseningFit,
    window: [f64; 2],
    time_axis: &str,
) -> Result<()> {
    ImageFormat::from_path(path)?;
    let any = (0..series.t.len()).any(|k| {
        series.t[k] > 0.0
            && series
                .clusters
                .get(k)
                .is_some_and(|&n| n > 0.0 && n.is_finite())
            && series
                .mean_radius
                .get(k)
                .is_some_and(|&r| r > 0.0 && r.is_finite())
    });
    if !any {
        return Err(Error::Output(format!(
            "{}: nothing to plot: no row with t > 0 and clusters",
            path.display()
        )));
    }
    struct Coarsening<'a>(&'a CoarseningSeries, &'a CoarseningFit, [f64; 2], &'a str);
    impl Drawing for Coarsening<'_> {
        fn draw<DB: DrawingBackend>(
            &self,
            root: &DrawingArea<DB, Shift>,
        ) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
            draw(root, self.0, self.1, self.2, self.3)
        }
    }
    write_drawing(path, SIZE, &Coarsening(series, fit, window, time_axis))
}
