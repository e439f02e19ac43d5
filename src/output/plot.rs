//! Log-log plots of the coarsening series `N(t)` and `<R>(t)` with their
//! fitted power laws, as PNG or SVG.
//!
//! Owns the plot layout: two panels side by side, the data as dots (filled
//! inside the fit window, open outside it) and each fit as a line over the
//! points it used, with its exponent in the legend. Text uses the embedded
//! font of [`crate::output::picture`].

use crate::analysis::coarsening::{CoarseningFit, CoarseningSeries, PowerLawFit};
use crate::error::{Error, Result};
use crate::output::picture::{write_drawing, Drawing, ImageFormat};
use plotters::coord::combinators::{LogCoord, WithKeyPoints};
use plotters::coord::CoordTranslate;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Plot size, px.
const SIZE: (u32, u32) = (1400, 620);

/// A compact axis label: `0.01`, `2.5`, `300`, `1e-4`.
pub(crate) fn tick(x: &f64) -> String {
    let a = x.abs();
    if a == 0.0 {
        "0".into()
    } else if (1e-2..1e4).contains(&a) {
        let s = format!("{x:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        let s = format!("{x:.1e}");
        s.replace(".0e", "e")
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
/// times them (or every digit) when the range holds few decades.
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
    let decades = ticks(&[1.0]);
    if decades.len() >= 3 {
        return decades;
    }
    let coarse = ticks(&[1.0, 2.0, 5.0]);
    if coarse.len() >= 3 {
        return coarse;
    }
    ticks(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0])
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

/// The legend box of a chart at `position`, half-transparent.
pub(crate) fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    font_size: u32,
    position: SeriesLabelPosition,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    chart
        .configure_series_labels()
        .label_font(("sans-serif", font_size))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(position)
        .draw()
}

/// One panel: `y(t)` with its fit.
fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    y_name: &str,
    points: &[(f64, f64)],
    window: [f64; 2],
    fit: Option<&PowerLawFit>,
    time_axis: &str,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (tmin, tmax) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let (ymin, ymax) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    let mut chart = log_log_chart(area, title, (tmin, tmax), (ymin, ymax), (time_axis, y_name))?;
    let inside = |t: f64| t >= window[0] && t <= window[1];
    chart
        .draw_series(
            points
                .iter()
                .filter(|p| inside(p.0))
                .map(|&p| Circle::new(p, 3, BLUE.filled())),
        )?
        .label("data (in fit window)")
        .legend(|(x, y)| Circle::new((x + 10, y), 3, BLUE.filled()));
    if points.iter().any(|p| !inside(p.0)) {
        chart
            .draw_series(
                points
                    .iter()
                    .filter(|p| !inside(p.0))
                    .map(|&p| Circle::new(p, 3, BLUE.stroke_width(1))),
            )?
            .label("data (outside)")
            .legend(|(x, y)| Circle::new((x + 10, y), 3, BLUE.stroke_width(1)));
    }
    if let Some(f) = fit {
        let [t0, t1] = f.span;
        let n = 50;
        let line = (0..=n).map(|k| {
            let t = t0 * (t1 / t0).powf(k as f64 / n as f64);
            (t, f.value(t))
        });
        chart
            .draw_series(LineSeries::new(line, RED.stroke_width(2)))?
            .label(format!(
                "fit: t^({:.3} \u{b1} {:.3}), {} points",
                f.exponent, f.exponent_error, f.points
            ))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
    }
    draw_legend(&mut chart, 16, SeriesLabelPosition::UpperRight)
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
    let usable = |y: &[f64]| -> Vec<(f64, f64)> {
        series
            .t
            .iter()
            .zip(y)
            .zip(series.clusters.iter().zip(&series.mean_radius))
            .filter(|((t, y), (n, r))| {
                t.is_finite() && y.is_finite() && **t > 0.0 && **y > 0.0 && **n > 0.0 && **r > 0.0
            })
            .map(|((&t, &y), _)| (t, y))
            .collect()
    };
    let panels = root.split_evenly((1, 2));
    panel(
        &panels[0],
        "number of clusters N(t)",
        "N",
        &usable(&series.clusters),
        window,
        fit.clusters.as_ref(),
        time_axis,
    )?;
    panel(
        &panels[1],
        "mean cluster radius <R>(t)",
        "<R> (m)",
        &usable(&series.mean_radius),
        window,
        fit.mean_radius.as_ref(),
        time_axis,
    )?;
    Ok(())
}

/// Writes the log-log plot of `N(t)` and `<R>(t)` with their fits to
/// `path` (PNG or SVG by the extension). `window = [from, to]` is the fit
/// window (points inside it are filled); `time_axis` labels the time axis
/// (e.g. `t (s)`). Rows with `t <= 0`, `N = 0` or
/// `<R> = 0` are not drawn; with no row left, this is an error.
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
