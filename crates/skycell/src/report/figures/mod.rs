//! The paper's figures, drawn with fonts embedded in the library (DejaVu
//! Sans and DejaVu Serif, see `assets/DejaVuSans-LICENSE.txt`, which covers
//! both): no system font is needed, so labelled SVG and PNG figures come
//! out on any machine. Each figure is drawn in a [`Style`]: for a screen,
//! or for a paper (no title, serif, a column's width).
//!
//! - [`trajectory_map`]: Fig. 1, the area and grid, users coloured by their
//!   ABS, the GBS, each ABS's path with start and end marked and an arrow
//!   every tenth of the flight (over the buildings, with a building map,
//!   and their heights' scale), the legend below the maps.
//! - [`comparison`]: every method's average sum-rate (bars with their 95%
//!   CI, the certified bound dashed) beside its gap to the reference.
//! - [`coverage`]: a building map's line of sight to one ABS.
//! - [`convergence`]: Fig. 2, the average sum-rate per episode, raw and
//!   smoothed, with reference lines.
//! - [`band`]: mean and 95% band over seeds.
//! - [`bars`]: a bar chart with confidence intervals.

use std::sync::Once;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::{CoordTranslate, Shift};
use plotters::prelude::*;
use plotters::style::FontStyle;

use super::tally::ConvergenceTrace;
use crate::scenario::Scenario;

mod animation;
mod comparison;
mod legend;
mod style;

pub use animation::gif;
pub use comparison::{Bar, comparison};
use legend::{Entry, Mark};
pub use style::{PAPER_DPI, Style};

/// DejaVu Sans, the screen style's font ("sans-serif").
pub static SANS_TTF: &[u8] = include_bytes!("../../../assets/DejaVuSans.ttf");
/// DejaVu Serif, the paper style's font ("serif").
pub static SERIF_TTF: &[u8] = include_bytes!("../../../assets/DejaVuSerif.ttf");
static REGISTER: Once = Once::new();

/// Registers the embedded fonts under every family name the figures use.
pub fn register_fonts() {
    REGISTER.call_once(|| {
        for (family, font) in [("sans-serif", SANS_TTF), ("DejaVu Sans", SANS_TTF), ("serif", SERIF_TTF)] {
            for style in [FontStyle::Normal, FontStyle::Bold] {
                // The fonts are valid (a test draws with each).
                let _ = plotters::style::register_font(family, style, font);
            }
        }
    });
}

/// A figure in both formats.
#[derive(Debug, Clone)]
pub struct Figure {
    /// SVG document.
    pub svg: String,
    /// PNG file bytes.
    pub png: Vec<u8>,
    /// The style it was drawn in (a paper's figure also goes to PDF).
    pub style: Style,
}

/// Something that can draw itself on any plotters backend.
trait Draw {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError>;
}

/// Draws `what` into an RGB buffer (row-major, 3 bytes a pixel).
fn render_rgb(size: (u32, u32), what: &impl Draw) -> Result<Vec<u8>, FigureError> {
    register_fonts();
    let mut rgb = vec![0u8; (size.0 * size.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        what.draw(&root)?;
        root.present().map_err(err)?;
    }
    Ok(rgb)
}

fn render(size: (u32, u32), what: &impl Draw) -> Result<Figure, FigureError> {
    register_fonts();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        what.draw(&root)?;
        root.present().map_err(err)?;
    }
    let rgb = render_rgb(size, what)?;
    let mut png_bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut png_bytes, size.0, size.1);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().map_err(|e| FigureError::Encode(e.to_string()))?;
        w.write_image_data(&rgb).map_err(|e| FigureError::Encode(e.to_string()))?;
    }
    Ok(Figure { svg, png: png_bytes, style: Style::Screen })
}

fn err<E: std::fmt::Debug>(e: E) -> FigureError {
    FigureError::Draw(format!("{e:?}"))
}

/// Why a figure could not be made.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FigureError {
    /// The plotting backend failed (its message).
    #[error("drawing: {0}")]
    Draw(String),
    /// The image could not be encoded.
    #[error("encoding: {0}")]
    Encode(String),
    /// The figure does not apply to the scenario (what it needs).
    #[error("{0}")]
    NotApplicable(&'static str),
}

/// The legend box, the same on every chart.
fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
    st: Style,
) -> Result<(), FigureError> {
    chart
        .configure_series_labels()
        .position(position)
        .label_font((st.family(), 14))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .draw()
        .map_err(err)
}

/// A line chart with the common frame: caption (in the screen style),
/// margins, labelled axes, light mesh.
#[allow(clippy::too_many_arguments)]
fn line_chart<'a, DB: DrawingBackend>(
    root: &'a DrawingArea<DB, Shift>,
    title: &str,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    x_desc: &str,
    y_desc: &str,
    x_fmt: &dyn Fn(&f64) -> String,
    st: Style,
) -> Result<ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>, FigureError> {
    let mut b = ChartBuilder::on(root);
    if !title.is_empty() {
        b.caption(title, (st.family(), 22));
    }
    let mut chart = b
        .margin(12)
        .margin_right(40)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x, y)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_label_formatter(x_fmt)
        .label_style((st.family(), 15))
        .axis_desc_style((st.family(), 17))
        .light_line_style(RGBColor(240, 240, 240))
        .draw()
        .map_err(err)?;
    Ok(chart)
}

/// Dashed horizontal reference lines across `x`, labelled with their
/// values, coloured from `colour(first_colour)` on.
fn draw_references<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    refs: &[Reference],
    x: std::ops::Range<f64>,
    first_colour: usize,
) -> Result<(), FigureError> {
    for (i, r) in refs.iter().enumerate() {
        let c = colour(first_colour + i);
        chart
            .draw_series(DashedLineSeries::new([(x.start, r.value), (x.end, r.value)], 8, 5, c.stroke_width(2)))
            .map_err(err)?
            .label(format!("{} ({:.2})", r.label, r.value))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    Ok(())
}

/// The colour of ABS j (or series j): [`crate::report::raster::colour`].
pub fn colour(j: usize) -> RGBColor {
    let [r, g, b] = crate::report::raster::colour(j);
    RGBColor(r, g, b)
}

/// One panel of a trajectory map: a title and each ABS's path in metres.
#[derive(Debug, Clone)]
pub struct PathSet {
    /// Panel title.
    pub title: String,
    /// Per ABS, the cell centres visited, metres.
    pub paths: Vec<Vec<[f64; 2]>>,
}

struct Map<'a> {
    sc: &'a Scenario,
    panels: &'a [PathSet],
    st: Style,
}

