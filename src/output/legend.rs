//! Legends drawn beside a chart, never over it: a strip of entries (a mark
//! and its text) laid out in rows and columns on an area of their own, so
//! that no legend covers data whatever the data do.
//!
//! Owns the legend layout of the plots of [`crate::output`]; the plots
//! split their drawing area and hand the strip to [`draw_legend_strip`].

use plotters::coord::Shift;
use plotters::prelude::*;

/// The mark of a legend entry, drawn as the series draws it.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Mark {
    /// A circle of radius `r` px, filled or open.
    Dot {
        /// Its colour.
        color: RGBColor,
        /// Filled (else open).
        filled: bool,
        /// Radius, px.
        r: i32,
    },
    /// A solid line.
    Line(RGBColor),
    /// A dashed line.
    Dashed(RGBColor),
    /// A filled triangle, or an open one.
    Triangle {
        /// Its colour.
        color: RGBColor,
        /// Filled (else open).
        filled: bool,
    },
    /// A cross.
    Cross(RGBColor),
    /// A filled swatch (a region's colour).
    Swatch(RGBColor),
    /// No mark: a line of explanation.
    Note,
}

/// One entry: its mark and text.
#[derive(Debug, Clone)]
pub(crate) struct Entry {
    /// The mark.
    pub mark: Mark,
    /// The text.
    pub text: String,
}

impl Entry {
    /// An entry of `mark` and `text`.
    pub fn new(mark: Mark, text: impl Into<String>) -> Entry {
        Entry {
            mark,
            text: text.into(),
        }
    }
}

/// Height of one legend row for `font` px text.
pub(crate) fn row_height(font: u32) -> u32 {
    font * 9 / 5
}

/// The height a strip of `entries` in `columns` columns needs, px.
pub(crate) fn strip_height(entries: usize, columns: usize, font: u32) -> u32 {
    let rows = entries.div_ceil(columns.max(1)) as u32;
    rows * row_height(font) + font + 8
}

/// Splits `area` into a chart above and a strip of `entries` below it
/// (`columns` to a row, `font` px text), draws the strip and returns the
/// chart's area: legends never cover data.
pub(crate) fn legend_below<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    columns: usize,
    font: u32,
) -> Result<DrawingArea<DB, Shift>, DrawingAreaErrorKind<DB::ErrorType>> {
    let (_, h) = area.dim_in_pixel();
    let strip = strip_height(entries.len(), columns, font);
    let (chart, legend) = area.split_vertically(h.saturating_sub(strip));
    draw_legend_strip(&legend, entries, columns, font)?;
    Ok(chart)
}

/// Draws `entries` on `area`, `columns` to a row, in `font` px text.
pub(crate) fn draw_legend_strip<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    columns: usize,
    font: u32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (w, _) = area.dim_in_pixel();
    let columns = columns.max(1);
    let column_width = (w as i32 - 20) / columns as i32;
    let line = row_height(font) as i32;
    let style = ("sans-serif", font).into_font().color(&BLACK);
    for (k, e) in entries.iter().enumerate() {
        let x = 10 + (k % columns) as i32 * column_width;
        let y = 4 + (k / columns) as i32 * line + line / 2;
        let text_x = match e.mark {
            Mark::Note => x,
            _ => x + 30,
        };
        draw_mark(area, e.mark, (x + 12, y))?;
        area.draw(&Text::new(
            e.text.clone(),
            (text_x, y - font as i32 / 2),
            style.clone(),
        ))?;
    }
    Ok(())
}

/// Draws `mark` centred at `(x, y)`.
fn draw_mark<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    mark: Mark,
    (x, y): (i32, i32),
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let style = |c: RGBColor, filled: bool| {
        if filled {
            c.filled()
        } else {
            c.stroke_width(2)
        }
    };
    match mark {
        Mark::Dot { color, filled, r } => area.draw(&Circle::new((x, y), r, style(color, filled))),
        Mark::Line(c) => area.draw(&PathElement::new(
            vec![(x - 12, y), (x + 12, y)],
            c.stroke_width(2),
        )),
        Mark::Dashed(c) => {
            area.draw(&PathElement::new(
                vec![(x - 12, y), (x - 3, y)],
                c.stroke_width(2),
            ))?;
            area.draw(&PathElement::new(
                vec![(x + 3, y), (x + 12, y)],
                c.stroke_width(2),
            ))
        }
        Mark::Triangle { color, filled } => {
            area.draw(&TriangleMarker::new((x, y), 7, style(color, filled)))
        }
        Mark::Cross(c) => area.draw(&Cross::new((x, y), 6, c.stroke_width(2))),
        Mark::Swatch(c) => area.draw(&Rectangle::new(
            [(x - 12, y - 7), (x + 12, y + 7)],
            c.filled(),
        )),
        Mark::Note => Ok(()),
    }
}
