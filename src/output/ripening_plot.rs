//! The pictures of `edgran ripening`, as PNG and SVG.
//!
//! Owns their layout, one picture per diagnostic, each window in its own
//! colour, legends in strips below the charts (never over the data):
//!
//! - `growth`: `dR/dt` against `1/R` with each window's fitted line, and
//!   the fitted `R_c` (with its error) against the window's `<R>`, the
//!   line `R_c = <R>` through them;
//! - `distribution`: per window the histogram of `u = R/<R>` (all clusters,
//!   and without those in a merger) over the 2D Wagner form;
//! - `mass`: `N <R>^2` and `sum pi R^2`, the grains in clusters, and the gas
//!   density with its late-time plateau, against time;
//! - `dissolution`: the area of each dissolving cluster against time with
//!   its fitted line.
//!
//! Text uses the embedded font of [`crate::output::picture`].

use crate::analysis::ripening::{Ripening, WagnerLaw, WindowReport, BIN_WIDTH};
use crate::error::Result;
use crate::output::legend::{legend_below, Entry, Mark};
use crate::output::picture::{write_drawing, Drawing};
use crate::output::plot::{log_log_chart, log_range, tick};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::f64::consts::PI;
use std::path::Path;

/// The pictures' base names; each is written as `.png` and `.svg`.
pub const PICTURES: [&str; 4] = ["growth", "distribution", "mass", "dissolution"];

/// Legend text size, px.
const FONT: u32 = 15;

type DrawResult<DB> =
    std::result::Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;
type Area<DB> = DrawingArea<DB, Shift>;
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The colour of window `k`.
fn colour(k: usize) -> RGBColor {
    const COLOURS: [RGBColor; 8] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
        RGBColor(255, 127, 14),
        RGBColor(23, 190, 207),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
    ];
    COLOURS[k % COLOURS.len()]
}

/// The range of the finite `values` with 5% room (`[0, 1]` with none, or
/// when they are all 0).
fn span(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() || (lo == 0.0 && hi == 0.0) {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.05 * lo.abs()
    };
    (lo - pad, hi + pad)
}

/// A titled linear chart on `area` over `x` and `y`, axes named `desc`.
fn chart<'a, DB: DrawingBackend>(
    area: &'a Area<DB>,
    title: &str,
    x: (f64, f64),
    y: (f64, f64),
    desc: (&str, &str),
) -> std::result::Result<Chart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 22))
        .margin(14)
        .x_label_area_size(46)
        .y_label_area_size(86)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)?;
    chart
        .configure_mesh()
        .x_desc(desc.0)
        .y_desc(desc.1)
        .light_line_style(TRANSPARENT)
        .bold_line_style(BLACK.mix(0.15))
        .x_label_formatter(&|v| tick(&snap_to_zero(*v, x)))
        .y_label_formatter(&|v| tick(&snap_to_zero(*v, y)))
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 17))
        .draw()?;
    Ok(chart)
}

/// A tick value within round-off of zero on an axis over `range` is zero
/// (the mesh's steps from a negative bound add up to -4e-22, not 0).
fn snap_to_zero(v: f64, range: (f64, f64)) -> f64 {
    if v.abs() <= 1e-9 * (range.1 - range.0).abs() {
        0.0
    } else {
        v
    }
}

/// `[t0, t1] s` of a window, for legends.
fn window_name(k: usize, w: &WindowReport) -> String {
    format!(
        "window {} [{}, {}] s",
        k + 1,
        tick(&w.window.from),
        tick(&w.window.to)
    )
}

