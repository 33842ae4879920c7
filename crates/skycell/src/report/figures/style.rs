//! How a figure is laid out: for a screen, or for a paper.

/// A figure's style. `Screen`: a title, sans-serif, sized for a page on a
/// screen. `Paper`: no title (the caption is the paper's), serif, sized for
/// a column of a two-column paper (3.5 in; several panels of a map or of
/// flight profiles span both columns, 7 in) at [`PAPER_DPI`], so that its
/// text is 7.5 to 8.5 pt there; `skycell` writes a PDF beside its PNG and
/// SVG.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Style {
    /// For a screen (the default).
    #[default]
    Screen,
    /// For a paper.
    Paper,
}

/// Pixels per inch of a paper-style figure's canvas: a one-column figure
/// is 504 px, 3.5 in.
pub const PAPER_DPI: f32 = 144.0;

impl Style {
    /// The font family of every text.
    pub fn family(self) -> &'static str {
        match self {
            Style::Screen => "sans-serif",
            Style::Paper => "serif",
        }
    }

    /// Whether the figure carries its title.
    pub fn titled(self) -> bool {
        self == Style::Screen
    }

    /// A figure's title as drawn: none in a paper (its caption says it).
    pub fn title(self, title: &str) -> &str {
        if self.titled() { title } else { "" }
    }

    /// The canvas of a single chart, px.
    pub fn chart(self) -> (u32, u32) {
        match self {
            Style::Screen => (960, 540),
            Style::Paper => (504, 336),
        }
    }

    /// The side of one panel of a map of `n` panels, px, and the panels
    /// per row.
    pub fn map_panel(self, n: usize) -> (u32, usize) {
        let cols = match (self, n) {
            (_, 0 | 1) => 1,
            (Style::Paper, 2..=4) => 2,
            _ => (n as f64).sqrt().ceil() as usize,
        };
        let side = match (self, n) {
            (Style::Screen, 0 | 1) => 820,
            (Style::Screen, _) => 520,
            (Style::Paper, 0 | 1) => 504,
            (Style::Paper, _) => 1008 / cols as u32,
        };
        (side, cols)
    }
}
