//! A building map (docs/model.md 14): a raster of heights above ground, and
//! the line-of-sight decision between an ABS at (x, y, h) and a ground user
//! by marching the segment through the raster.
//!
//! **Raster.** `rows x cols` pixels of side `pixel_m`, row-major, row 0 the
//! southmost: pixel (r, c) covers x in [x0 + c p, x0 + (c + 1) p) and y in
//! [y0 + r p, y0 + (r + 1) p), where (x0, y0) is the map's south-west corner
//! (`[channel] map_origin_m`). Read from a NumPy `.npy` file (2-D,
//! little-endian float64 or float32, C order), what `numpy.save` writes.
//!
//! **Line of sight.** The buildings are the prisms pixel x [0, H(pixel)];
//! the link is blocked when the segment passes through their interior:
//! some point of it is strictly below the roof of every pixel whose closed
//! square holds it. A segment that touches a roof edge or a wall, or runs
//! along a wall, is line of sight. [`HeightMap::line_of_sight`] visits the
//! pixels the segment crosses in order (a digital differential analyser on
//! exact crossing parameters: where it meets a pixel corner it steps
//! diagonally, so pixels touched at one point only are not visited); in a
//! pixel the segment's height is linear, so it is blocked there if and only
//! if the lower of its heights at entry and exit is below the roof. A
//! segment lying on a pixel boundary line is tested against the lower of
//! the two pixels beside it.

use std::sync::Arc;

mod model;
pub(crate) use model::MODEL;
pub use model::MODEL_NAME;

/// A height raster over the area.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightMap {
    /// South-west corner [x0, y0], metres.
    pub origin_m: [f64; 2],
    /// Side of a pixel, metres.
    pub pixel_m: f64,
    /// Rows (south to north).
    pub rows: usize,
    /// Columns (west to east).
    pub cols: usize,
    /// Heights above ground, metres, `[r * cols + c]`.
    pub heights_m: Vec<f64>,
}

/// What is wrong with a map file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MapError {
    /// Not a `.npy` file or one this reader does not take.
    #[error("not a NumPy .npy file of a 2-D float64 or float32 array in C order: {0}")]
    Format(String),
    /// Fewer bytes than the header's shape needs.
    #[error("truncated: the header's shape {rows} x {cols} needs {need} bytes of data, the file has {have}")]
    Truncated {
        /// Rows in the header.
        rows: usize,
        /// Columns in the header.
        cols: usize,
        /// Bytes the data need.
        need: usize,
        /// Bytes there are.
        have: usize,
    },
    /// A height that is NaN, infinite or negative.
    #[error("pixel (row {row}, column {col}) has height {value}; heights must be finite and >= 0")]
    Height {
        /// Its row.
        row: usize,
        /// Its column.
        col: usize,
        /// Its value.
        value: f64,
    },
}