/// `dR/dt` against `1/R` with the fits, and `R_c` against `<R>`.
fn draw_growth<DB: DrawingBackend>(root: &Area<DB>, r: &Ripening) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let panels = root.split_evenly((1, 2));
    let mut entries = Vec::new();
    for (k, w) in r.windows.iter().enumerate() {
        let text = match &w.growth {
            Some(g) => format!(
                "{}: D = {:.3e} \u{b1} {:.1e} m^2/s, R_c = {:.3e} \u{b1} {:.1e} m",
                window_name(k, w),
                g.d,
                g.d_error,
                g.critical_radius,
                g.critical_radius_error
            ),
            None => format!("{}: no fit", window_name(k, w)),
        };
        entries.push(Entry::new(Mark::Line(colour(k)), text));
    }
    entries.push(Entry::new(
        Mark::Note,
        "dots: finite differences of surviving clusters; lines: weighted fits dR/dt = D (1/R_c - 1/R)",
    ));
    let area = legend_below(&panels[0], &entries, 1, FONT)?;
    let points = || r.windows.iter().flat_map(|w| w.growth_points.iter());
    let x = span(points().map(|p| p.inverse_radius));
    let y = span(points().map(|p| p.rate).chain([0.0]));
    let mut c = chart(
        &area,
        "growth rate against curvature",
        x,
        y,
        ("1/R (1/m)", "dR/dt (m/s)"),
    )?;
    c.draw_series(std::iter::once(PathElement::new(
        vec![(x.0, 0.0), (x.1, 0.0)],
        BLACK.mix(0.4).stroke_width(1),
    )))?;
    for (k, w) in r.windows.iter().enumerate() {
        let style = colour(k).mix(0.6).filled();
        c.draw_series(
            w.growth_points
                .iter()
                .map(|p| Circle::new((p.inverse_radius, p.rate), 2, style)),
        )?;
        if let Some(g) = &w.growth {
            let (lo, hi) = span(w.growth_points.iter().map(|p| p.inverse_radius));
            c.draw_series(LineSeries::new(
                [lo, hi].map(|x| (x, g.line.value(x))),
                colour(k).stroke_width(2),
            ))?;
        }
    }
    draw_critical_radius(&panels[1], r)
}

/// The fitted `R_c` against `<R>` per window on log axes, with `R_c =
/// <R>`; error bars are clipped to the chart, windows without a positive
/// `R_c` are counted in the legend.
fn draw_critical_radius<DB: DrawingBackend>(area: &Area<DB>, r: &Ripening) -> DrawResult<DB> {
    let fitted: Vec<(usize, f64, f64, f64)> = r
        .windows
        .iter()
        .enumerate()
        .filter_map(|(k, w)| {
            let g = w.growth?;
            (g.critical_radius > 0.0 && w.mean_radius > 0.0).then_some((
                k,
                w.mean_radius,
                g.critical_radius,
                g.critical_radius_error,
            ))
        })
        .collect();
    let mut entries = vec![
        Entry::new(
            Mark::Dot {
                color: BLACK,
                filled: true,
                r: 5,
            },
            "fitted R_c \u{b1} its standard error (clipped to the chart), window colours",
        ),
        Entry::new(Mark::Line(RGBColor(128, 128, 128)), "R_c = <R> (2D LSW)"),
    ];
    let missing = r.windows.len() - fitted.len();
    if missing > 0 {
        entries.push(Entry::new(
            Mark::Note,
            format!(
                "{} without a positive R_c (no fit, or no cluster grows) not drawn",
                crate::output::counted(missing as u64, "window")
            ),
        ));
    }
    let area = legend_below(area, &entries, 1, FONT)?;
    let values = fitted.iter().flat_map(|p| [p.1, p.2]);
    let (lo, hi) = values.fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
    let (lo, hi) = if lo.is_finite() {
        (lo, hi)
    } else {
        (1e-4, 1e-3)
    };
    let range = log_range(lo, hi);
    let mut c = log_log_chart(
        &area,
        "critical radius against mean radius",
        (lo, hi),
        (lo, hi),
        ("<R> (m)", "R_c (m)"),
    )?;
    c.draw_series(LineSeries::new(
        [(range.start, range.start), (range.end, range.end)],
        RGBColor(128, 128, 128).stroke_width(1),
    ))?;
    let clip = |y: f64| y.clamp(range.start, range.end);
    for &(k, x, y, e) in &fitted {
        let e = if e.is_finite() { e } else { 0.0 };
        c.draw_series(std::iter::once(PathElement::new(
            vec![(x, clip(y - e)), (x, clip(y + e))],
            colour(k).stroke_width(2),
        )))?;
        c.draw_series(std::iter::once(Circle::new((x, y), 5, colour(k).filled())))?;
    }
    Ok(())
}

