//! The paper's figures, drawn with a font embedded in the library (DejaVu
//! Sans, see `assets/DejaVuSans-LICENSE.txt`): no system font is needed, so
//! labelled SVG and PNG figures come out on any machine.
//!
//! - [`trajectory_map`]: Fig. 1, the area and grid, users coloured by their
//!   ABS, the GBS, each ABS's path with start and end marked (over the
//!   buildings, with a building map).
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

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Registers the embedded font under every family name the figures use.
pub fn register_fonts() {
    REGISTER.call_once(|| {
        for family in ["sans-serif", "DejaVu Sans"] {
            for style in [FontStyle::Normal, FontStyle::Bold] {
                // The font is valid (a test draws with it).
                let _ = plotters::style::register_font(family, style, FONT);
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
}

/// Something that can draw itself on any plotters backend.
trait Draw {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// Draws `what` into an RGB buffer (row-major, 3 bytes a pixel).
fn render_rgb(size: (u32, u32), what: &impl Draw) -> Result<Vec<u8>, String> {
    register_fonts();
    let mut rgb = vec![0u8; (size.0 * size.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        what.draw(&root)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(rgb)
}

fn render(size: (u32, u32), what: &impl Draw) -> Result<Figure, String> {
    register_fonts();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        what.draw(&root)?;
        root.present().map_err(|e| e.to_string())?;
    }
    let rgb = render_rgb(size, what)?;
    let mut png_bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut png_bytes, size.0, size.1);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().map_err(|e| e.to_string())?;
        w.write_image_data(&rgb).map_err(|e| e.to_string())?;
    }
    Ok(Figure { svg, png: png_bytes })
}

fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

/// The legend box, the same on every chart.
fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(position)
        .label_font(("sans-serif", 14))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .draw()
        .map_err(err)
}

/// A line chart with the common frame: caption, margins, labelled axes,
/// light mesh.
fn line_chart<'a, DB: DrawingBackend>(
    root: &'a DrawingArea<DB, Shift>,
    title: &str,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    x_desc: &str,
    y_desc: &str,
    x_fmt: &dyn Fn(&f64) -> String,
) -> Result<ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>, String> {
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 22))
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
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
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
) -> Result<(), String> {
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

/// The colour of ABS j (or series j).
pub fn colour(j: usize) -> RGBColor {
    const C: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(255, 127, 14),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    C[j % C.len()]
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
}

impl Draw for Map<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(err)?;
        let n = self.panels.len().max(1);
        let cols = (n as f64).sqrt().ceil() as usize;
        let rows = n.div_ceil(cols);
        let areas = root.split_evenly((rows, cols));
        for (i, (panel, area)) in self.panels.iter().zip(areas.iter()).enumerate() {
            // The legend once, in the first panel.
            draw_map(self.sc, panel, area, i == 0, &[], None)?;
        }
        Ok(())
    }
}

fn draw_map<DB: DrawingBackend>(
    sc: &Scenario,
    panel: &PathSet,
    area: &DrawingArea<DB, Shift>,
    legend: bool,
    now: &[[f64; 2]],
    users: Option<UsersAt<'_>>,
) -> Result<(), String> {
    let a = &sc.config.area;
    // An animation frame (small) takes a smaller caption.
    let caption_px = if now.is_empty() { 22 } else { 16 };
    // A still map of users who move shows them where they start.
    let moving = sc.motion.moves();
    let caption =
        if moving && now.is_empty() { format!("{} - users at t = 0", panel.title) } else { panel.title.clone() };
    let mut chart = area_chart(area, sc, &caption, caption_px)?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .x_labels(7)
        .y_labels(7)
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(err)?;
    if let crate::channel::ChannelModel::Map(m) = &sc.channel {
        draw_buildings(&mut chart, &m.map, None)?;
    }
    // The grid's cells.
    let g = &sc.grid;
    let grid_style = RGBColor(232, 232, 232).stroke_width(1);
    if g.m <= 60 {
        for i in 0..=g.m {
            let x = a.x_min + i as f64 * g.dx;
            let y = a.y_min + i as f64 * g.dy;
            chart.draw_series(LineSeries::new([(x, a.y_min), (x, a.y_max)], grid_style)).map_err(err)?;
            chart.draw_series(LineSeries::new([(a.x_min, y), (a.x_max, y)], grid_style)).map_err(err)?;
        }
    }
    draw_users(&mut chart, sc, legend, users)?;
    draw_paths(&mut chart, sc, panel, legend)?;
    // Where each ABS is now (an animation frame).
    for (j, p) in now.iter().enumerate() {
        let at = (p[0], p[1]);
        chart
            .draw_series([Circle::new(at, 9, colour(j).filled()), Circle::new(at, 9, BLACK.stroke_width(2))])
            .map_err(err)?;
    }
    if legend {
        draw_legend(&mut chart, SeriesLabelPosition::UpperMiddle)?;
    }
    Ok(())
}

