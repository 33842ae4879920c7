//! A flight's map as RGB pixels, drawn without the `figures` feature (no
//! fonts, no plotters): the area, its cells, the users, the GBS, each
//! ABS's trail, its end place and where it is now. What the Python
//! environments' `render()` returns; the GIF and the figures draw the
//! same map with captions ([`crate::report`]'s `figures`).

use crate::scenario::Scenario;

/// The colour of ABS j (or series j), as the figures draw it.
pub fn colour(j: usize) -> [u8; 3] {
    PALETTE[j % PALETTE.len()]
}

/// The colours of the ABSs, in order (matplotlib's "tab10").
pub const PALETTE: [[u8; 3]; 10] = [
    [31, 119, 180],
    [214, 39, 40],
    [44, 160, 44],
    [255, 127, 14],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
    [188, 189, 34],
    [23, 190, 207],
];

const WHITE: [u8; 3] = [255, 255, 255];
const CELL_LINE: [u8; 3] = [232, 232, 232];
const BORDER: [u8; 3] = [150, 150, 150];
const USER: [u8; 3] = [110, 110, 110];
const GBS: [u8; 3] = [0, 0, 0];

/// An RGB image, row-major, row 0 at the top.
struct Canvas {
    side: usize,
    rgb: Vec<u8>,
}

impl Canvas {
    fn new(side: usize) -> Self {
        Canvas { side, rgb: WHITE.repeat(side * side) }
    }

    fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
        let s = self.side as i64;
        if (0..s).contains(&x) && (0..s).contains(&y) {
            let i = 3 * (y as usize * self.side + x as usize);
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    /// The square of half-side `r` around (x, y), filled.
    fn square(&mut self, (x, y): (i64, i64), r: i64, c: [u8; 3]) {
        for dy in -r..=r {
            for dx in -r..=r {
                self.put(x + dx, y + dy, c);
            }
        }
    }

    /// The disc of radius `r` around (x, y), filled (`ring`: its outline
    /// of width 2 only).
    fn disc(&mut self, (x, y): (i64, i64), r: i64, c: [u8; 3], ring: bool) {
        for dy in -r..=r {
            for dx in -r..=r {
                let d2 = dx * dx + dy * dy;
                if d2 <= r * r && (!ring || d2 >= (r - 2).max(0).pow(2)) {
                    self.put(x + dx, y + dy, c);
                }
            }
        }
    }

    /// The segment from `a` to `b`, `width` pixels wide (Bresenham's walk,
    /// a square brush at every pixel).
    fn line(&mut self, a: (i64, i64), b: (i64, i64), width: i64, c: [u8; 3]) {
        let (dx, dy) = ((b.0 - a.0).abs(), -(b.1 - a.1).abs());
        let (sx, sy) = ((b.0 - a.0).signum(), (b.1 - a.1).signum());
        let (mut x, mut y, mut err) = (a.0, a.1, dx + dy);
        let r = (width - 1) / 2;
        loop {
            self.square((x, y), r, c);
            if (x, y) == b {
                break;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
        }
    }
}

/// The map of a flight as RGB bytes, `side` x `side` pixels, row-major:
/// the area with its cells, the users at `users`, the GBS, each ABS's
/// trail `trails[j]` (points in metres), its end place (a ring) and its
/// place now `now[j]` (a disc), in the colour of [`colour`].
pub fn flight_map_rgb(
    sc: &Scenario,
    trails: &[Vec<[f64; 2]>],
    now: &[[f64; 2]],
    users: &[[f64; 2]],
    side: u32,
) -> Vec<u8> {
    let side = side.max(16) as usize;
    let mut canvas = Canvas::new(side);
    let a = &sc.config.area;
    let margin = (side as f64 * 0.04).round();
    let span = (a.x_max - a.x_min).max(a.y_max - a.y_min);
    let scale = (side as f64 - 2.0 * margin) / span;
    let px = |p: [f64; 2]| -> (i64, i64) {
        let x = margin + (p[0] - a.x_min) * scale;
        let y = side as f64 - margin - (p[1] - a.y_min) * scale;
        (x.round() as i64, y.round() as i64)
    };
    let (lo, hi) = (px([a.x_min, a.y_min]), px([a.x_max, a.y_max]));
    // The cells' lines (where they are at least 4 pixels apart), then the
    // border.
    let m = sc.grid.m;
    if (hi.0 - lo.0) as usize >= 4 * m {
        for i in 1..m {
            let f = i as f64 / m as f64;
            let x = px([a.x_min + f * (a.x_max - a.x_min), a.y_min]).0;
            let y = px([a.x_min, a.y_min + f * (a.y_max - a.y_min)]).1;
            canvas.line((x, lo.1), (x, hi.1), 1, CELL_LINE);
            canvas.line((lo.0, y), (hi.0, y), 1, CELL_LINE);
        }
    }
    for (p, q) in [(lo, (hi.0, lo.1)), ((hi.0, lo.1), hi), (hi, (lo.0, hi.1)), ((lo.0, hi.1), lo)] {
        canvas.line(p, q, 1, BORDER);
    }
    let dot = (side as i64 / 256).max(1);
    for &u in users {
        canvas.square(px(u), dot, USER);
    }
    if let Some(g) = &sc.gbs {
        canvas.square(px(g.position), 2 * dot + 1, GBS);
    }
    let width = (side as i64 / 170).max(2);
    let r = (side as i64 / 60).max(3);
    for (j, trail) in trails.iter().enumerate() {
        let c = colour(j);
        canvas.disc(px(sc.grid.centre(sc.end[j])), r, c, true);
        for w in trail.windows(2) {
            canvas.line(px(w[0]), px(w[1]), width, c);
        }
    }
    for (j, &p) in now.iter().enumerate() {
        canvas.disc(px(p), r, colour(j), false);
    }
    canvas.rgb
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pixel (x, y) of an image of `side` pixels a side.
    fn at(rgb: &[u8], side: usize, (x, y): (i64, i64)) -> [u8; 3] {
        let i = 3 * (y as usize * side + x as usize);
        [rgb[i], rgb[i + 1], rgb[i + 2]]
    }

    #[test]
    fn the_map_puts_each_abs_and_its_trail_where_they_are() {
        let sc = crate::config::tiny().validate().unwrap();
        let side = 200;
        let a = &sc.config.area;
        let start: Vec<[f64; 2]> = sc.start.iter().map(|&c| sc.grid.centre(c)).collect();
        let mid = [(a.x_min + a.x_max) / 2.0, (a.y_min + a.y_max) / 2.0];
        let trails = vec![vec![start[0], mid], vec![start[1]]];
        let rgb = flight_map_rgb(&sc, &trails, &[mid, start[1]], &sc.users, side);
        assert_eq!(rgb.len(), 3 * 200 * 200);
        // The pixel arithmetic, computed here: 8 px of margin, the span
        // over 184 px, y up.
        let span = (a.x_max - a.x_min).max(a.y_max - a.y_min);
        let px = |p: [f64; 2]| {
            let s = 184.0 / span;
            ((8.0 + (p[0] - a.x_min) * s).round() as i64, (192.0 - (p[1] - a.y_min) * s).round() as i64)
        };
        assert_eq!(at(&rgb, side as usize, px(mid)), colour(0));
        assert_eq!(at(&rgb, side as usize, px(start[1])), colour(1));
        // Halfway along ABS 0's trail, its colour; a corner of the
        // picture, white.
        let half = [(start[0][0] + mid[0]) / 2.0, (start[0][1] + mid[1]) / 2.0];
        assert_eq!(at(&rgb, side as usize, px(half)), colour(0));
        assert_eq!(at(&rgb, side as usize, (1, 1)), WHITE);
        // Every user is drawn where no ABS covers it.
        let users = sc.users.iter().filter(|&&u| at(&rgb, side as usize, px(u)) == USER).count();
        assert!(users >= 1, "no user drawn");
    }
}