/// Font size of a legend strip, px.
const LEGEND_PX: u32 = 15;

impl Draw for Map<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        root.fill(&WHITE).map_err(err)?;
        let entries = map_legend(self.sc, self.panels);
        let (w, h) = root.dim_in_pixel();
        let strip = legend::height(&entries, LEGEND_PX, w);
        let (maps, below) = root.split_vertically(h.saturating_sub(strip));
        let n = self.panels.len().max(1);
        let cols = self.st.map_panel(n).1;
        let areas = maps.split_evenly((n.div_ceil(cols), cols));
        for (panel, area) in self.panels.iter().zip(areas.iter()) {
            // A paper's figure keeps the panels' names, not its own title.
            let title = if n > 1 { panel.title.as_str() } else { self.st.title(&panel.title) };
            let panel = PathSet { title: title.to_string(), paths: panel.paths.clone() };
            draw_map(self.sc, &panel, area, &[], None, self.st)?;
        }
        legend::draw(&below, &entries, self.st.family(), LEGEND_PX)
    }
}

/// Steps between two arrows of a path: a tenth of the flight window.
fn arrow_every(sc: &Scenario) -> usize {
    sc.steps.div_ceil(10).max(1)
}

/// The legend of a map: users, GBS, paths, marks, arrows and, with a
/// building map, the buildings' height scale.
fn map_legend(sc: &Scenario, panels: &[PathSet]) -> Vec<Entry> {
    let mut e = Vec::new();
    let moving = if sc.motion.moves() { " at t = 0" } else { "" };
    for j in 0..sc.num_abs {
        e.push(Entry::new(Mark::Dot(colour(j).mix(0.55)), format!("users of ABS {j}{moving}")));
    }
    if sc.gbs.is_some() {
        e.push(Entry::new(Mark::Triangle, "GBS"));
    }
    for j in 0..sc.num_abs.min(panels.iter().map(|p| p.paths.len()).max().unwrap_or(0)) {
        e.push(Entry::new(Mark::Line(colour(j)), format!("ABS {j} path")));
    }
    e.push(Entry::new(Mark::Square, "start"));
    e.push(Entry::new(Mark::Cross, "end"));
    let k = arrow_every(sc);
    e.push(Entry::new(
        Mark::Arrow(RGBColor(90, 90, 90)),
        format!("direction, every {k} steps ({:.0} s)", k as f64 * sc.step_s),
    ));
    if let Some(m) = sc.channel.map() {
        e.extend(building_scale(&m.map));
    }
    e
}

fn draw_map<DB: DrawingBackend>(
    sc: &Scenario,
    panel: &PathSet,
    area: &DrawingArea<DB, Shift>,
    now: &[[f64; 2]],
    users: Option<UsersAt<'_>>,
    st: Style,
) -> Result<(), FigureError> {
    // An animation frame (small) takes a smaller caption.
    let caption_px = if now.is_empty() { 22 } else { 16 };
    // (A still map of users who move shows them where they start; its
    // legend says so.)
    let mut chart = area_chart(area, sc, &panel.title, caption_px, st)?;
    let ticks = if area.dim_in_pixel().0 < 400 { 4 } else { 7 };
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style((st.family(), 15))
        .axis_desc_style((st.family(), 17))
        .x_labels(ticks)
        .y_labels(ticks)
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(err)?;
    if let Some(m) = sc.channel.map() {
        draw_buildings(&mut chart, &m.map, None)?;
    }
    draw_grid(&mut chart, sc)?;
    draw_users(&mut chart, sc, users)?;
    draw_paths(&mut chart, sc, panel, now.is_empty())?;
    // Where each ABS is now (an animation frame).
    for (j, p) in now.iter().enumerate() {
        let at = (p[0], p[1]);
        chart
            .draw_series([Circle::new(at, 9, colour(j).filled()), Circle::new(at, 9, BLACK.stroke_width(2))])
            .map_err(err)?;
    }
    Ok(())
}

/// The grid's cells (up to 60 x 60 of them).
fn draw_grid<'a, DB: DrawingBackend + 'a>(chart: &mut MapChart<'a, DB>, sc: &Scenario) -> Result<(), FigureError> {
    let (a, g) = (&sc.config.area, &sc.grid);
    let grid_style = RGBColor(232, 232, 232).stroke_width(1);
    if g.m <= 60 {
        for i in 0..=g.m {
            let x = a.x_min + i as f64 * g.dx;
            let y = a.y_min + i as f64 * g.dy;
            chart.draw_series(LineSeries::new([(x, a.y_min), (x, a.y_max)], grid_style)).map_err(err)?;
            chart.draw_series(LineSeries::new([(a.x_min, y), (a.x_max, y)], grid_style)).map_err(err)?;
        }
    }
    Ok(())
}

/// The map's chart: metres on both axes.
type MapChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A chart over the scenario's area in metres, with its caption (in the
/// screen style).
fn area_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    sc: &Scenario,
    caption: &str,
    caption_px: u32,
    st: Style,
) -> Result<MapChart<'a, DB>, FigureError> {
    let a = &sc.config.area;
    let mut b = ChartBuilder::on(area);
    if !caption.is_empty() {
        b.caption(caption, (st.family(), caption_px));
    }
    b.margin(10)
        .margin_right(30)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(a.x_min..a.x_max, a.y_min..a.y_max)
        .map_err(err)
}

/// Shades of building heights: shade s in 2..=6 holds the heights in
/// ((s - 2) / 5, (s - 1) / 5] of the tallest.
const SHADES: u8 = 5;

/// The grey of building shade `s` (2..=6), darker for taller.
fn building_grey(s: u8) -> RGBColor {
    let v = 215 - 28 * (s as i32 - 2);
    RGBColor(v as u8, v as u8, v as u8)
}

/// The tallest building of a map, m.
fn tallest(map: &crate::channel::HeightMap) -> f64 {
    map.heights_m.iter().copied().fold(0.0, f64::max).max(1e-9)
}