/// The map's chart: metres on both axes.
type MapChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A chart over the scenario's area in metres, with its caption.
fn area_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    sc: &Scenario,
    caption: &str,
    caption_px: u32,
) -> Result<MapChart<'a, DB>, String> {
    let a = &sc.config.area;
    ChartBuilder::on(area)
        .caption(caption, ("sans-serif", caption_px))
        .margin(10)
        .margin_right(30)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(a.x_min..a.x_max, a.y_min..a.y_max)
        .map_err(err)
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
) -> Result<(), String> {
    let k = map.rows.max(map.cols).div_ceil(200).max(1);
    let (rows, cols) = (map.rows.div_ceil(k), map.cols.div_ceil(k));
    let tallest = map.heights_m.iter().copied().fold(0.0, f64::max).max(1e-9);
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
            1 + ((h / tallest * 5.0).ceil() as u8).clamp(1, 5)
        } else {
            let centre = [map.origin_m[0] + (c as f64 + 0.5) * side, map.origin_m[1] + (r as f64 + 0.5) * side];
            los.map_or(0, |f| u8::from(!f(centre)))
        }
    };
    let colour_of = |s: u8| match s {
        0 if los.is_some() => RGBColor(190, 235, 190),
        1 => RGBColor(245, 190, 190),
        s => {
            let v = 215 - 28 * (s as i32 - 2);
            RGBColor(v as u8, v as u8, v as u8)
        }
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
/// blocks it; buildings grey by height; the users and the ABS marked.
pub fn coverage(sc: &Scenario, at: [f64; 2], height_m: f64) -> Result<Figure, String> {
    let crate::channel::ChannelModel::Map(m) = &sc.channel else {
        return Err("a coverage map needs [channel] model = \"map\"".into());
    };
    render((820, 820), &Coverage { sc, map: &m.map, at, height_m })
}

struct Coverage<'a> {
    sc: &'a Scenario,
    map: &'a crate::channel::HeightMap,
    at: [f64; 2],
    height_m: f64,
}

impl Draw for Coverage<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(err)?;
        let caption =
            format!("line of sight to an ABS at ({:.0}, {:.0}) m, {:.0} m up", self.at[0], self.at[1], self.height_m);
        let mut chart = area_chart(root, self.sc, &caption, 20)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .label_style(("sans-serif", 15))
            .draw()
            .map_err(err)?;
        let (at, h) = (self.at, self.height_m);
        let sees = move |p: [f64; 2]| self.map.sees(at, h, p);
        draw_buildings(&mut chart, self.map, Some(&sees))?;
        draw_users(&mut chart, self.sc, true, None)?;
        let p = (at[0], at[1]);
        chart
            .draw_series([Circle::new(p, 9, colour(0).filled()), Circle::new(p, 9, BLACK.stroke_width(2))])
            .map_err(err)?
            .label("ABS")
            .legend(|(x, y)| Circle::new((x + 10, y), 6, colour(0).filled()));
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)
    }
}