impl HeightMap {
    /// Parses a `.npy` file's bytes as a map with its corner and pixel size.
    pub fn from_npy(bytes: &[u8], origin_m: [f64; 2], pixel_m: f64) -> Result<Self, MapError> {
        let fmt = |s: &str| MapError::Format(s.to_string());
        if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
            return Err(fmt("no \\x93NUMPY magic"));
        }
        let (header_len, start) = match bytes[6] {
            1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
            2 | 3 if bytes.len() >= 12 => (u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize, 12),
            v => return Err(MapError::Format(format!("format version {v}"))),
        };
        let header = bytes.get(start..start + header_len).ok_or_else(|| fmt("the header is cut short"))?;
        let header = std::str::from_utf8(header).map_err(|_| fmt("the header is not text"))?;
        let value_of = |key: &str| -> Option<&str> {
            let at = header.find(&format!("'{key}':"))? + key.len() + 3;
            Some(header[at..].trim_start())
        };
        let descr = value_of("descr").ok_or_else(|| fmt("no 'descr'"))?;
        let width = if descr.starts_with("'<f8'") {
            8
        } else if descr.starts_with("'<f4'") {
            4
        } else {
            return Err(MapError::Format(format!("dtype {}", descr.split(',').next().unwrap_or(descr))));
        };
        if !value_of("fortran_order").is_some_and(|v| v.starts_with("False")) {
            return Err(fmt("fortran_order is not False"));
        }
        let shape = value_of("shape").ok_or_else(|| fmt("no 'shape'"))?;
        let inner = shape
            .strip_prefix('(')
            .and_then(|s| s.split(')').next())
            .ok_or_else(|| fmt("a shape that is not a tuple"))?;
        let dims: Vec<usize> = inner
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(str::parse)
            .collect::<Result<_, _>>()
            .map_err(|_| fmt("a shape that is not integers"))?;
        let [rows, cols] = dims[..] else {
            return Err(MapError::Format(format!("{} dimensions; a map has 2", dims.len())));
        };
        if rows == 0 || cols == 0 {
            return Err(fmt("an empty array"));
        }
        let data = &bytes[start + header_len..];
        let need = rows.checked_mul(cols).and_then(|n| n.checked_mul(width)).ok_or_else(|| fmt("a shape too large"))?;
        if data.len() < need {
            return Err(MapError::Truncated { rows, cols, need, have: data.len() });
        }
        let heights_m: Vec<f64> = data[..need]
            .chunks_exact(width)
            .map(|b| match width {
                8 => f64::from_le_bytes(b.try_into().expect("8 bytes")),
                _ => f64::from(f32::from_le_bytes(b.try_into().expect("4 bytes"))),
            })
            .collect();
        if let Some((i, &value)) = heights_m.iter().enumerate().find(|(_, h)| !(h.is_finite() && **h >= 0.0)) {
            return Err(MapError::Height { row: i / cols, col: i % cols, value });
        }
        Ok(Self { origin_m, pixel_m, rows, cols, heights_m })
    }

    /// The map as `.npy` bytes (float64, C order): what [`Self::from_npy`] reads.
    pub fn to_npy(&self) -> Vec<u8> {
        let mut header =
            format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({}, {}), }}", self.rows, self.cols);
        while (10 + header.len() + 1) % 64 != 0 {
            header.push(' ');
        }
        header.push('\n');
        let mut out = b"\x93NUMPY\x01\x00".to_vec();
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        for h in &self.heights_m {
            out.extend_from_slice(&h.to_le_bytes());
        }
        out
    }

    /// The north-east corner, metres.
    pub fn far_corner_m(&self) -> [f64; 2] {
        [self.origin_m[0] + self.cols as f64 * self.pixel_m, self.origin_m[1] + self.rows as f64 * self.pixel_m]
    }

    /// Whether the map covers the rectangle [x_min, x_max] x [y_min, y_max].
    pub fn covers(&self, x_min: f64, y_min: f64, x_max: f64, y_max: f64) -> bool {
        let far = self.far_corner_m();
        x_min >= self.origin_m[0] && y_min >= self.origin_m[1] && x_max <= far[0] && y_max <= far[1]
    }

    /// The height of the building at a ground position (0 outside the map).
    pub fn height_at(&self, p: [f64; 2]) -> f64 {
        let (u, v) = ((p[0] - self.origin_m[0]) / self.pixel_m, (p[1] - self.origin_m[1]) / self.pixel_m);
        self.pixel(u.floor() as i64, v.floor() as i64)
    }

    /// Height of pixel (column `c`, row `r`); 0 outside the map.
    #[inline]
    fn pixel(&self, c: i64, r: i64) -> f64 {
        if c < 0 || r < 0 || c >= self.cols as i64 || r >= self.rows as i64 {
            0.0
        } else {
            self.heights_m[r as usize * self.cols + c as usize]
        }
    }

    /// Whether a transmitter `height_m` above `from` sees a user on the
    /// ground at `to`: [`Self::line_of_sight`] of that link.
    #[inline]
    pub fn sees(&self, from: [f64; 2], height_m: f64, to: [f64; 2]) -> bool {
        self.line_of_sight([from[0], from[1], height_m], [to[0], to[1], 0.0])
    }

    /// Whether the segment from `a` to `b` (x, y, height, metres) clears
    /// every building (see the module's rule).
    pub fn line_of_sight(&self, a: [f64; 3], b: [f64; 3]) -> bool {
        self.line_of_sight_in(None, a, b)
    }

    /// [`Self::line_of_sight`], skipping with `blocks` (of this map) every
    /// block of pixels the segment passes above: the same decision.
    pub fn line_of_sight_in(&self, blocks: Option<&Blocks>, a: [f64; 3], b: [f64; 3]) -> bool {
        // The march starts at the lower end: the buildings that block a link
        // stand mostly near its ground end, and the decision is the
        // segment's, whichever end it starts from. From there on the
        // segment does not descend, so its lowest point over a stretch is
        // the stretch's start.
        let (a, b) = if b[2] < a[2] { (b, a) } else { (a, b) };
        let to_px = |p: [f64; 3]| ((p[0] - self.origin_m[0]) / self.pixel_m, (p[1] - self.origin_m[1]) / self.pixel_m);
        let ((u0, v0), (u1, v1)) = (to_px(a), to_px(b));
        let (du, dv, dz) = (u1 - u0, v1 - v0, b[2] - a[2]);
        if du == 0.0 && dv == 0.0 {
            // Straight up: the lowest roof among the pixels whose closed
            // squares hold the point.
            let cols = if u0.fract() == 0.0 { [u0 as i64 - 1, u0 as i64] } else { [u0.floor() as i64; 2] };
            let rows = if v0.fract() == 0.0 { [v0 as i64 - 1, v0 as i64] } else { [v0.floor() as i64; 2] };
            let roof = cols
                .iter()
                .flat_map(|&c| rows.iter().map(move |&r| (c, r)))
                .map(|(c, r)| self.pixel(c, r))
                .fold(f64::INFINITY, f64::min);
            return a[2].min(b[2]) >= roof;
        }
        // On a boundary line: the lower of the pixels on either side.
        if du == 0.0 && u0.fract() == 0.0 || dv == 0.0 && v0.fract() == 0.0 {
            return self.along_boundary(u0, v0, du, dv, a[2], dz);
        }
        // A start strictly inside a pixel, below its roof: the march's first
        // stretch lies in that pixel, has a length and starts below the
        // roof, so the link is blocked (a user inside a building's
        // footprint), decided without the march.
        let (c0, r0) = (floor_i64(u0), floor_i64(v0));
        if c0 as f64 != u0 && r0 as f64 != v0 && a[2] < self.pixel(c0, r0) {
            return false;
        }
        let seg = Segment::new(u0, v0, u1, v1, a[2], dz);
        match blocks {
            None => seg.fine(self, 0.0, 1.0) != Fine::Blocked,
            Some(b) => seg.by_blocks(self, b),
        }
    }

    /// A segment on a column (du = 0, u0 whole) or row (dv = 0, v0 whole)
    /// boundary, not vertical: blocked where it is below both pixels beside it.
    fn along_boundary(&self, u0: f64, v0: f64, du: f64, dv: f64, z0: f64, dz: f64) -> bool {
        let on_column = du == 0.0 && u0.fract() == 0.0;
        let (p0, d, line) = if on_column { (v0, dv, u0 as i64) } else { (u0, du, v0 as i64) };
        let height = |cell: i64| {
            let (a, b) = if on_column {
                (self.pixel(line - 1, cell), self.pixel(line, cell))
            } else {
                (self.pixel(cell, line - 1), self.pixel(cell, line))
            };
            a.min(b)
        };
        let (lo, hi) = if d > 0.0 { (p0, p0 + d) } else { (p0 + d, p0) };
        let mut cell = lo.floor() as i64;
        while (cell as f64) < hi {
            let (s, e) = ((cell as f64).max(lo), ((cell + 1) as f64).min(hi));
            let (ts, te) = ((s - p0) / d, (e - p0) / d);
            if e > s && (z0 + ts * dz).min(z0 + te * dz) < height(cell) {
                return false;
            }
            cell += 1;
        }
        true
    }
}

