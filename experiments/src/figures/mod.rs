//! Every picture the studies draw, through one path: a `Figure` is drawn by plotters once
//! onto pixels for its PNG and once onto an SVG document (`png`, `svg`, `write_png_svg`); a
//! picture whose raster is painted directly (heat maps, filter grids) gets its text drawn over
//! it by `png_over`. Every PNG is encoded by [`crate::io::png`], every text drawn in the
//! embedded font.

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::{BitMapBackend, DrawingArea, DrawingBackend, IntoDrawingArea, SVGBackend};
use std::path::{Path, PathBuf};
use std::sync::Once;

use crate::io::png::encode_rgb;
use crate::io::write_atomic;

pub mod features;
pub mod heatmap;
pub mod pixel_maps;
pub mod sinus;

/// The font family every chart uses; registered from the embedded DejaVu Sans, so charts render
/// the same on any machine without system fonts.
pub(crate) const FONT: &str = "sans-serif";

static FONTS: Once = Once::new();

/// Registers the embedded font with plotters; call before drawing any text (idempotent).
fn init_fonts() {
    FONTS.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../assets/DejaVuSans.ttf");
        for style in [
            plotters::style::FontStyle::Normal,
            plotters::style::FontStyle::Bold,
            plotters::style::FontStyle::Italic,
            plotters::style::FontStyle::Oblique,
        ] {
            // Registration only fails on a malformed font, and this one is embedded and valid.
            let _ = plotters::style::register_font(FONT, style, bytes);
        }
    });
}

/// A picture drawn the same way onto any plotters backend.
pub(crate) trait Figure {
    /// Width and height in pixels.
    fn size(&self) -> (u32, u32);
    /// Draws the whole picture onto `root`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>;
}

/// `figure` as PNG bytes.
fn png(figure: &impl Figure) -> Result<Vec<u8>> {
    let (w, h) = figure.size();
    png_over(w, h, vec![0u8; (w * h * 3) as usize], |root| {
        figure.draw(root)
    })
}

/// `figure` as an SVG document.
fn svg(figure: &impl Figure) -> Result<String> {
    init_fonts();
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, figure.size()).into_drawing_area();
        figure.draw(&root)?;
    }
    Ok(text)
}

/// The `width × height` RGB raster `pixels` with `draw` drawn over it, as PNG bytes.
fn png_over(
    width: u32,
    height: u32,
    mut pixels: Vec<u8>,
    draw: impl FnOnce(&DrawingArea<BitMapBackend, Shift>) -> Result<()>,
) -> Result<Vec<u8>> {
    init_fonts();
    {
        let root = BitMapBackend::with_buffer(&mut pixels, (width, height)).into_drawing_area();
        draw(&root)?;
    }
    encode_rgb(width, height, pixels)
}

/// Writes `figure` as `<dir>/<stem>.png` and `<dir>/<stem>.svg`, each atomically, and returns
/// their paths.
pub(crate) fn write_png_svg(figure: &impl Figure, dir: &Path, stem: &str) -> Result<[PathBuf; 2]> {
    let png_path = dir.join(format!("{stem}.png"));
    write_atomic(&png_path, &png(figure)?)?;
    let svg_path = dir.join(format!("{stem}.svg"));
    write_atomic(&svg_path, svg(figure)?.as_bytes())?;
    Ok([png_path, svg_path])
}