/// The users, coloured by their ABS, and the GBS.
fn draw_users<'a, DB: DrawingBackend + 'a>(
    chart: &mut MapChart<'a, DB>,
    sc: &Scenario,
    legend: bool,
    users: Option<UsersAt<'_>>,
) -> Result<(), String> {
    let pos = users.map_or(&sc.users[..], |u| u.pos);
    let owner = users.and_then(|u| u.owner);
    // Users, coloured by their ABS.
    for j in 0..sc.num_abs {
        let c = colour(j);
        let pts: Vec<(f64, f64)> = match owner {
            Some(o) => (0..pos.len()).filter(|&k| o[k] == j).map(|k| (pos[k][0], pos[k][1])).collect(),
            None => sc.users_of[j].iter().map(|&k| (pos[k][0], pos[k][1])).collect(),
        };
        let s = chart.draw_series(pts.iter().map(|&p| Circle::new(p, 5, c.mix(0.55).filled()))).map_err(err)?;
        if legend {
            s.label(format!("users of ABS {j}"))
                .legend(move |(x, y)| Circle::new((x + 10, y), 5, c.mix(0.55).filled()));
        }
    }
    if let Some(gbs) = &sc.gbs {
        let p = (gbs.position[0], gbs.position[1]);
        let s = chart.draw_series(std::iter::once(TriangleMarker::new(p, 10, BLACK.filled()))).map_err(err)?;
        if legend {
            s.label("GBS").legend(|(x, y)| TriangleMarker::new((x + 10, y), 7, BLACK.filled()));
        }
    }
    Ok(())
}

/// Each ABS's path with its start (an open square) and end (a cross)
/// marks, drawn after every path so that an end in another ABS's start
/// cell shows both marks (the cross inside the square).
fn draw_paths<'a, DB: DrawingBackend + 'a>(
    chart: &mut MapChart<'a, DB>,
    sc: &Scenario,
    panel: &PathSet,
    legend: bool,
) -> Result<(), String> {
    for (j, path) in panel.paths.iter().enumerate() {
        let c = colour(j);
        let pts: Vec<(f64, f64)> = path.iter().map(|p| (p[0], p[1])).collect();
        let s = chart.draw_series(LineSeries::new(pts, c.stroke_width(3))).map_err(err)?;
        if legend {
            s.label(format!("ABS {j} path"))
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c.stroke_width(3)));
        }
    }
    let (sx, sy) = (sc.grid.dx * 0.45, sc.grid.dy * 0.45);
    for (j, path) in panel.paths.iter().enumerate() {
        if let Some(first) = path.first() {
            let (x, y) = (first[0], first[1]);
            let s = chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x - sx, y - sy), (x + sx, y + sy)],
                    colour(j).stroke_width(3),
                )))
                .map_err(err)?;
            if legend && j == 0 {
                s.label("start")
                    .legend(|(x, y)| Rectangle::new([(x + 4, y - 6), (x + 16, y + 6)], BLACK.stroke_width(2)));
            }
        }
    }
    for j in 0..sc.num_abs.min(panel.paths.len()) {
        let end = sc.grid.centre(sc.end[j]);
        let s = chart
            .draw_series(std::iter::once(Cross::new((end[0], end[1]), 8, colour(j).stroke_width(3))))
            .map_err(err)?;
        if legend && j == 0 {
            s.label("end").legend(|(x, y)| Cross::new((x + 10, y), 6, BLACK.stroke_width(2)));
        }
    }
    Ok(())
}

/// Fig. 1: the trajectories over the users (one panel per path set).
/// Starts are squares, final cells crosses, the GBS a triangle.
pub fn trajectory_map(sc: &Scenario, panels: &[PathSet]) -> Result<Figure, String> {
    let n = panels.len().max(1);
    let cols = (n as f64).sqrt().ceil() as u32;
    let rows = (n as u32).div_ceil(cols);
    let side = if n == 1 { 820 } else { 520 };
    render((side * cols, side * rows), &Map { sc, panels })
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
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(err)?;
        draw_map(self.sc, self.panel, root, false, self.now, self.users)
    }
}

/// A flight's animation frame as an RGB image of `side` x `side` pixels:
/// the trails `panel` (caption: its title), each ABS at `now`. What
/// `flight.gif` and the Python environments' `render()` show.
pub fn flight_frame_rgb(sc: &Scenario, panel: &PathSet, now: &[[f64; 2]], side: u32) -> Result<Vec<u8>, String> {
    flight_frame_rgb_with(sc, panel, now, None, side)
}