/// Side of a block of [`Blocks`], pixels (8).
const BLOCK: i64 = 8;

/// The highest roof of every 8 x 8 block of a map's pixels
/// (block (0, 0) holds pixels 0..BLOCK of row and column): the march skips a
/// block its segment passes above. A block's pixels lie inside it, so the
/// segment's stretch over each of them lies inside its stretch over the
/// block, and its height along a stretch is linear: where the lower of its
/// heights at the block's entry and exit is at least the block's highest
/// roof, no pixel of the block blocks it (the module's rule), and the
/// decision is the pixel march's.
#[derive(Debug, Clone, PartialEq)]
pub struct Blocks {
    rows: i64,
    cols: i64,
    max: Vec<f64>,
}

impl Blocks {
    /// The blocks of `map`.
    pub fn of(map: &HeightMap) -> Self {
        let (rows, cols) = ((map.rows as i64 + BLOCK - 1) / BLOCK, (map.cols as i64 + BLOCK - 1) / BLOCK);
        let mut max = vec![0.0f64; (rows * cols) as usize];
        for r in 0..map.rows {
            for c in 0..map.cols {
                let i = (r as i64 / BLOCK * cols + c as i64 / BLOCK) as usize;
                max[i] = max[i].max(map.heights_m[r * map.cols + c]);
            }
        }
        Self { rows, cols, max }
    }

