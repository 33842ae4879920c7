//! The comparison's figure (`compare.png`): every method's average
//! sum-rate as a bar with its 95% CI and, where there is one, the
//! certified upper bound of the optimum dashed; beside it, each method's
//! gap to the reference on an axis that shows the small gaps (the large
//! ones stop at its edge with their value written).

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{Draw, Figure, FigureError, Style, colour, err, render};

/// One method's row.
#[derive(Debug, Clone)]
pub struct Bar {
    /// The method's name as the figure shows it.
    pub label: String,
    /// Average sum-rate, bit/s/Hz.
    pub mean: f64,
    /// Half-width of its 95% CI.
    pub ci95: f64,
    /// Its gap to the reference, % (none without a reference).
    pub gap_pct: Option<f64>,
    /// Half-width of the gap's 95% CI, %.
    pub gap_ci_pct: f64,
}

struct Comparison<'a> {
    bars: &'a [Bar],
    bound: Option<f64>,
    title: String,
    gap_desc: &'a str,
    st: Style,
}

/// Widest gap the right panel spans before a gap stops at its edge, %.
const ZOOM_PCT: f64 = 20.0;

impl Draw for Comparison<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        root.fill(&WHITE).map_err(err)?;
        let root = if self.st.titled() {
            root.titled(&self.title, (self.st.family(), 22)).map_err(err)?
        } else {
            root.clone()
        };
        let gaps = self.bars.iter().any(|b| b.gap_pct.is_some());
        let w = root.dim_in_pixel().0;
        let (left, right) = if gaps { root.split_horizontally(w * 57 / 100) } else { (root.clone(), root.clone()) };
        self.rates(&left)?;
        if gaps {
            self.gaps(&right)?;
        }
        Ok(())
    }
}