/// [`flight_frame_rgb`] with the users where `users` says (users who move).
pub fn flight_frame_rgb_with(
    sc: &Scenario,
    panel: &PathSet,
    now: &[[f64; 2]],
    users: Option<UsersAt<'_>>,
    side: u32,
) -> Result<Vec<u8>, String> {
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
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(err)?;
        let t = self.trace;
        let n = t.len().max(2);
        let values = t.raw().iter().copied().chain(t.columns().iter().flat_map(|c| [c.lo, c.hi]));
        let (lo, hi) = y_range(values.chain(self.refs.iter().map(|r| r.value)));
        let int = |v: &f64| format!("{v:.0}");
        let mut chart =
            line_chart(root, self.title, 0f64..(n - 1) as f64, lo..hi, "episode", "average sum-rate (bit/s/Hz)", &int)?;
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
            return draw_legend(&mut chart, SeriesLabelPosition::LowerRight);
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
        draw_legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        Ok(())
    }
}

/// Fig. 2: the average sum-rate per episode, raw and smoothed over
/// `window` episodes, with horizontal reference lines.
pub fn convergence(raw: &[f64], window: usize, refs: &[Reference], title: &str) -> Result<Figure, String> {
    convergence_of(&ConvergenceTrace::of(raw, window), refs, title)
}

/// Fig. 2 from a trace fed while the run trained (decimated beyond
/// [`super::tally::MAX_RAW_POINTS`] episodes).
pub fn convergence_of(trace: &ConvergenceTrace, refs: &[Reference], title: &str) -> Result<Figure, String> {
    render((960, 540), &Convergence { trace, refs, title })
}

struct Band<'a> {
    mean: &'a [f64],
    half: &'a [f64],
    title: &'a str,
    y_desc: &'a str,
    x_desc: &'a str,
}

impl Draw for Band<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(err)?;
        let n = self.mean.len().max(2);
        let (lo, hi) = y_range(self.mean.iter().zip(self.half).flat_map(|(m, h)| [m - h, m + h]));
        let int = |v: &f64| format!("{v:.0}");
        let mut chart = line_chart(root, self.title, 0f64..(n - 1) as f64, lo..hi, self.x_desc, self.y_desc, &int)?;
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
        draw_legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        Ok(())
    }
}

/// A mean curve with its 95% band (half-widths `half`).
pub fn band(mean: &[f64], half: &[f64], title: &str, x_desc: &str, y_desc: &str) -> Result<Figure, String> {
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
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(err)?;
        let n = self.labels.len();
        let hi = self.mean.iter().zip(self.half).map(|(m, h)| m + h).fold(0.0f64, f64::max) * 1.1 + 1e-9;
        let mut chart = ChartBuilder::on(root)
            .caption(self.title, ("sans-serif", 22))
            .margin(12)
            .margin_right(40)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d((0..n).into_segmented(), 0f64..hi)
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
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(SegmentValue::Exact(i), 0.0), (SegmentValue::Exact(i + 1), m)],
                    c.mix(0.75).filled(),
                )))
                .map_err(err)?;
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
pub fn bars(labels: &[String], mean: &[f64], half: &[f64], title: &str, y_desc: &str) -> Result<Figure, String> {
    render((960, 540), &Bars { labels, mean, half, title, y_desc })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figures_render_with_the_embedded_font() {
        let sc = Scenario::paper();
        let path: Vec<[f64; 2]> = (0..30).map(|i| sc.grid.centre(sc.grid.cell(i, i.min(29)))).collect();
        let fig = trajectory_map(&sc, &[PathSet { title: "test".into(), paths: vec![path.clone(), path] }]).unwrap();
        assert!(fig.svg.contains("<svg") && fig.svg.contains("x (m)"));
        assert_eq!(&fig.png[1..4], b"PNG");
        let raw: Vec<f64> = (0..100).map(|i| (i as f64).sqrt()).collect();
        let fig = convergence(&raw, 10, &[Reference { label: "direct".into(), value: 3.0 }], "c").unwrap();
        assert!(fig.svg.contains("average sum-rate"));
        let fig = bars(&["a".into(), "b".into()], &[1.0, 2.0], &[0.1, 0.2], "b", "y").unwrap();
        assert!(fig.png.len() > 1000);
        let fig = band(&raw, &vec![0.5; 100], "band", "episode", "y").unwrap();
        assert!(fig.svg.contains("mean over seeds"));
    }

    #[test]
    fn a_long_run_s_convergence_figure_is_decimated_and_keeps_the_spread() {
        // 10^6 episodes with one spike and one dip.
        let mut raw: Vec<f64> = (0..1_000_000).map(|i| 100.0 + ((i % 97) as f64).sin()).collect();
        raw[123_456] = 250.0;
        raw[654_321] = -40.0;
        let fig = convergence(&raw, 100, &[], "long").unwrap();
        assert!(fig.svg.len() < 1_000_000, "{} bytes", fig.svg.len());
        assert!(fig.svg.contains("min-max of"));
        // Short runs still draw every episode.
        let short = convergence(&raw[..5000], 100, &[], "short").unwrap();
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
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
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
        let mut chart = line_chart(root, self.title, x0..x1, lo..hi, self.x_desc, self.y_desc, &fmt)?;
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
        draw_legend(&mut chart, SeriesLabelPosition::LowerRight)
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
) -> Result<Figure, String> {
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
) -> Result<Figure, String> {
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
        Self { title, heights_m, battery_kj }
    }

    /// [`Profile::of`] from a report's points: per ABS the cell centres
    /// visited (metres) and, with several levels, their heights.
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
        Self::of(sc, title, &paths)
    }
}

