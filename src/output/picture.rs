//! Top-view pictures of a state, like the letter's Fig. 5, as PNG or SVG.
//!
//! Owns the picture layout and the embedded font. Resting grains are filled
//! discs, fliers open circles, both at true scale in the box (a grain
//! across a periodic edge shows on both sides); with
//! [`PictureOptions::clusters`] each cluster of at least the smallest size
//! has its own colour and other resting grains are black, so the counted
//! clusters can be checked by eye. The box outline, a scale bar and a
//! caption with the time, the field and the grain counts sit below.
//! Text is rendered with DejaVu Sans, embedded in the binary
//! (`assets/DejaVuSans.ttf`, licence beside it), so no system font is
//! needed.

use crate::analysis::clusters::state_clusters;
use crate::error::{Error, Result};
use crate::output::state::State;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

/// DejaVu Sans, registered with plotters as `sans-serif`.
static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Registers the embedded font (once) as plotters' `sans-serif`, which
/// every text of this crate's pictures and plots uses.
pub fn register_embedded_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(Error::Output(
            "the embedded font could not be loaded".into(),
        ))
    }
}

/// Image format, from a file name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageFormat {
    /// Portable Network Graphics (raster).
    Png,
    /// Scalable Vector Graphics.
    Svg,
}

impl ImageFormat {
    /// The format named by the extension of `path` (`.png` or `.svg`, any
    /// case).
    pub fn from_path(path: &Path) -> Result<ImageFormat> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("png") => Ok(ImageFormat::Png),
            Some("svg") => Ok(ImageFormat::Svg),
            _ => Err(Error::Output(format!(
                "{}: unknown picture format (use a .png or .svg file name)",
                path.display()
            ))),
        }
    }
}

/// How a top view is drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct PictureOptions {
    /// Width of the box in pixels (the image adds margins and a caption).
    pub width: u32,
    /// The field amplitude `E0`, V/m: the caption shows it as `E0`; when
    /// `None` it shows the state's instantaneous field `E(t)`.
    pub amplitude: Option<f64>,
    /// The lift-off field `E1`, V/m: when given, the caption gives the
    /// field in units of `E1`, else in V/m.
    pub e1: Option<f64>,
    /// A first line of the caption (e.g. the scene name).
    pub title: Option<String>,
    /// Colour the clusters found at this reach and of at least this many
    /// grains, one colour each (`None`: every resting grain black).
    pub clusters: Option<ClusterColours>,
}

/// Which clusters a top view colours.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClusterColours {
    /// Neighbour reach of the clusters, a fraction of the contact distance.
    pub reach: f64,
    /// Smallest cluster coloured, grains.
    pub min_cluster: usize,
}

impl Default for PictureOptions {
    fn default() -> Self {
        PictureOptions {
            width: 1600,
            amplitude: None,
            e1: None,
            title: None,
            clusters: None,
        }
    }
}

/// Twelve colours far from black and from each other.
const PALETTE: [RGBColor; 12] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(0, 60, 140),
    RGBColor(0, 128, 110),
    RGBColor(230, 171, 2),
];

/// For each grain of `state`, the palette colour of its cluster, or
/// `None` (fliers, resting grains outside the coloured clusters); and the
/// number of coloured clusters. Clusters are coloured largest first, the
/// `k`-th with the palette's `k`-th colour (cyclically) or the next one
/// that no nearby cluster (closer than their radii and a margin of half of
/// them plus four grain radii, periodic images included) has taken, so
/// neighbours never look alike.
fn cluster_index(state: &State, colours: Option<ClusterColours>) -> (Vec<Option<RGBColor>>, usize) {
    let mut index = vec![None; state.grains.len()];
    let Some(c) = colours else {
        return (index, 0);
    };
    let clusters: Vec<_> = state_clusters(state, c.reach)
        .into_iter()
        .filter(|k| k.size() >= c.min_cluster)
        .collect();
    let [lx, ly, _] = state.cell;
    let wrap = |d: f64, l: f64| d - l * (d / l).round();
    let mut taken: Vec<usize> = Vec::with_capacity(clusters.len());
    for (k, cluster) in clusters.iter().enumerate() {
        let a = state.grains[cluster.members[0]].radius;
        let near = |j: usize| {
            let o = &clusters[j];
            let dx = wrap(cluster.centre[0] - o.centre[0], lx);
            let dy = wrap(cluster.centre[1] - o.centre[1], ly);
            let reach = 1.5 * (cluster.radius + o.radius) + 4.0 * a;
            dx * dx + dy * dy < reach * reach
        };
        let used: Vec<usize> = (0..k).filter(|&j| near(j)).map(|j| taken[j]).collect();
        // The palette in turn, skipping the colours of near clusters.
        let colour = (0..PALETTE.len())
            .map(|p| (k + p) % PALETTE.len())
            .find(|p| !used.contains(p))
            .unwrap_or(k % PALETTE.len());
        taken.push(colour);
        for &m in &cluster.members {
            index[m] = Some(PALETTE[colour]);
        }
    }
    (index, clusters.len())
}