    /// The highest roof of block (column `c`, row `r`); 0 outside the map.
    #[inline]
    fn at(&self, c: i64, r: i64) -> f64 {
        if c < 0 || r < 0 || c >= self.cols || r >= self.rows { 0.0 } else { self.max[(r * self.cols + c) as usize] }
    }
}

/// A segment in pixel units, not vertical and not on a boundary line: from
/// (u0, v0) at height z0 to (u1, v1) at z0 + dz, dz >= 0 (its height along
/// a stretch is lowest at the stretch's start).
struct Segment {
    /// Start (u0, v0).
    p0: [f64; 2],
    /// Change (du, dv).
    d: [f64; 2],
    z0: f64,
    dz: f64,
    /// The direction along each axis, +1 or -1.
    step: [i64; 2],
    /// What a cell's index adds to give the boundary the segment leaves it
    /// by, along each axis: 1 moving up, 0 down.
    off: [i64; 2],
    end: [i64; 2],
}

/// `x.floor() as i64` without a call into libm (the baseline x86-64 target
/// has no rounding instruction): the truncation, one less where it rounded
/// up. Equal for every |x| < 2^63.
#[inline]
fn floor_i64(x: f64) -> i64 {
    let i = x as i64;
    if (i as f64) > x { i - 1 } else { i }
}

/// How a stretch of a segment's march ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Fine {
    /// A pixel blocks it.
    Blocked,
    /// Clear to the stretch's end.
    Clear,
    /// Clear to the segment's end.
    Done,
}

impl Segment {
    fn new(u0: f64, v0: f64, u1: f64, v1: f64, z0: f64, dz: f64) -> Self {
        debug_assert!(dz >= 0.0, "the march starts at the lower end");
        let (du, dv) = (u1 - u0, v1 - v0);
        let step = [if du > 0.0 { 1 } else { -1 }, if dv > 0.0 { 1 } else { -1 }];
        let off = [i64::from(du > 0.0), i64::from(dv > 0.0)];
        Self { p0: [u0, v0], d: [du, dv], z0, dz, step, off, end: [floor_i64(u1), floor_i64(v1)] }
    }

    #[inline]
    fn z(&self, t: f64) -> f64 {
        self.z0 + t * self.dz
    }

    /// The parameter at which the segment leaves cell `cell` of axis `k`
    /// (0: columns, 1: rows), in its direction (infinite if it does not
    /// move along the axis).
    #[inline]
    fn exit(&self, k: usize, cell: i64) -> f64 {
        if self.d[k] == 0.0 { f64::INFINITY } else { ((cell + self.off[k]) as f64 - self.p0[k]) / self.d[k] }
    }

    /// The cell of axis `k` the march is in from parameter `t` on (the one
    /// it entered at or before t and leaves after it), and the parameter at
    /// which it leaves that cell.
    fn cell_at(&self, k: usize, t: f64) -> (i64, f64) {
        let (p0, d) = (self.p0[k], self.d[k]);
        let start = floor_i64(p0);
        if d == 0.0 || t == 0.0 {
            return (start, self.exit(k, start));
        }
        let mut c = floor_i64(p0 + t * d);
        let mut out = self.exit(k, c);
        while out <= t {
            c += self.step[k];
            out = self.exit(k, c);
        }
        while c != start {
            let before = self.exit(k, c - self.step[k]);
            if before <= t {
                break;
            }
            (c, out) = (c - self.step[k], before);
        }
        (c, out)
    }

    /// The pixel march over the stretch [t0, t1] (t0 a crossing of the
    /// march or 0): the pixels the segment crosses there, in order (a
    /// digital differential analyser on exact crossing parameters, stepping
    /// diagonally through a pixel corner).
    fn fine(&self, map: &HeightMap, t0: f64, t1: f64) -> Fine {
        let ((mut c, mut t_c), (mut r, mut t_r)) = (self.cell_at(0, t0), self.cell_at(1, t0));
        let mut t_in = t0;
        loop {
            let t_out = t_c.min(t_r).min(1.0);
            if t_out > t_in && self.z(t_in) < map.pixel(c, r) {
                return Fine::Blocked;
            }
            if t_out >= 1.0 || (c == self.end[0] && r == self.end[1]) {
                return Fine::Done;
            }
            if t_out >= t1 {
                return Fine::Clear;
            }
            t_in = t_out;
            if t_c == t_r {
                (c, r) = (c + self.step[0], r + self.step[1]);
                (t_c, t_r) = (self.exit(0, c), self.exit(1, r));
            } else if t_c < t_r {
                c += self.step[0];
                t_c = self.exit(0, c);
            } else {
                r += self.step[1];
                t_r = self.exit(1, r);
            }
        }
    }