struct Profiles<'a> {
    panels: &'a [Profile],
    steps: usize,
    heights: (f64, f64),
    battery_kj: Option<f64>,
}

impl Draw for Profiles<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(err)?;
        let n = self.panels.len().max(1);
        let cols = (n as f64).sqrt().ceil() as usize;
        let areas = root.split_evenly((n.div_ceil(cols), cols));
        let x = -0.5..self.steps as f64 + 0.5;
        let fmt = |v: &f64| format!("{v:.0}");
        for (panel, area) in self.panels.iter().zip(areas.iter()) {
            let (top, bottom) = match self.battery_kj {
                Some(_) => {
                    let (t, b) = area.split_vertically(area.dim_in_pixel().1 / 2);
                    (t, Some(b))
                }
                None => (area.clone(), None),
            };
            let span = (self.heights.1 - self.heights.0).max(1.0);
            let y = self.heights.0 - 0.1 * span..self.heights.1 + 0.1 * span;
            let mut chart = line_chart(&top, &panel.title, x.clone(), y, "step", "height (m)", &fmt)?;
            for (j, h) in panel.heights_m.iter().enumerate() {
                let pts = h.iter().enumerate().map(|(t, &v)| (t as f64, v));
                chart
                    .draw_series(LineSeries::new(pts, colour(j).stroke_width(2)))
                    .map_err(err)?
                    .label(format!("ABS {j}"))
                    .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour(j).stroke_width(4)));
            }
            draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
            if let (Some(b), Some(bottom)) = (self.battery_kj, bottom) {
                let mut chart = line_chart(&bottom, "", x.clone(), 0.0..b * 1.05, "step", "battery left (kJ)", &fmt)?;
                for (j, e) in panel.battery_kj.iter().enumerate() {
                    let pts = e.iter().enumerate().map(|(t, &v)| (t as f64, v));
                    chart.draw_series(LineSeries::new(pts, colour(j).stroke_width(2))).map_err(err)?;
                }
            }
        }
        Ok(())
    }
}

/// Whether [`flight_profiles`] has something to show in `sc`: several
/// altitude levels or a battery.
pub fn has_profiles(sc: &Scenario) -> bool {
    sc.grid.levels() > 1 || sc.energy.battery_j.is_some()
}

/// Each method's flight over time (one panel each): every ABS's height and,
/// with a battery, the energy it has left (docs/energy.md).
pub fn flight_profiles(sc: &Scenario, panels: &[Profile]) -> Result<Figure, String> {
    let steps = panels.iter().flat_map(|p| p.heights_m.iter().map(|h| h.len().saturating_sub(1))).max().unwrap_or(1);
    let heights = sc.grid.heights_m.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &h| (a.min(h), b.max(h)));
    let battery_kj = sc.energy.battery_j.map(|b| b * 1e-3);
    let n = panels.len().max(1);
    let cols = (n as f64).sqrt().ceil() as u32;
    let rows = n.div_ceil(cols as usize) as u32;
    let per_row = if battery_kj.is_some() { 560 } else { 320 };
    render((560 * cols, per_row * rows), &Profiles { panels, steps: steps.max(1), heights, battery_kj })
}