/// Margin around the box, px.
const MARGIN: u32 = 24;
/// Font size of the caption, px, for a box `width` px wide.
fn font_size(width: u32) -> u32 {
    (width / 64).clamp(14, 40)
}

/// Height of one caption line, px.
fn line_height(width: u32) -> u32 {
    font_size(width) * 3 / 2
}

/// The caption's field text, e.g. `E0 = 1.100 E1` or `E = 2.262e5 V/m`.
fn field_text(state: &State, options: &PictureOptions) -> String {
    let (name, value) = match options.amplitude {
        Some(e0) => ("E0", e0),
        None => ("E", state.field),
    };
    match options.e1 {
        Some(e1) if e1 > 0.0 => format!("{name} = {:.3} E1", value / e1),
        _ if value == 0.0 => format!("{name} = 0 V/m"),
        _ => format!("{name} = {value:.4e} V/m"),
    }
}

/// A round length (1, 2 or 5 times a power of ten) near a quarter of `l`,
/// and its label.
fn scale_bar(l: f64) -> (f64, String) {
    let target = l / 4.0;
    let p = 10f64.powf(target.log10().floor());
    let len = [5.0, 2.0, 1.0]
        .into_iter()
        .map(|k| k * p)
        .find(|&x| x <= target)
        .unwrap_or(p);
    let label = if len >= 1e-3 {
        format!("{} mm", len * 1e3)
    } else {
        format!("{} \u{b5}m", (len * 1e6).round())
    };
    (len, label)
}

/// Draws the top view on `root`, whose size is the one [`picture_size`]
/// gives.
fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    state: &State,
    options: &PictureOptions,
) -> DrawResult<DB> {
    let [lx, ly, _] = state.cell;
    let (w, h) = root.dim_in_pixel();
    let bw = options.width.max(1) as f64;
    let s = bw / lx;
    let bh = (ly * s).round();
    let line = line_height(options.width.max(1)) as i32;
    root.fill(&WHITE)?;
    let (clusters, _) = cluster_index(state, options.clusters);
    draw_grains(root, state, &clusters, s, bh)?;
    // Mask what lies outside the box, then the outline.
    let (x0, y0) = (MARGIN as i32, MARGIN as i32);
    let (x1, y1) = (x0 + bw as i32, y0 + bh as i32);
    draw_box(root, (w, h), [(x0, y0), (x1, y1)])?;
    // Scale bar at the right below the box.
    let size = font_size(options.width.max(1));
    let font = ("sans-serif", size).into_font().color(&BLACK);
    draw_scale_bar(root, lx, s, (x1, y1 + line / 2 + 4), (&font, size))?;
    // Caption.
    for (k, text) in caption_lines(state, options).into_iter().enumerate() {
        let y = y1 + 8 + (k as i32) * line;
        root.draw(&Text::new(text, (x0, y), font.clone()))?;
    }
    Ok(())
}

/// What the drawing functions of a picture return.
type DrawResult<DB> =
    std::result::Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// The grains at `s` pixels per metre in a box `bh` pixels high, with
/// their images across the periodic edges: fliers first (open), then
/// resting grains (filled, in their cluster's colour), so that the
/// clusters stay visible.
fn draw_grains<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    state: &State,
    clusters: &[Option<RGBColor>],
    s: f64,
    bh: f64,
) -> DrawResult<DB> {
    let [lx, ly, _] = state.cell;
    let m = MARGIN as f64;
    // Grains, with images across the periodic edges.
    let px = |x: f64| (m + x * s).round() as i32;
    let py = |y: f64| (m + bh - y * s).round() as i32;
    let draw_grain = |x: f64, y: f64, a: f64, fill: Option<RGBColor>| {
        let r = (a * s).round().max(1.0) as i32;
        let xs = [x - lx, x, x + lx];
        let ys = [y - ly, y, y + ly];
        for &xi in &xs {
            if xi + a < 0.0 || xi - a > lx {
                continue;
            }
            for &yi in &ys {
                if yi + a < 0.0 || yi - a > ly {
                    continue;
                }
                let c = (px(xi), py(yi));
                if let Some(colour) = fill {
                    root.draw(&Circle::new(c, r, colour.filled()))?;
                } else {
                    root.draw(&Circle::new(c, r, BLACK.stroke_width(1)))?;
                }
            }
        }
        Ok(())
    };
    for g in state.grains.iter().filter(|g| !g.resting) {
        draw_grain(g.position.x, g.position.y, g.radius, None)?;
    }
    for (g, cluster) in state.grains.iter().zip(clusters).filter(|(g, _)| g.resting) {
        let colour = cluster.unwrap_or(BLACK);
        draw_grain(g.position.x, g.position.y, g.radius, Some(colour))?;
    }
    Ok(())
}

/// White over what lies outside the box `[(x0, y0), (x1, y1)]` in a
/// picture of `(w, h)` pixels, then the box's outline.
fn draw_box<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    (w, h): (u32, u32),
    [(x0, y0), (x1, y1)]: [(i32, i32); 2],
) -> DrawResult<DB> {
    let (wi, hi) = (w as i32, h as i32);
    for rect in [
        [(0, 0), (wi, y0)],
        [(0, y1), (wi, hi)],
        [(0, 0), (x0, hi)],
        [(x1, 0), (wi, hi)],
    ] {
        root.draw(&Rectangle::new(rect, WHITE.filled()))?;
    }
    root.draw(&Rectangle::new([(x0, y0), (x1, y1)], BLACK.stroke_width(2)))?;
    Ok(())
}

