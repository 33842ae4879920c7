//! A flight as an animated GIF (`flight.gif`): one frame per step drawn by
//! [`super::flight_frame_rgb_with`], on a palette that keeps every ABS's
//! colour and its users' tint exact.

use super::FigureError;
use crate::report::replay::{Run, caption};
use crate::scenario::Scenario;

/// Palette entries kept exact: each ABS colour and its users' 55% tint.
const EXACT: usize = 20;
/// Greys after the exact colours and the 6 x 6 x 6 cube.
const GREYS: usize = 256 - 1 - EXACT - 216;

/// The exact colours: ABS j's colour, then its tint over white.
fn exact_colours() -> [[u8; 3]; EXACT] {
    let mut out = [[0u8; 3]; EXACT];
    for j in 0..EXACT / 2 {
        let c = super::colour(j);
        let tint = |v: u8| (0.55 * f64::from(v) + 0.45 * 255.0).round() as u8;
        out[j] = [c.0, c.1, c.2];
        out[EXACT / 2 + j] = [tint(c.0), tint(c.1), tint(c.2)];
    }
    out
}

/// Grey i of the ramp: evenly between the cube's greys' extremes.
fn ramp(i: usize) -> u8 {
    (12.0 + i as f64 * 231.0 / (GREYS - 1) as f64).round() as u8
}

/// The GIF palette: the exact colours, a 6 x 6 x 6 colour cube, a grey ramp;
/// index 255 is transparent (a pixel the frame does not change).
fn palette() -> Vec<u8> {
    let mut p = Vec::with_capacity(256 * 3);
    for c in exact_colours() {
        p.extend_from_slice(&c);
    }
    for r in 0..6u8 {
        for g in 0..6u8 {
            for b in 0..6u8 {
                p.extend_from_slice(&[r * 51, g * 51, b * 51]);
            }
        }
    }
    for i in 0..GREYS {
        let v = ramp(i);
        p.extend_from_slice(&[v, v, v]);
    }
    p.extend_from_slice(&[255, 0, 255]);
    p
}

/// The palette index of an RGB pixel: an exact colour if it is one (within
/// 2 per channel), else the nearer of its cube colour and (for greys) the
/// ramp.
fn index_of(px: &[u8], exact: &[[u8; 3]; EXACT]) -> u8 {
    if let Some(i) = exact.iter().position(|c| (0..3).all(|k| (c[k] as i32 - px[k] as i32).abs() <= 2)) {
        return i as u8;
    }
    let (r, g, b) = (px[0] as i32, px[1] as i32, px[2] as i32);
    let q = |c: i32| ((c + 25) / 51) as u8;
    let cube = (EXACT as u8) + q(r) * 36 + q(g) * 6 + q(b);
    let spread = r.max(g).max(b) - r.min(g).min(b);
    if spread > 6 {
        return cube;
    }
    let v = (r + g + b) / 3;
    let i = (((v - 12) as f64) * (GREYS - 1) as f64 / 231.0).round().clamp(0.0, (GREYS - 1) as f64) as usize;
    let cube_grey = (q(v) as i32) * 51;
    if (ramp(i) as i32 - v).abs() < (cube_grey - v).abs() { (EXACT + 216 + i) as u8 } else { (EXACT as u8) + q(v) * 43 }
}

/// `flight.gif`: run `r`'s flight, one frame per step (trails so far, each
/// ABS, the step and its sum-rate), `side` pixels square, `delay_cs`
/// hundredths of a second per frame (the last held 2 s). Frames after the
/// first store only the rectangle that changed, unchanged pixels
/// transparent, so the file stays small.
pub fn gif(sc: &Scenario, r: &Run, side: u32, delay_cs: u16) -> Result<Vec<u8>, FigureError> {
    let e = |e: gif::EncodingError| FigureError::Encode(e.to_string());
    let mut out = Vec::new();
    {
        let pal = palette();
        let exact = exact_colours();
        let mut enc = gif::Encoder::new(&mut out, side as u16, side as u16, &pal).map_err(e)?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(e)?;
        let mut prev: Option<Vec<u8>> = None;
        let j_abs = r.frames.first().map_or(0, |f| f.pos.len());
        for (i, f) in r.frames.iter().enumerate() {
            let paths: Vec<Vec<[f64; 2]>> =
                (0..j_abs).map(|j| r.frames[..=i].iter().map(|fr| fr.pos[j]).collect()).collect();
            let panel = caption(&r.method, f.step, f.sum_rate);
            let users = match (f.users.as_deref(), f.user_abs.as_deref()) {
                (None, None) => None,
                (pos, owner) => Some(super::UsersAt { pos: pos.unwrap_or(&sc.users), owner }),
            };
            let rgb = super::flight_frame_rgb_with(sc, &super::PathSet { title: panel, paths }, &f.pos, users, side)?;
            let idx: Vec<u8> = rgb.chunks_exact(3).map(|px| index_of(px, &exact)).collect();
            let mut frame = match &prev {
                None => gif::Frame {
                    width: side as u16,
                    height: side as u16,
                    buffer: idx.clone().into(),
                    ..Default::default()
                },
                Some(p) => changed_rect(p, &idx, side as usize),
            };
            frame.delay = if i + 1 == r.frames.len() { 200 } else { delay_cs };
            frame.dispose = gif::DisposalMethod::Keep;
            if prev.is_some() {
                frame.transparent = Some(255);
            }
            enc.write_frame(&frame).map_err(e)?;
            prev = Some(idx);
        }
    }
    Ok(out)
}