/// The legend of the buildings' heights: one swatch per shade.
fn building_scale(map: &crate::channel::HeightMap) -> Vec<Entry> {
    let top = tallest(map);
    (0..SHADES)
        .map(|i| {
            let (lo, hi) = (top * i as f64 / SHADES as f64, top * (i + 1) as f64 / SHADES as f64);
            let words = if i == 0 { format!("building up to {hi:.0} m") } else { format!("{lo:.0}-{hi:.0} m") };
            Entry::new(Mark::Swatch(building_grey(i + 2)), words)
        })
        .collect()
}

/// The buildings of a map, grey by height in five shades (up to the
/// tallest), each row's runs of one shade as one rectangle; with `los`,
/// each open block green where `los(block centre)` holds, red where not.
/// Drawn in blocks of k x k pixels, k the least that keeps either side at
/// most 200 blocks (a block takes its tallest pixel), so that a figure of
/// a large map stays small.
fn draw_buildings<'a, DB: DrawingBackend + 'a>(
    chart: &mut MapChart<'a, DB>,
    map: &crate::channel::HeightMap,
    los: Option<&dyn Fn([f64; 2]) -> bool>,
) -> Result<(), FigureError> {
    let k = map.rows.max(map.cols).div_ceil(200).max(1);
    let (rows, cols) = (map.rows.div_ceil(k), map.cols.div_ceil(k));
    let top = tallest(map);
    let block_height = |r: usize, c: usize| {
        let mut h = 0.0f64;
        for rr in r * k..((r + 1) * k).min(map.rows) {
            for cc in c * k..((c + 1) * k).min(map.cols) {
                h = h.max(map.heights_m[rr * map.cols + cc]);
            }
        }
        h
    };
    let side = k as f64 * map.pixel_m;
    let shade = |r: usize, c: usize| -> u8 {
        let h = block_height(r, c);
        if h > 0.0 {
            1 + ((h / top * SHADES as f64).ceil() as u8).clamp(1, SHADES)
        } else {
            let centre = [map.origin_m[0] + (c as f64 + 0.5) * side, map.origin_m[1] + (r as f64 + 0.5) * side];
            los.map_or(0, |f| u8::from(!f(centre)))
        }
    };
    let colour_of = |s: u8| match s {
        0 if los.is_some() => RGBColor(190, 235, 190),
        1 => RGBColor(245, 190, 190),
        s => building_grey(s),
    };
    let mut rects = Vec::new();
    for r in 0..rows {
        let mut c = 0;
        while c < cols {
            let s = shade(r, c);
            let start = c;
            while c < cols && shade(r, c) == s {
                c += 1;
            }
            if s > 0 || los.is_some() {
                let (x0, y0) = (map.origin_m[0] + start as f64 * side, map.origin_m[1] + r as f64 * side);
                rects.push(Rectangle::new(
                    [(x0, y0), (x0 + (c - start) as f64 * side, y0 + side)],
                    colour_of(s).filled(),
                ));
            }
        }
    }
    chart.draw_series(rects).map_err(err)?;
    Ok(())
}

/// The LoS coverage of an ABS at `at`, `height_m` over a map's scenario:
/// each open pixel green where it sees the ABS, red where a building
/// blocks it; buildings grey by height (their scale in the legend); the
/// users and the ABS marked.
pub fn coverage(sc: &Scenario, at: [f64; 2], height_m: f64) -> Result<Figure, FigureError> {
    let Some(m) = sc.channel.map() else {
        return Err(FigureError::NotApplicable("a coverage map needs [channel] model = \"map\""));
    };
    let strip = legend::height(&coverage_legend(&m.map), LEGEND_PX, 820);
    render((820, 820 + strip), &Coverage { sc, map: &m.map, at, height_m })
}

/// The legend of a coverage map: the ABS, what sees it, the heights.
fn coverage_legend(map: &crate::channel::HeightMap) -> Vec<Entry> {
    let mut entries = vec![
        Entry::new(Mark::Dot(colour(0).to_rgba()), "ABS"),
        Entry::new(Mark::Swatch(RGBColor(190, 235, 190)), "sees the ABS"),
        Entry::new(Mark::Swatch(RGBColor(245, 190, 190)), "blocked"),
    ];
    entries.extend(building_scale(map));
    entries
}

struct Coverage<'a> {
    sc: &'a Scenario,
    map: &'a crate::channel::HeightMap,
    at: [f64; 2],
    height_m: f64,
}

impl Draw for Coverage<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        root.fill(&WHITE).map_err(err)?;
        let st = Style::Screen;
        let entries = coverage_legend(self.map);
        let (w, h) = root.dim_in_pixel();
        let strip = legend::height(&entries, LEGEND_PX, w);
        let (top, below) = root.split_vertically(h.saturating_sub(strip));
        let caption =
            format!("line of sight to an ABS at ({:.0}, {:.0}) m, {:.0} m up", self.at[0], self.at[1], self.height_m);
        let caption = st.title(&caption);
        let mut chart = area_chart(&top, self.sc, caption, 20, st)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .label_style((st.family(), 15))
            .draw()
            .map_err(err)?;
        let (at, h) = (self.at, self.height_m);
        let sees = move |p: [f64; 2]| self.map.sees(at, h, p);
        draw_buildings(&mut chart, self.map, Some(&sees))?;
        draw_users(&mut chart, self.sc, None)?;
        let p = (at[0], at[1]);
        chart
            .draw_series([Circle::new(p, 9, colour(0).filled()), Circle::new(p, 9, BLACK.stroke_width(2))])
            .map_err(err)?;
        legend::draw(&below, &entries, st.family(), LEGEND_PX)
    }
}

/// The users, coloured by their ABS, and the GBS.
fn draw_users<'a, DB: DrawingBackend + 'a>(
    chart: &mut MapChart<'a, DB>,
    sc: &Scenario,
    users: Option<UsersAt<'_>>,
) -> Result<(), FigureError> {
    let pos = users.map_or(&sc.users[..], |u| u.pos);
    let owner = users.and_then(|u| u.owner);
    // Users, coloured by their ABS.
    for j in 0..sc.num_abs {
        let c = colour(j);
        let pts: Vec<(f64, f64)> = match owner {
            Some(o) => (0..pos.len()).filter(|&k| o[k] == j).map(|k| (pos[k][0], pos[k][1])).collect(),
            None => sc.users_of[j].iter().map(|&k| (pos[k][0], pos[k][1])).collect(),
        };
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 5, c.mix(0.55).filled()))).map_err(err)?;
    }
    if let Some(gbs) = &sc.gbs {
        let p = (gbs.position[0], gbs.position[1]);
        chart.draw_series(std::iter::once(TriangleMarker::new(p, 10, BLACK.filled()))).map_err(err)?;
    }
    Ok(())
}