/// One panel per window: histograms of `u` and the Wagner form.
fn draw_distribution<DB: DrawingBackend>(root: &Area<DB>, r: &Ripening) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let n = r.windows.len().max(1);
    let columns = n.min(4);
    let rows = n.div_ceil(columns);
    let panels = root.split_evenly((rows, columns));
    let law = WagnerLaw::new();
    for ((k, w), area) in r.windows.iter().enumerate().zip(&panels) {
        let (all, unmerged) = (&w.sizes, &w.sizes_without_mergers);
        let entries = [
            Entry::new(
                Mark::Line(colour(k)),
                format!(
                    "all: {} u, KS {:.3} (1%: {:.3})",
                    all.u.len(),
                    all.ks,
                    all.critical
                ),
            ),
            Entry::new(
                Mark::Dot {
                    color: BLACK,
                    filled: false,
                    r: 4,
                },
                format!(
                    "no mergers: {} u, KS {:.3} (1%: {:.3})",
                    unmerged.u.len(),
                    unmerged.ks,
                    unmerged.critical
                ),
            ),
            Entry::new(Mark::Line(BLACK), "2D Wagner g(u)"),
        ];
        let area = legend_below(area, &entries, 1, FONT)?;
        let top_u = all.u.last().copied().unwrap_or(0.0).clamp(2.5, 4.0);
        let bins = ((top_u / BIN_WIDTH).ceil() as usize).min(all.counts.len());
        let peak = (0..bins)
            .map(|b| all.density(b).max(unmerged.density(b)))
            .chain((0..200).map(|j| law.density(j as f64 * 0.01)))
            .fold(0.0, f64::max);
        let title = format!("f(u), {}", window_name(k, w));
        let mut c = chart(
            &area,
            &title,
            (0.0, top_u),
            (0.0, 1.08 * peak),
            ("u = R/<R>", "f(u)"),
        )?;
        let steps = (0..bins).flat_map(|b| {
            let (lo, hi) = (b as f64 * BIN_WIDTH, (b + 1) as f64 * BIN_WIDTH);
            [(lo, all.density(b)), (hi, all.density(b))]
        });
        c.draw_series(LineSeries::new(steps, colour(k).stroke_width(2)))?;
        c.draw_series((0..bins).map(|b| {
            let u = (b as f64 + 0.5) * BIN_WIDTH;
            Circle::new((u, unmerged.density(b)), 4, BLACK.stroke_width(1))
        }))?;
        let curve = (0..=400).map(|j| {
            let u = top_u * j as f64 / 400.0;
            (u, law.density(u))
        });
        c.draw_series(LineSeries::new(curve, BLACK.stroke_width(2)))?;
    }
    Ok(())
}

/// Clustered area, grains in clusters and the gas against time.
fn draw_mass<DB: DrawingBackend>(root: &Area<DB>, r: &Ripening) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let panels = root.split_evenly((1, 3));
    let t = span(r.mass.iter().map(|m| m.time));
    let (blue, red) = (colour(0), colour(1));
    let entries = [
        Entry::new(Mark::Line(blue), "N <R>^2"),
        Entry::new(Mark::Line(red), "sum of pi R^2"),
    ];
    let area = legend_below(&panels[0], &entries, 1, FONT)?;
    let y = span(
        r.mass
            .iter()
            .flat_map(|m| [m.n_mean_r2, m.cluster_area])
            .chain([0.0]),
    );
    let mut c = chart(&area, "clustered area", t, y, ("t (s)", "area (m^2)"))?;
    c.draw_series(LineSeries::new(
        r.mass.iter().map(|m| (m.time, m.n_mean_r2)),
        blue.stroke_width(2),
    ))?;
    c.draw_series(LineSeries::new(
        r.mass.iter().map(|m| (m.time, m.cluster_area)),
        red.stroke_width(2),
    ))?;

    let entries = [Entry::new(Mark::Line(blue), "grains in clusters")];
    let area = legend_below(&panels[1], &entries, 1, FONT)?;
    let y = span(r.mass.iter().map(|m| m.in_clusters as f64).chain([0.0]));
    let mut c = chart(&area, "grains in clusters", t, y, ("t (s)", "grains"))?;
    let grains = r.mass.iter().map(|m| (m.time, m.in_clusters as f64));
    c.draw_series(LineSeries::new(grains, blue.stroke_width(2)))?;

    let p = &r.plateau;
    let entries = [
        Entry::new(
            Mark::Line(blue),
            "gas density (grains not resting / box area)",
        ),
        Entry::new(
            Mark::Line(BLACK),
            format!(
                "plateau n_inf = {:.3e} 1/m^2 (mean from t = {})",
                p.density,
                tick(&p.from)
            ),
        ),
    ];
    let area = legend_below(&panels[2], &entries, 1, FONT)?;
    let y = span(r.mass.iter().map(|m| m.gas_density).chain([0.0, p.density]));
    let mut c = chart(&area, "gas density", t, y, ("t (s)", "n (1/m^2)"))?;
    let gas = r.mass.iter().map(|m| (m.time, m.gas_density));
    c.draw_series(LineSeries::new(gas, blue.stroke_width(2)))?;
    c.draw_series(LineSeries::new(
        [(p.from.max(t.0), p.density), (t.1, p.density)],
        BLACK.stroke_width(2),
    ))?;
    Ok(())
}