/// A scale bar of a round length near a quarter of the box width `lx`
/// (at `s` pixels per metre), ending at `(x1, bar_y)`, labelled on its left
/// in `font` of `size` pixels.
fn draw_scale_bar<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    lx: f64,
    s: f64,
    (x1, bar_y): (i32, i32),
    (font, size): (&TextStyle, u32),
) -> DrawResult<DB> {
    let (len, label) = scale_bar(lx);
    let bar_x1 = x1;
    let bar_x0 = x1 - (len * s).round() as i32;
    root.draw(&PathElement::new(
        vec![(bar_x0, bar_y), (bar_x1, bar_y)],
        BLACK.stroke_width(4),
    ))?;
    let label_width = root.estimate_text_size(&label, font)?.0 as i32;
    root.draw(&Text::new(
        label.clone(),
        (bar_x0 - label_width - 10, bar_y - size as i32 / 2),
        font.clone(),
    ))?;
    Ok(())
}

/// The caption: the title if any, the time and field, and the counts of
/// resting and flying grains.
fn caption_lines(state: &State, options: &PictureOptions) -> Vec<String> {
    let resting = state.resting_count();
    let mut lines = Vec::new();
    if let Some(title) = &options.title {
        lines.push(title.clone());
    }
    lines.push(format!(
        "t = {:.3} s    {}",
        state.time,
        field_text(state, options)
    ));
    let flying = state.grains.len() - resting;
    match options.clusters {
        None => lines.push(format!(
            "{resting} resting (filled), {flying} flying (open)"
        )),
        Some(c) => {
            let (index, count) = cluster_index(state, Some(c));
            let clustered = index.iter().filter(|k| k.is_some()).count();
            lines.push(format!(
                "{} of >= {} (one colour each, reach {:.2}): {clustered} grains; {} other resting (black); {flying} flying (open)",
                super::counted(count as u64, "cluster"),
                super::counted(c.min_cluster as u64, "grain"),
                c.reach,
                resting - clustered
            ));
        }
    }
    lines
}

/// Pixel size of the picture of `state` drawn with `options`.
pub fn picture_size(state: &State, options: &PictureOptions) -> (u32, u32) {
    let [lx, ly, _] = state.cell;
    let bw = options.width.max(1);
    let bh = (ly * bw as f64 / lx).round() as u32;
    let lines = 2 + u32::from(options.title.is_some());
    (bw + 2 * MARGIN, bh + 2 * MARGIN + lines * line_height(bw))
}

/// Writes the top view of `state` to `path`, as PNG or SVG by its
/// extension (`.png`, `.svg`).
pub fn write_top_view(state: &State, path: &Path, options: &PictureOptions) -> Result<()> {
    let [lx, ly, _] = state.cell;
    if !(lx > 0.0 && ly > 0.0 && lx.is_finite() && ly.is_finite()) {
        return Err(Error::Output(format!(
            "{}: the box must have a positive size",
            path.display()
        )));
    }
    struct TopView<'a>(&'a State, &'a PictureOptions);
    impl Drawing for TopView<'_> {
        fn draw<DB: DrawingBackend>(
            &self,
            root: &DrawingArea<DB, Shift>,
        ) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
            draw(root, self.0, self.1)
        }
    }
    write_drawing(path, picture_size(state, options), &TopView(state, options))
}

/// The error of a picture that could not be written to `path`: the
/// operating system's reason when `path` cannot be opened for writing
/// (the drawing library reports it only as its own debug text), else the
/// library's message `e`.
fn written_or(path: &Path, e: String) -> Error {
    match std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(false)
        .open(path)
    {
        Err(source) => Error::Io {
            path: path.to_path_buf(),
            source,
        },
        Ok(_) => Error::Output(format!("{}: {e}", path.display())),
    }
}

/// Something drawn on a plotters area of any backend (PNG or SVG).
pub trait Drawing {
    /// Draws on `root`.
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>>;
}

/// Writes `drawing` at `size` pixels to `path`, as PNG or SVG by its
/// extension, with the embedded font; errors name the file.
pub fn write_drawing(path: &Path, size: (u32, u32), drawing: &impl Drawing) -> Result<()> {
    let format = ImageFormat::from_path(path)?;
    register_embedded_font()?;
    let fail = |e: String| written_or(path, e);
    match format {
        ImageFormat::Png => {
            let root = BitMapBackend::new(path, size).into_drawing_area();
            drawing.draw(&root).map_err(|e| fail(e.to_string()))?;
            root.present().map_err(|e| fail(e.to_string()))
        }
        ImageFormat::Svg => {
            let root = SVGBackend::new(path, size).into_drawing_area();
            drawing.draw(&root).map_err(|e| fail(e.to_string()))?;
            root.present().map_err(|e| fail(e.to_string()))
        }
    }
}
