//! Paper-style figures beside their SVG: a PDF (vector, text as text) and
//! a 300 dpi PNG, both from the SVG, with the library's embedded fonts.

use anyhow::anyhow;
use skycell::report::figures::{PAPER_DPI, SANS_TTF, SERIF_TTF};
use svg2pdf::usvg;

/// The PNG's resolution, dots per inch.
pub const PNG_DPI: f32 = 300.0;

/// The SVG parsed with the embedded fonts as its sans-serif and serif.
fn tree(svg: &str) -> anyhow::Result<usvg::Tree> {
    let mut opt = usvg::Options::default();
    let db = opt.fontdb_mut();
    db.load_font_data(SANS_TTF.to_vec());
    db.load_font_data(SERIF_TTF.to_vec());
    db.set_sans_serif_family("DejaVu Sans");
    db.set_serif_family("DejaVu Serif");
    usvg::Tree::from_str(svg, &opt).map_err(|e| anyhow!("figure SVG: {e}"))
}

/// The figure as a PDF page of its size at [`PAPER_DPI`].
pub fn pdf(svg: &str) -> anyhow::Result<Vec<u8>> {
    let page = svg2pdf::PageOptions { dpi: PAPER_DPI };
    svg2pdf::to_pdf(&tree(svg)?, svg2pdf::ConversionOptions::default(), page).map_err(|e| anyhow!("figure PDF: {e:?}"))
}

/// The figure as an RGB PNG at [`PNG_DPI`].
pub fn png(svg: &str) -> anyhow::Result<Vec<u8>> {
    let tree = tree(svg)?;
    let scale = PNG_DPI / PAPER_DPI;
    let size = tree.size().to_int_size().scale_by(scale).ok_or_else(|| anyhow!("figure: empty"))?;
    let mut pixmap =
        resvg::tiny_skia::Pixmap::new(size.width(), size.height()).ok_or_else(|| anyhow!("figure: empty"))?;
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    resvg::render(&tree, resvg::tiny_skia::Transform::from_scale(scale, scale), &mut pixmap.as_mut());
    // Opaque (on white): the premultiplied RGBA is the RGB.
    let rgb: Vec<u8> = pixmap.data().chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, size.width(), size.height());
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        // 300 dpi in the file, so that a paper's tools size it right.
        let ppm = (PNG_DPI / 0.0254).round() as u32;
        enc.set_pixel_dims(Some(png::PixelDimensions { xppu: ppm, yppu: ppm, unit: png::Unit::Meter }));
        let mut w = enc.write_header()?;
        w.write_image_data(&rgb)?;
    }
    Ok(out)
}