/// The areas of the dissolving clusters with their lines.
fn draw_dissolution<DB: DrawingBackend>(
    root: &Area<DB>,
    r: &Ripening,
    below: f64,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let mut entries = Vec::new();
    for (k, w) in r.windows.iter().enumerate() {
        let n = w.dissolution.len();
        let slope = w.dissolution.iter().map(|f| f.slope()).sum::<f64>() / n as f64;
        let law = w.growth.map_or(String::new(), |g| {
            format!(", -2 pi D = {:.3e} from the growth fit", -2.0 * PI * g.d)
        });
        let text = if n == 0 {
            format!(
                "{}: no dissolving cluster with 3 points to fit ({} with fewer)",
                window_name(k, w),
                w.dissolution_too_short
            )
        } else {
            format!(
                "{}: {} fitted, mean dA/dt = {slope:.3e} m^2/s{law}",
                window_name(k, w),
                crate::output::counted(n as u64, "cluster"),
            )
        };
        entries.push(Entry::new(Mark::Line(colour(k)), text));
    }
    entries.push(Entry::new(
        Mark::Note,
        format!("dots: A = pi R^2 over each dissolving cluster's last snapshots with R <= {below} <R>; lines: straight-line fits"),
    ));
    let area = legend_below(root, &entries, 1, FONT)?;
    let fits = || r.windows.iter().flat_map(|w| w.dissolution.iter());
    let t = span(fits().flat_map(|f| f.points.iter().map(|p| p.0)));
    let a = span(
        fits()
            .flat_map(|f| f.points.iter().map(|p| p.1))
            .chain([0.0]),
    );
    let mut c = chart(
        &area,
        "area of dissolving clusters",
        t,
        a,
        ("t (s)", "A = pi R^2 (m^2)"),
    )?;
    for (k, w) in r.windows.iter().enumerate() {
        for f in &w.dissolution {
            let style = colour(k).filled();
            c.draw_series(f.points.iter().map(|&p| Circle::new(p, 3, style)))?;
            let ends = [f.points[0].0, f.points[f.points.len() - 1].0];
            c.draw_series(LineSeries::new(
                ends.map(|t| (t, f.line.value(t))),
                colour(k).stroke_width(1),
            ))?;
        }
    }
    Ok(())
}

/// Which picture a [`RipeningPicture`] draws.
#[derive(Clone, Copy)]
enum Kind {
    Growth,
    Distribution,
    Mass,
    Dissolution,
}

/// One of the pictures of a [`Ripening`].
struct RipeningPicture<'a> {
    kind: Kind,
    ripening: &'a Ripening,
    below: f64,
}

impl Drawing for RipeningPicture<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &Area<DB>) -> DrawResult<DB> {
        match self.kind {
            Kind::Growth => draw_growth(root, self.ripening),
            Kind::Distribution => draw_distribution(root, self.ripening),
            Kind::Mass => draw_mass(root, self.ripening),
            Kind::Dissolution => draw_dissolution(root, self.ripening, self.below),
        }
    }
}

/// Writes the pictures of [`PICTURES`] into the folder `out`, each as
/// `.png` and `.svg`; `below` is the dissolution cut (`R <= below <R>`)
/// named in its legend.
pub fn write_ripening_plots(out: &Path, r: &Ripening, below: f64) -> Result<()> {
    let rows = r.windows.len().max(1).div_ceil(4) as u32;
    let kinds = [
        (Kind::Growth, (1500, 780)),
        (Kind::Distribution, (1600, 520 * rows)),
        (Kind::Mass, (1600, 600)),
        (Kind::Dissolution, (1100, 760)),
    ];
    for (name, (kind, size)) in PICTURES.iter().zip(kinds) {
        let picture = RipeningPicture {
            kind,
            ripening: r,
            below,
        };
        for ext in ["png", "svg"] {
            write_drawing(&out.join(format!("{name}.{ext}")), size, &picture)?;
        }
    }
    Ok(())
}
