//! A legend drawn beside the data, never over it: its entries in rows
//! across a strip of the figure.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{FigureError, err};

/// The mark of a legend entry.
#[derive(Debug, Clone, Copy)]
pub(super) enum Mark {
    /// A filled dot (users).
    Dot(RGBAColor),
    /// A line (a path).
    Line(RGBColor),
    /// An arrowhead (direction of flight).
    Arrow(RGBColor),
    /// An open square (a start).
    Square,
    /// A cross (an end).
    Cross,
    /// A filled triangle (the GBS).
    Triangle,
    /// A filled swatch (a colour of a scale).
    Swatch(RGBColor),
}

/// One entry: its mark and its words.
#[derive(Debug, Clone)]
pub(super) struct Entry {
    pub mark: Mark,
    pub label: String,
}

impl Entry {
    pub fn new(mark: Mark, label: impl Into<String>) -> Self {
        Self { mark, label: label.into() }
    }
}

const MARK_PX: i32 = 26;
const GAP_PX: i32 = 18;

/// The width a label takes, px: DejaVu's mean advance (0.62 em) per
/// character, so that a strip's height is known before it is drawn.
fn text_px(label: &str, font_px: u32) -> i32 {
    (0.62 * font_px as f64 * label.chars().count() as f64).ceil() as i32
}

/// The entries' rows across `width` px (their x offsets).
fn layout(entries: &[Entry], font_px: u32, width: i32) -> Vec<Vec<(usize, i32)>> {
    let mut rows: Vec<Vec<(usize, i32)>> = vec![Vec::new()];
    let mut x = GAP_PX;
    for (i, e) in entries.iter().enumerate() {
        let w = MARK_PX + 6 + text_px(&e.label, font_px) + GAP_PX;
        if x + w > width && !rows.last().is_some_and(Vec::is_empty) {
            rows.push(Vec::new());
            x = GAP_PX;
        }
        rows.last_mut().expect("a row").push((i, x));
        x += w;
    }
    rows
}

/// The height a strip of `entries` takes across `width` px.
pub(super) fn height(entries: &[Entry], font_px: u32, width: u32) -> u32 {
    layout(entries, font_px, width as i32).len() as u32 * (font_px + 10) + 12
}

/// Draws `entries` in rows across `area`.
pub(super) fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    family: &str,
    font_px: u32,
) -> Result<(), FigureError> {
    let font: TextStyle = (family, font_px).into_font().into();
    let width = area.dim_in_pixel().0 as i32;
    let line = font_px as i32 + 10;
    for (r, row) in layout(entries, font_px, width).iter().enumerate() {
        let y = 6 + r as i32 * line + line / 2;
        for &(i, x) in row {
            let e = &entries[i];
            let cx = x + MARK_PX / 2;
            match e.mark {
                Mark::Dot(c) => area.draw(&Circle::new((cx, y), 5, c.filled())).map_err(err)?,
                Mark::Line(c) => {
                    area.draw(&PathElement::new([(x, y), (x + MARK_PX, y)], c.stroke_width(3))).map_err(err)?
                }
                Mark::Arrow(c) => {
                    area.draw(&PathElement::new([(x, y), (x + MARK_PX, y)], c.stroke_width(2))).map_err(err)?;
                    let tip = [(x + MARK_PX, y), (x + MARK_PX - 9, y - 6), (x + MARK_PX - 9, y + 6)];
                    area.draw(&Polygon::new(tip.to_vec(), c.filled())).map_err(err)?;
                }
                Mark::Square => area
                    .draw(&Rectangle::new([(cx - 6, y - 6), (cx + 6, y + 6)], BLACK.stroke_width(2)))
                    .map_err(err)?,
                Mark::Cross => area.draw(&Cross::new((cx, y), 6, BLACK.stroke_width(2))).map_err(err)?,
                Mark::Triangle => area.draw(&TriangleMarker::new((cx, y), 7, BLACK.filled())).map_err(err)?,
                Mark::Swatch(c) => {
                    area.draw(&Rectangle::new([(x + 3, y - 7), (x + MARK_PX - 3, y + 7)], c.filled())).map_err(err)?;
                    area.draw(&Rectangle::new([(x + 3, y - 7), (x + MARK_PX - 3, y + 7)], RGBColor(120, 120, 120)))
                        .map_err(err)?;
                }
            }
            area.draw(&Text::new(e.label.clone(), (x + MARK_PX + 6, y - font_px as i32 / 2), font.clone()))
                .map_err(err)?;
        }
    }
    Ok(())
}