impl Comparison<'_> {
    /// The rows top to bottom: row i on segment n - 1 - i.
    fn segment(&self, i: usize) -> usize {
        self.bars.len() - 1 - i
    }

    fn rates<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let (n, f) = (self.bars.len(), self.st.family());
        let top = self.bars.iter().map(|b| b.mean + b.ci95).chain(self.bound).fold(0.0f64, f64::max) * 1.08 + 1e-9;
        let names = self.bars.iter().map(|b| b.label.chars().count()).max().unwrap_or(4);
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .margin_right(24)
            .x_label_area_size(45)
            .y_label_area_size((0.62 * 15.0 * names as f64) as u32 + 18)
            .build_cartesian_2d(0f64..top, (0..n.saturating_sub(1)).into_segmented())
            .map_err(err)?;
        let labels: Vec<String> = self.bars.iter().rev().map(|b| b.label.clone()).collect();
        chart
            .configure_mesh()
            .disable_y_mesh()
            .x_desc("average sum-rate (bit/s/Hz)")
            .label_style((f, 15))
            .axis_desc_style((f, 17))
            .y_labels(n)
            .y_label_formatter(&move |v| match v {
                SegmentValue::CenterOf(i) => labels.get(*i).cloned().unwrap_or_default(),
                _ => String::new(),
            })
            .light_line_style(RGBColor(240, 240, 240))
            .draw()
            .map_err(err)?;
        for (i, b) in self.bars.iter().enumerate() {
            let s = self.segment(i);
            let mut bar = Rectangle::new(
                [(0.0, SegmentValue::Exact(s)), (b.mean, SegmentValue::Exact(s + 1))],
                colour(i).mix(0.75).filled(),
            );
            bar.set_margin(7, 7, 0, 0);
            chart.draw_series(std::iter::once(bar)).map_err(err)?;
            let whisker = [(b.mean - b.ci95, SegmentValue::CenterOf(s)), (b.mean + b.ci95, SegmentValue::CenterOf(s))];
            chart.draw_series(std::iter::once(PathElement::new(whisker, BLACK.stroke_width(2)))).map_err(err)?;
        }
        if let Some(bound) = self.bound {
            let line = [(bound, SegmentValue::Exact(0)), (bound, SegmentValue::Exact(n))];
            chart.draw_series(DashedLineSeries::new(line, 7, 5, BLACK.stroke_width(2))).map_err(err)?;
            let style = TextStyle::from((f, 14).into_font()).pos(Pos::new(HPos::Right, VPos::Top));
            let text = EmptyElement::at((bound, SegmentValue::Exact(n)))
                + Text::new(format!("certified bound {bound:.1}"), (-5, 3), style);
            chart.draw_series(std::iter::once(text)).map_err(err)?;
        }
        Ok(())
    }

    fn gaps<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let (n, f) = (self.bars.len(), self.st.family());
        let shown =
            self.bars.iter().filter_map(|b| b.gap_pct.map(|g| (g, b.gap_ci_pct))).filter(|&(g, _)| g <= ZOOM_PCT);
        let (lo, hi) = shown.fold((0.0f64, 1.0f64), |(lo, hi), (g, c)| (lo.min(g - c), hi.max(g + c)));
        let pad = 0.08 * (hi - lo);
        let (lo, hi) = (lo - pad, hi + pad);
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .margin_right(30)
            .x_label_area_size(45)
            .y_label_area_size(8)
            .build_cartesian_2d(lo..hi, (0..n.saturating_sub(1)).into_segmented())
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .y_label_formatter(&|_| String::new())
            .x_desc(self.gap_desc)
            .label_style((f, 15))
            .axis_desc_style((f, 17))
            .light_line_style(RGBColor(240, 240, 240))
            .draw()
            .map_err(err)?;
        let zero = [(0.0, SegmentValue::Exact(0)), (0.0, SegmentValue::Exact(n))];
        chart.draw_series(DashedLineSeries::new(zero, 5, 4, RGBColor(120, 120, 120).stroke_width(1))).map_err(err)?;
        let right = TextStyle::from((f, 15).into_font()).pos(Pos::new(HPos::Right, VPos::Center));
        let beside = TextStyle::from((f, 14).into_font()).pos(Pos::new(HPos::Left, VPos::Bottom));
        for (i, b) in self.bars.iter().enumerate() {
            let (Some(g), s) = (b.gap_pct, self.segment(i)) else { continue };
            let (c, y) = (colour(i), SegmentValue::CenterOf(s));
            if g > hi {
                // Off the axis: its value at the edge.
                let text = EmptyElement::at((hi, y)) + Text::new(format!("{g:.2}% >"), (-4, 0), right.clone());
                chart.draw_series(std::iter::once(text)).map_err(err)?;
                continue;
            }
            let whisker = [(g - b.gap_ci_pct, y.clone()), (g + b.gap_ci_pct, y.clone())];
            chart.draw_series(std::iter::once(PathElement::new(whisker, c.stroke_width(2)))).map_err(err)?;
            let dot = EmptyElement::at((g, y))
                + Circle::new((0, 0), 6, c.filled())
                + Text::new(format!("{g:.2}%"), (6, -6), beside.clone());
            chart.draw_series(std::iter::once(dot)).map_err(err)?;
        }
        Ok(())
    }
}

/// Every method's average sum-rate over `flights` beside its gap to the
/// reference (`gap_desc` names the gap's axis; no gap panel where no row
/// has a gap), with the certified `bound` where there is one.
pub fn comparison(
    bars: &[Bar],
    bound: Option<f64>,
    flights: usize,
    gap_desc: &str,
    st: Style,
) -> Result<Figure, FigureError> {
    let title = format!("Average sum-rate over {flights} flights (95% CI)");
    let rows = bars.len().max(1) as u32;
    let size = match st {
        Style::Screen => (1400, 110 + 62 * rows),
        Style::Paper => (1008, 70 + 40 * rows),
    };
    Ok(Figure { style: st, ..render(size, &Comparison { bars, bound, title, gap_desc, st })? })
}