/// Each ABS's path with its start (an open square) and end (a cross)
/// marks, drawn after every path so that an end in another ABS's start
/// cell shows both marks (the cross inside the square); with `arrows`, an
/// arrowhead every [`arrow_every`] steps, on the move that step makes.
fn draw_paths<'a, DB: DrawingBackend + 'a>(
    chart: &mut MapChart<'a, DB>,
    sc: &Scenario,
    panel: &PathSet,
    arrows: bool,
) -> Result<(), FigureError> {
    for (j, path) in panel.paths.iter().enumerate() {
        let c = colour(j);
        let pts: Vec<(f64, f64)> = path.iter().map(|p| (p[0], p[1])).collect();
        chart.draw_series(LineSeries::new(pts, c.stroke_width(3))).map_err(err)?;
    }
    if arrows {
        let k = arrow_every(sc);
        // 20 px long, whatever the panel's size.
        let a = &sc.config.area;
        let px = (chart.backend_coord(&(a.x_max, a.y_min)).0 - chart.backend_coord(&(a.x_min, a.y_min)).0).max(1);
        let size = 20.0 * (a.x_max - a.x_min) / px as f64;
        for (j, path) in panel.paths.iter().enumerate() {
            let heads = path
                .windows(2)
                .enumerate()
                .filter(|(t, _)| t % k == k / 2)
                .filter_map(|(_, w)| arrowhead(w[0], w[1], size));
            chart.draw_series(heads.map(|tri| Polygon::new(tri.to_vec(), colour(j).filled()))).map_err(err)?;
        }
    }
    let (sx, sy) = (sc.grid.dx * 0.45, sc.grid.dy * 0.45);
    for (j, path) in panel.paths.iter().enumerate() {
        if let Some(first) = path.first() {
            let (x, y) = (first[0], first[1]);
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x - sx, y - sy), (x + sx, y + sy)],
                    colour(j).stroke_width(3),
                )))
                .map_err(err)?;
        }
    }
    for j in 0..sc.num_abs.min(panel.paths.len()) {
        let end = sc.grid.centre(sc.end[j]);
        chart.draw_series(std::iter::once(Cross::new((end[0], end[1]), 8, colour(j).stroke_width(3)))).map_err(err)?;
    }
    Ok(())
}

/// The arrowhead of the move from `a` to `b` (its tip a third of `size`
/// past the move's middle), or none where the ABS did not move
/// horizontally.
fn arrowhead(a: [f64; 2], b: [f64; 2], size: f64) -> Option<[(f64, f64); 3]> {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = dx.hypot(dy);
    if len == 0.0 {
        return None;
    }
    let (ux, uy) = (dx / len, dy / len);
    let (mx, my) = ((a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0);
    let (tip, back, half) = (size / 3.0, size / 3.0, size / 3.5);
    Some([
        (mx + ux * tip, my + uy * tip),
        (mx - ux * back - uy * half, my - uy * back + ux * half),
        (mx - ux * back + uy * half, my - uy * back - ux * half),
    ])
}

/// Fig. 1: the trajectories over the users (one panel per path set), the
/// legend below the panels. Starts are squares, final cells crosses, the
/// GBS a triangle, an arrowhead every tenth of the window shows the
/// direction of flight.
pub fn trajectory_map(sc: &Scenario, panels: &[PathSet], st: Style) -> Result<Figure, FigureError> {
    let n = panels.len().max(1);
    let (side, cols) = st.map_panel(n);
    let rows = n.div_ceil(cols) as u32;
    let width = side * cols as u32;
    let strip = legend::height(&map_legend(sc, panels), LEGEND_PX, width);
    Ok(Figure { style: st, ..render((width, side * rows + strip), &Map { sc, panels, st })? })
}

/// One animation frame of a flight: the trails so far (`panel`, its title
/// the caption), each ABS at `now`.
struct FlightFrame<'a> {
    sc: &'a Scenario,
    panel: &'a PathSet,
    now: &'a [[f64; 2]],
    users: Option<UsersAt<'a>>,
}

/// Where the users are in an animation frame (users who move), and whom
/// each is served by (association "nearest"); `None` fields: the
/// scenario's.
#[derive(Debug, Clone, Copy)]
pub struct UsersAt<'a> {
    /// Each user's position, m.
    pub pos: &'a [[f64; 2]],
    /// Each user's serving ABS.
    pub owner: Option<&'a [usize]>,
}

impl Draw for FlightFrame<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        root.fill(&WHITE).map_err(err)?;
        draw_map(self.sc, self.panel, root, self.now, self.users, Style::Screen)
    }
}

/// A flight's animation frame as an RGB image of `side` x `side` pixels:
/// the trails `panel` (caption: its title), each ABS at `now`. What
/// `flight.gif` and the Python environments' `render()` show.
pub fn flight_frame_rgb(sc: &Scenario, panel: &PathSet, now: &[[f64; 2]], side: u32) -> Result<Vec<u8>, FigureError> {
    flight_frame_rgb_with(sc, panel, now, None, side)
}

/// [`flight_frame_rgb`] with the users where `users` says (users who move).
pub fn flight_frame_rgb_with(
    sc: &Scenario,
    panel: &PathSet,
    now: &[[f64; 2]],
    users: Option<UsersAt<'_>>,
    side: u32,
) -> Result<Vec<u8>, FigureError> {
    render_rgb((side, side), &FlightFrame { sc, panel, now, users })
}

/// A horizontal reference line on a chart.
#[derive(Debug, Clone)]
pub struct Reference {
    /// Legend label.
    pub label: String,
    /// The value, in the y unit.
    pub value: f64,
}

struct Convergence<'a> {
    trace: &'a ConvergenceTrace,
    refs: &'a [Reference],
    title: &'a str,
    st: Style,
}

fn y_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.06).max(1e-9);
    ((lo - pad).max(if lo >= 0.0 { 0.0 } else { f64::NEG_INFINITY }), hi + pad)
}