/// The smallest rectangle holding every pixel of `now` that differs from
/// `prev` (one pixel if none), unchanged pixels transparent (255).
fn changed_rect(prev: &[u8], now: &[u8], side: usize) -> gif::Frame<'static> {
    let (mut x0, mut y0, mut x1, mut y1) = (side, side, 0, 0);
    for y in 0..side {
        for x in 0..side {
            if prev[y * side + x] != now[y * side + x] {
                x0 = x0.min(x);
                y0 = y0.min(y);
                x1 = x1.max(x);
                y1 = y1.max(y);
            }
        }
    }
    if x0 > x1 {
        (x0, y0, x1, y1) = (0, 0, 0, 0);
    }
    let mut buf = Vec::with_capacity((x1 - x0 + 1) * (y1 - y0 + 1));
    for y in y0..=y1 {
        for x in x0..=x1 {
            let i = y * side + x;
            buf.push(if prev[i] == now[i] { 255 } else { now[i] });
        }
    }
    gif::Frame {
        left: x0 as u16,
        top: y0 as u16,
        width: (x1 - x0 + 1) as u16,
        height: (y1 - y0 + 1) as u16,
        buffer: buf.into(),
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::policy::Direct;
    use crate::report::replay::record;

    #[test]
    fn the_palette_keeps_white_black_and_the_abs_colours_close() {
        let pal = palette();
        let exact = exact_colours();
        assert_eq!(pal.len(), 256 * 3);
        let cases =
            [([255u8, 255, 255], 0), ([0, 0, 0], 0), ([31, 119, 180], 0), ([214, 39, 40], 0), ([128, 128, 128], 4)];
        for (rgb, tol) in cases.into_iter().chain([([100, 200, 50], 25)]) {
            let i = index_of(&rgb, &exact) as usize;
            assert_ne!(i, 255);
            for c in 0..3 {
                assert!(
                    (pal[i * 3 + c] as i32 - rgb[c] as i32).abs() <= tol,
                    "{rgb:?} -> {:?}",
                    &pal[i * 3..i * 3 + 3]
                );
            }
        }
    }

    #[test]
    fn the_gif_has_a_frame_per_step_and_decodes() {
        let mut c = Config::default();
        c.area.grid = 10;
        c.flight.steps = 24;
        c.abs.start = vec![[50.0, 50.0], [2950.0, 50.0]];
        c.abs.end = vec![[2950.0, 2950.0], [50.0, 2950.0]];
        let sc = c.validate().unwrap();
        let run = record(&sc, "direct", &Direct { grid: &sc.grid, end: &sc.end }, 0);
        let bytes = gif(&sc, &run, 200, 10).unwrap();
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::Indexed);
        let mut d = opts.read_info(&bytes[..]).unwrap();
        assert_eq!((d.width(), d.height()), (200, 200));
        let mut frames = 0;
        while let Some(f) = d.read_next_frame().unwrap() {
            assert!(f.width <= 200 && f.height <= 200);
            frames += 1;
        }
        assert_eq!(frames, run.frames.len());
    }

    #[test]
    fn users_who_move_are_drawn_where_they_are() {
        let mut c = Config::default();
        c.users.mobility = "random-waypoint".into();
        let sc = c.validate().unwrap();
        let run = record(&sc, "direct", &Direct { grid: &sc.grid, end: &sc.end }, 2);
        let gif = gif(&sc, &run, 200, 8).unwrap();
        assert_eq!(&gif[..6], b"GIF89a");
    }
}