    /// The parameter at which the segment leaves block `b` of axis `k`.
    #[inline]
    fn block_exit(&self, k: usize, b: i64) -> f64 {
        self.exit(k, if self.step[k] > 0 { b * BLOCK + BLOCK - 1 } else { b * BLOCK })
    }

    /// The march block by block: a block the segment passes above is
    /// skipped, the pixels of the others marched ([`Blocks`]).
    fn by_blocks(&self, map: &HeightMap, blocks: &Blocks) -> bool {
        let (mut bc, mut br) = (floor_i64(self.p0[0]).div_euclid(BLOCK), floor_i64(self.p0[1]).div_euclid(BLOCK));
        let end = [self.end[0].div_euclid(BLOCK), self.end[1].div_euclid(BLOCK)];
        let (mut t_c, mut t_r) = (self.block_exit(0, bc), self.block_exit(1, br));
        let mut t_in = 0.0;
        loop {
            let t_out = t_c.min(t_r).min(1.0);
            if t_out > t_in && self.z(t_in) < blocks.at(bc, br) {
                match self.fine(map, t_in, t_out) {
                    Fine::Blocked => return false,
                    Fine::Done => return true,
                    Fine::Clear => {}
                }
            }
            if t_out >= 1.0 || (bc == end[0] && br == end[1]) {
                return true;
            }
            t_in = t_out;
            if t_c == t_r {
                (bc, br) = (bc + self.step[0], br + self.step[1]);
                (t_c, t_r) = (self.block_exit(0, bc), self.block_exit(1, br));
            } else if t_c < t_r {
                bc += self.step[0];
                t_c = self.block_exit(0, bc);
            } else {
                br += self.step[1];
                t_r = self.block_exit(1, br);
            }
        }
    }
}

/// The map channel: line of sight from the map, then the LoS or NLoS path
/// loss of `losses` (`[channel] map_losses`).
#[derive(Debug, Clone, PartialEq)]
pub struct MapChannel {
    /// The buildings.
    pub map: Arc<HeightMap>,
    /// The losses of LoS and NLoS links.
    pub losses: LinkLosses,
    /// The map's blocks, for the march.
    blocks: Arc<Blocks>,
}

/// What a map's LoS and NLoS links lose (`[channel] map_losses`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LinkLosses {
    /// Free space times eta_los or eta_nlos (the paper's excess losses).
    Excess(super::AlHourani),
    /// A TR 36.777 model's LoS or NLoS path loss (Table B-2), no shadowing.
    Aerial(super::Aerial),
}

impl LinkLosses {
    /// The model whose LoS and NLoS path losses the links take.
    fn channel(&self) -> &dyn super::PathLoss {
        match self {
            Self::Excess(m) => m,
            Self::Aerial(m) => m,
        }
    }
}

impl MapChannel {
    /// The channel of `map` with `losses`.
    pub fn new(map: Arc<HeightMap>, losses: LinkLosses) -> Self {
        let blocks = Arc::new(Blocks::of(&map));
        Self { map, losses, blocks }
    }

    /// Whether a transmitter `height_m` above `from` sees a user on the
    /// ground at `to` ([`HeightMap::sees`], by blocks).
    #[inline]
    pub fn sees(&self, from: [f64; 2], height_m: f64, to: [f64; 2]) -> bool {
        self.map.line_of_sight_in(Some(&self.blocks), [from[0], from[1], height_m], [to[0], to[1], 0.0])
    }

    /// Path loss (linear) of the link from (`from`, `height_m`) to a ground
    /// user at `to`: the LoS loss if the map gives line of sight, else the
    /// NLoS loss.
    pub fn path_loss(&self, from: [f64; 2], height_m: f64, to: [f64; 2]) -> f64 {
        let horizontal = super::horizontal_m(from, to);
        let losses = self.losses.channel();
        if self.sees(from, height_m, to) {
            losses.path_loss_los(height_m, horizontal)
        } else {
            losses.path_loss_nlos(height_m, horizontal)
        }
    }
}

#[cfg(test)]
mod tests;