impl Draw for Convergence<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        root.fill(&WHITE).map_err(err)?;
        let t = self.trace;
        let n = t.len().max(2);
        let values = t.raw().iter().copied().chain(t.columns().iter().flat_map(|c| [c.lo, c.hi]));
        let (lo, hi) = y_range(values.chain(self.refs.iter().map(|r| r.value)));
        let int = |v: &f64| format!("{v:.0}");
        let mut chart = line_chart(
            root,
            self.st.title(self.title),
            0f64..(n - 1) as f64,
            lo..hi,
            "episode",
            "average sum-rate (bit/s/Hz)",
            &int,
            self.st,
        )?;
        let raw = RGBColor(31, 119, 180).mix(0.25);
        let dark = RGBColor(31, 119, 180);
        if t.decimated() {
            let env = t.columns();
            let outline: Vec<(f64, f64)> =
                env.iter().map(|c| (c.centre, c.hi)).chain(env.iter().rev().map(|c| (c.centre, c.lo))).collect();
            chart
                .draw_series(std::iter::once(Polygon::new(outline, raw.filled())))
                .map_err(err)?
                .label(format!("per episode: min-max of {} columns", env.len()))
                .legend(move |(x, y)| Rectangle::new([(x, y - 4), (x + 20, y + 4)], raw.filled()));
            chart
                .draw_series(LineSeries::new(env.iter().map(|c| (c.centre, c.smooth)), dark.stroke_width(3)))
                .map_err(err)?
                .label(format!("moving average ({} episodes), at each column's centre", t.window()))
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], dark.stroke_width(3)));
            draw_references(&mut chart, self.refs, 0.0..(n - 1) as f64, 1)?;
            return draw_legend(&mut chart, SeriesLabelPosition::LowerRight, self.st);
        }
        chart
            .draw_series(LineSeries::new(t.raw().iter().enumerate().map(|(i, &v)| (i as f64, v)), raw.stroke_width(1)))
            .map_err(err)?
            .label("per episode")
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], raw.stroke_width(2)));
        chart
            .draw_series(LineSeries::new(
                t.smooth().iter().enumerate().map(|(i, &v)| (i as f64, v)),
                dark.stroke_width(3),
            ))
            .map_err(err)?
            .label(format!("moving average ({} episodes)", t.window()))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], dark.stroke_width(3)));
        draw_references(&mut chart, self.refs, 0.0..(n - 1) as f64, 1)?;
        draw_legend(&mut chart, SeriesLabelPosition::LowerRight, self.st)?;
        Ok(())
    }
}

/// Fig. 2: the average sum-rate per episode, raw and smoothed over
/// `window` episodes, with horizontal reference lines.
pub fn convergence(
    raw: &[f64],
    window: usize,
    refs: &[Reference],
    title: &str,
    st: Style,
) -> Result<Figure, FigureError> {
    convergence_of(&ConvergenceTrace::of(raw, window), refs, title, st)
}

/// Fig. 2 from a trace fed while the run trained (decimated beyond
/// [`super::tally::MAX_RAW_POINTS`] episodes).
pub fn convergence_of(
    trace: &ConvergenceTrace,
    refs: &[Reference],
    title: &str,
    st: Style,
) -> Result<Figure, FigureError> {
    Ok(Figure { style: st, ..render(st.chart(), &Convergence { trace, refs, title, st })? })
}

struct Band<'a> {
    mean: &'a [f64],
    half: &'a [f64],
    title: &'a str,
    y_desc: &'a str,
    x_desc: &'a str,
}

impl Draw for Band<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        root.fill(&WHITE).map_err(err)?;
        let n = self.mean.len().max(2);
        let (lo, hi) = y_range(self.mean.iter().zip(self.half).flat_map(|(m, h)| [m - h, m + h]));
        let int = |v: &f64| format!("{v:.0}");
        let mut chart =
            line_chart(root, self.title, 0f64..(n - 1) as f64, lo..hi, self.x_desc, self.y_desc, &int, Style::Screen)?;
        let c = RGBColor(31, 119, 180);
        let upper: Vec<(f64, f64)> =
            self.mean.iter().zip(self.half).enumerate().map(|(i, (m, h))| (i as f64, m + h)).collect();
        let lower: Vec<(f64, f64)> =
            self.mean.iter().zip(self.half).enumerate().rev().map(|(i, (m, h))| (i as f64, m - h)).collect();
        let poly: Vec<(f64, f64)> = upper.into_iter().chain(lower).collect();
        chart
            .draw_series(std::iter::once(Polygon::new(poly, c.mix(0.2).filled())))
            .map_err(err)?
            .label("95% confidence band")
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], c.mix(0.2).filled()));
        chart
            .draw_series(LineSeries::new(self.mean.iter().enumerate().map(|(i, &v)| (i as f64, v)), c.stroke_width(2)))
            .map_err(err)?
            .label("mean over seeds")
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2)));
        draw_legend(&mut chart, SeriesLabelPosition::LowerRight, Style::Screen)?;
        Ok(())
    }
}

/// A mean curve with its 95% band (half-widths `half`).
pub fn band(mean: &[f64], half: &[f64], title: &str, x_desc: &str, y_desc: &str) -> Result<Figure, FigureError> {
    render((960, 540), &Band { mean, half, title, y_desc, x_desc })
}

struct Bars<'a> {
    labels: &'a [String],
    mean: &'a [f64],
    half: &'a [f64],
    title: &'a str,
    y_desc: &'a str,
}

impl Draw for Bars<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        root.fill(&WHITE).map_err(err)?;
        let n = self.labels.len();
        let hi = self.mean.iter().zip(self.half).map(|(m, h)| m + h).fold(0.0f64, f64::max) * 1.1 + 1e-9;
        let mut chart = ChartBuilder::on(root)
            .caption(self.title, ("sans-serif", 22))
            .margin(12)
            .margin_right(40)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d((0..n.saturating_sub(1)).into_segmented(), 0f64..hi)
            .map_err(err)?;
        let labels = self.labels.to_vec();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .y_desc(self.y_desc)
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .x_labels(n)
            .x_label_formatter(&move |v| match v {
                SegmentValue::CenterOf(i) => labels.get(*i).cloned().unwrap_or_default(),
                _ => String::new(),
            })
            .draw()
            .map_err(err)?;
        for (i, (&m, &h)) in self.mean.iter().zip(self.half).enumerate() {
            let c = colour(i);
            let mut bar =
                Rectangle::new([(SegmentValue::Exact(i), 0.0), (SegmentValue::Exact(i + 1), m)], c.mix(0.75).filled());
            bar.set_margin(0, 0, 14, 14);
            chart.draw_series(std::iter::once(bar)).map_err(err)?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    [(SegmentValue::CenterOf(i), m - h), (SegmentValue::CenterOf(i), m + h)],
                    BLACK.stroke_width(2),
                )))
                .map_err(err)?;
        }
        Ok(())
    }
}

/// A bar chart with 95% confidence intervals as whiskers.
pub fn bars(labels: &[String], mean: &[f64], half: &[f64], title: &str, y_desc: &str) -> Result<Figure, FigureError> {
    render((960, 540), &Bars { labels, mean, half, title, y_desc })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figures_render_with_the_embedded_font() {
        let sc = Scenario::paper();
        let path: Vec<[f64; 2]> = (0..30).map(|i| sc.grid.centre(sc.grid.cell(i, i.min(29)))).collect();
        let fig =
            trajectory_map(&sc, &[PathSet { title: "test".into(), paths: vec![path.clone(), path] }], Style::Screen)
                .unwrap();
        assert!(fig.svg.contains("<svg") && fig.svg.contains("x (m)"));
        assert_eq!(&fig.png[1..4], b"PNG");
        let raw: Vec<f64> = (0..100).map(|i| (i as f64).sqrt()).collect();
        let fig =
            convergence(&raw, 10, &[Reference { label: "direct".into(), value: 3.0 }], "c", Style::Screen).unwrap();
        assert!(fig.svg.contains("average sum-rate"));
        let fig = bars(&["a".into(), "b".into()], &[1.0, 2.0], &[0.1, 0.2], "b", "y").unwrap();
        assert!(fig.png.len() > 1000);
        let fig = band(&raw, &vec![0.5; 100], "band", "episode", "y").unwrap();
        assert!(fig.svg.contains("mean over seeds"));
    }

    #[test]
    fn the_comparison_shows_every_method_its_gap_and_the_bound_and_a_paper_s_has_no_title() {
        let bar = |label: &str, mean: f64, gap: f64| Bar {
            label: label.into(),
            mean,
            ci95: 0.1,
            gap_pct: Some(gap),
            gap_ci_pct: 0.07,
        };
        let bars =
            [bar("direct", 46.2, 66.79), bar("model learner, cell-time", 138.7, 0.22), bar("optimum", 139.0, 0.0)];
        for st in [Style::Screen, Style::Paper] {
            let fig = comparison(&bars, Some(151.6), 100, "gap to optimum (%)", st).unwrap();
            assert_eq!(fig.style, st);
            for text in ["direct", "model learner, cell-time", "certified bound 151.6", "66.79% &gt;", "0.22%"] {
                assert!(fig.svg.contains(text), "{st:?}: {text}");
            }
            assert_eq!(fig.svg.contains("Average sum-rate over 100 flights"), st == Style::Screen);
            assert_eq!(fig.svg.contains("font-family=\"serif\""), st == Style::Paper, "{st:?}");
        }
        // Without a reference: no gap panel.
        let alone = [Bar { gap_pct: None, ..bars[0].clone() }];
        assert!(!comparison(&alone, None, 5, "", Style::Screen).unwrap().svg.contains("&gt;"));
    }

    #[test]
    fn a_map_s_legend_is_below_its_panels_and_names_the_arrows() {
        let sc = Scenario::paper();
        let path: Vec<[f64; 2]> = (0..30).map(|i| sc.grid.centre(sc.grid.cell(i, i))).collect();
        let panels = [PathSet { title: "a".into(), paths: vec![path.clone(), path] }];
        let fig = trajectory_map(&sc, &panels, Style::Screen).unwrap();
        // 820 px of map, then the strip.
        let height: u32 = fig.svg.split("height=\"").nth(1).and_then(|h| h.split('"').next()).unwrap().parse().unwrap();
        assert!(height > 820, "{height}");
        assert!(fig.svg.contains("direction, every 10 steps (100 s)"));
        let (lo, hi) = arrowhead([0.0, 0.0], [100.0, 0.0], 30.0).map(|t| (t[1], t[0])).unwrap();
        assert!(hi.0 > lo.0, "the tip points along the move");
        assert!(arrowhead([5.0, 5.0], [5.0, 5.0], 30.0).is_none());
    }

    #[test]
    fn a_long_run_s_convergence_figure_is_decimated_and_keeps_the_spread() {
        // 10^6 episodes with one spike and one dip.
        let mut raw: Vec<f64> = (0..1_000_000).map(|i| 100.0 + ((i % 97) as f64).sin()).collect();
        raw[123_456] = 250.0;
        raw[654_321] = -40.0;
        let fig = convergence(&raw, 100, &[], "long", Style::Screen).unwrap();
        assert!(fig.svg.len() < 1_000_000, "{} bytes", fig.svg.len());
        assert!(fig.svg.contains("min-max of"));
        // Short runs still draw every episode.
        let short = convergence(&raw[..5000], 100, &[], "short", Style::Screen).unwrap();
        assert!(short.svg.contains("per episode") && !short.svg.contains("min-max of"), "{}", &short.svg[..200]);
    }
}

/// One curve of [`lines`]: a label and (x, mean, 95% half-width) points.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// (x, mean, half-width of the 95% CI).
    pub points: Vec<(f64, f64, f64)>,
}

struct Lines<'a> {
    series: &'a [Series],
    refs: &'a [Reference],
    title: &'a str,
    x_desc: &'a str,
    y_desc: &'a str,
    log_x: bool,
    /// Join each series' points with a line (else markers and whiskers
    /// only: categories on the x axis).
    join: bool,
}

impl Draw for Lines<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        root.fill(&WHITE).map_err(err)?;
        let tx = |x: f64| if self.log_x { x.log10() } else { x };
        let xs: Vec<f64> = self.series.iter().flat_map(|s| s.points.iter().map(|p| tx(p.0))).collect();
        let (x0, x1) = xs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
        let (x0, x1) = if x1 > x0 { (x0 - 0.05 * (x1 - x0), x1 + 0.05 * (x1 - x0)) } else { (x0 - 1.0, x0 + 1.0) };
        let (lo, hi) = y_range(
            self.series
                .iter()
                .flat_map(|s| s.points.iter().flat_map(|p| [p.1 - p.2, p.1 + p.2]))
                .chain(self.refs.iter().map(|r| r.value)),
        );
        let log_x = self.log_x;
        let fmt = move |v: &f64| if log_x { two_significant(10f64.powf(*v)) } else { format!("{v:.0}") };
        let mut chart = line_chart(root, self.title, x0..x1, lo..hi, self.x_desc, self.y_desc, &fmt, Style::Screen)?;
        for (i, s) in self.series.iter().enumerate() {
            let c = colour(i);
            let pts: Vec<(f64, f64)> = s.points.iter().map(|p| (tx(p.0), p.1)).collect();
            let drawn = if self.join {
                chart.draw_series(LineSeries::new(pts.clone(), c.stroke_width(2))).map_err(err)?
            } else {
                chart.draw_series(pts.iter().map(|&p| Circle::new(p, 5, c.filled()))).map_err(err)?
            };
            drawn
                .label(s.label.clone())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(4)));
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled()))).map_err(err)?;
            chart
                .draw_series(
                    s.points
                        .iter()
                        .map(|p| PathElement::new([(tx(p.0), p.1 - p.2), (tx(p.0), p.1 + p.2)], c.stroke_width(2))),
                )
                .map_err(err)?;
        }
        draw_references(&mut chart, self.refs, x0..x1, self.series.len())?;
        draw_legend(&mut chart, SeriesLabelPosition::LowerRight, Style::Screen)
    }
}

/// A tick label with two significant digits (1995 -> "2000").
fn two_significant(x: f64) -> String {
    if x <= 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let scale = 10f64.powi(x.log10().floor() as i32 - 1);
    format!("{:.0}", (x / scale).round() * scale)
}

/// Curves with 95% whiskers and horizontal reference lines (`log_x`: the x
/// axis in decades).
pub fn lines(
    series: &[Series],
    refs: &[Reference],
    title: &str,
    x_desc: &str,
    y_desc: &str,
    log_x: bool,
) -> Result<Figure, FigureError> {
    render((960, 540), &Lines { series, refs, title, x_desc, y_desc, log_x, join: true })
}

/// Points with 95% whiskers, not joined (one per category on the x axis),
/// and horizontal reference lines.
pub fn points(
    series: &[Series],
    refs: &[Reference],
    title: &str,
    x_desc: &str,
    y_desc: &str,
) -> Result<Figure, FigureError> {
    render((960, 540), &Lines { series, refs, title, x_desc, y_desc, log_x: false, join: false })
}

/// One panel of [`flight_profiles`]: a method's flight, per ABS its height
/// at every step and, with a battery, the energy left.
#[derive(Debug, Clone)]
pub struct Profile {
    /// Panel title.
    pub title: String,
    /// Per ABS, the height after each step (the start first), m.
    pub heights_m: Vec<Vec<f64>>,
    /// Per ABS, the battery's energy left after each step, kJ (empty
    /// without a battery).
    pub battery_kj: Vec<Vec<f64>>,
    /// Per ABS, the horizontal speed of each move, m/s (empty with the
    /// paper's one speed).
    pub speeds_mps: Vec<Vec<f64>>,
}

impl Profile {
    /// The profile of the flights `paths` (per ABS, the places from the
    /// start to landing) in `sc`: heights from the levels, the energy left
    /// from the battery and each move's energy.
    pub fn of(sc: &Scenario, title: String, paths: &[Vec<usize>]) -> Self {
        let heights_m = paths.iter().map(|p| p.iter().map(|&q| sc.grid.height_m(q)).collect()).collect();
        let battery_kj = match sc.energy.battery_j {
            None => Vec::new(),
            Some(b) => paths
                .iter()
                .map(|p| {
                    let mut left = b;
                    let moves = crate::energy::of_moves(&sc.energy, &sc.grid, p).map(|e| {
                        left -= e;
                        left * 1e-3
                    });
                    std::iter::once(b * 1e-3).chain(moves).collect()
                })
                .collect(),
        };
        let speeds_mps = if sc.grid.unit_moves() {
            Vec::new()
        } else {
            let v = sc.config.abs.speed_mps;
            let speed =
                |w: &[usize]| sc.grid.action_between(w[0], w[1]).map_or(0.0, |a| sc.grid.move_of(a).cells as f64 * v);
            paths.iter().map(|p| p.windows(2).map(speed).collect()).collect()
        };
        Self { title, heights_m, battery_kj, speeds_mps }
    }

    /// [`Profile::of`] from a report's points: per ABS the cell centres
    /// visited (metres), or its positions off the grid, and with several
    /// levels their heights.
    pub fn of_points(sc: &Scenario, title: String, points: &[Vec<[f64; 2]>], heights_m: &[Vec<f64>]) -> Self {
        let paths: Vec<Vec<usize>> = points
            .iter()
            .enumerate()
            .map(|(j, pts)| {
                pts.iter()
                    .enumerate()
                    .map(|(t, &p)| {
                        let level = heights_m.get(j).and_then(|h| h.get(t)).and_then(|&h| sc.grid.level_at(h));
                        sc.grid.place(sc.grid.snap(p), level.unwrap_or(0))
                    })
                    .collect()
            })
            .collect();
        let mut profile = Self::of(sc, title, &paths);
        // A flight off the grid: a step between points that are not both
        // cell centres flies its distance over the step.
        let centre = |p: [f64; 2]| sc.grid.centre(sc.grid.snap(p)) == p;
        for (speeds, pts) in profile.speeds_mps.iter_mut().zip(points) {
            for (v, w) in speeds.iter_mut().zip(pts.windows(2)) {
                if !(centre(w[0]) && centre(w[1])) {
                    *v = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]) / sc.step_s;
                }
            }
        }
        profile
    }
}

struct Profiles<'a> {
    panels: &'a [Profile],
    steps: usize,
    step_s: f64,
    heights: (f64, f64),
    battery_kj: Option<f64>,
    /// With several speeds: the fastest, m/s, and whether the heights are
    /// drawn too (several levels).
    speeds: Option<(f64, bool)>,
    st: Style,
}

impl Profiles<'_> {
    /// One chart of a panel over the flight's time: a line per ABS through
    /// its `(time, value)` points, with a legend of the ABSs when `legend`.
    fn lines<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        title: &str,
        y: std::ops::Range<f64>,
        y_desc: &str,
        per_abs: &[Vec<(f64, f64)>],
        legend: bool,
    ) -> Result<(), FigureError> {
        let dt = self.step_s;
        let x = -0.5 * dt..(self.steps as f64 + 0.5) * dt;
        let fmt = |v: &f64| format!("{v:.0}");
        let mut chart = line_chart(area, title, x, y, "time (s)", y_desc, &fmt, self.st)?;
        for (j, pts) in per_abs.iter().enumerate() {
            let series =
                chart.draw_series(LineSeries::new(pts.iter().copied(), colour(j).stroke_width(2))).map_err(err)?;
            if legend {
                series
                    .label(format!("ABS {j}"))
                    .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour(j).stroke_width(4)));
            }
        }
        if legend {
            draw_legend(&mut chart, SeriesLabelPosition::UpperRight, self.st)?;
        }
        Ok(())
    }

    /// Per ABS, its values after each step as `(time, value)` points.
    fn over_time(&self, per_abs: &[Vec<f64>]) -> Vec<Vec<(f64, f64)>> {
        per_abs.iter().map(|v| v.iter().enumerate().map(|(t, &x)| (t as f64 * self.step_s, x)).collect()).collect()
    }

    /// The heights' range with a margin.
    fn height_range(&self) -> std::ops::Range<f64> {
        let span = (self.heights.1 - self.heights.0).max(1.0);
        self.heights.0 - 0.1 * span..self.heights.1 + 0.1 * span
    }

    /// A panel with several speeds: each ABS's speed per move, then its
    /// height with several levels and its battery left with one.
    fn draw_speeds<DB: DrawingBackend>(
        &self,
        panel: &Profile,
        area: &DrawingArea<DB, Shift>,
        (top_speed, levels): (f64, bool),
        title: &str,
    ) -> Result<(), FigureError> {
        let dt = self.step_s;
        let rows = 1 + usize::from(levels) + usize::from(self.battery_kj.is_some());
        let areas = area.split_evenly((rows, 1));
        // Move t is flown from t - 1 to t: a step line.
        let steps: Vec<Vec<(f64, f64)>> = panel
            .speeds_mps
            .iter()
            .map(|v| v.iter().enumerate().flat_map(|(t, &s)| [(t as f64 * dt, s), ((t + 1) as f64 * dt, s)]).collect())
            .collect();
        self.lines(&areas[0], title, -0.05 * top_speed..top_speed * 1.1, "speed (m/s)", &steps, true)?;
        let mut next = 1;
        if levels {
            let heights = self.over_time(&panel.heights_m);
            self.lines(&areas[next], "", self.height_range(), "height (m)", &heights, false)?;
            next += 1;
        }
        if let Some(b) = self.battery_kj {
            let left = self.over_time(&panel.battery_kj);
            self.lines(&areas[next], "", 0.0..b * 1.05, "battery left (kJ)", &left, false)?;
        }
        Ok(())
    }
}

impl Draw for Profiles<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        root.fill(&WHITE).map_err(err)?;
        let n = self.panels.len().max(1);
        let cols = (n as f64).sqrt().ceil() as usize;
        let areas = root.split_evenly((n.div_ceil(cols), cols));
        let st = self.st;
        for (panel, area) in self.panels.iter().zip(areas.iter()) {
            let title = if n > 1 { panel.title.as_str() } else { st.title(&panel.title) };
            if let Some(speeds) = self.speeds {
                self.draw_speeds(panel, area, speeds, title)?;
                continue;
            }
            let (top, bottom) = match self.battery_kj {
                Some(_) => {
                    let (t, b) = area.split_vertically(area.dim_in_pixel().1 / 2);
                    (t, Some(b))
                }
                None => (area.clone(), None),
            };
            self.lines(&top, title, self.height_range(), "height (m)", &self.over_time(&panel.heights_m), true)?;
            if let (Some(b), Some(bottom)) = (self.battery_kj, bottom) {
                let left = self.over_time(&panel.battery_kj);
                self.lines(&bottom, "", 0.0..b * 1.05, "battery left (kJ)", &left, false)?;
            }
        }
        Ok(())
    }
}

/// Whether [`flight_profiles`] has something to show in `sc`: several
/// altitude levels, a battery or several speeds.
pub fn has_profiles(sc: &Scenario) -> bool {
    sc.grid.levels() > 1 || sc.energy.battery_j.is_some() || !sc.grid.unit_moves()
}

/// Each method's flight over time (one panel each): every ABS's height and,
/// with a battery, the energy it has left; with several speeds, its speed
/// per move first (docs/energy.md).
pub fn flight_profiles(sc: &Scenario, panels: &[Profile], st: Style) -> Result<Figure, FigureError> {
    let steps = panels.iter().flat_map(|p| p.heights_m.iter().map(|h| h.len().saturating_sub(1))).max().unwrap_or(1);
    let heights = sc.grid.heights_m.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &h| (a.min(h), b.max(h)));
    let battery_kj = sc.energy.battery_j.map(|b| b * 1e-3);
    let n = panels.len().max(1);
    let cols = (n as f64).sqrt().ceil() as u32;
    let rows = n.div_ceil(cols as usize) as u32;
    let (w, per_row) = match (st, battery_kj.is_some()) {
        (Style::Screen, b) => (560, if b { 560 } else { 320 }),
        (Style::Paper, b) => (if n == 1 { 504 } else { 1008 / cols }, if b { 480 } else { 280 }),
    };
    let (steps, step_s) = (steps.max(1), sc.step_s);
    let top_speed = sc.grid.sub_instants() as f64 * sc.config.abs.speed_mps;
    let speeds = (!sc.grid.unit_moves()).then_some((top_speed, sc.grid.levels() > 1));
    let per_row = match speeds {
        Some((_, levels)) => 240 * (1 + u32::from(levels) + u32::from(battery_kj.is_some())),
        None => per_row,
    };
    let profiles = Profiles { panels, steps, step_s, heights, battery_kj, speeds, st };
    let fig = render((w * cols, per_row * rows), &profiles)?;
    Ok(Figure { style: st, ..fig })
}
