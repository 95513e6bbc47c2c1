//! Pixel maps as pictures: colour-mapped panels with colour bars, overlays on the saturation channel and grasp marks.
//!
//! A figure is a grid of [`Panel`]s, each one image-sized raster magnified by a whole factor
//! (so a pixel stays a crisp square), a title above it and a colour bar (or a legend) beside
//! it. The rasters are painted straight into the RGB buffer; plotters then draws text, frames
//! and marks over them with the embedded font. The result is encoded as PNG bytes in memory, so
//! a caller writes the file atomically or not at all.

use anyhow::{Result, bail};
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::figures::{FONT, png_over};

/// Displayed width an image is magnified towards (by a whole factor, at least 1).
const TARGET_WIDTH: u32 = 480;
/// Space above a raster for its title, pixels.
const TITLE_H: u32 = 30;
/// Margin around a raster, pixels.
const MARGIN: u32 = 10;
/// Width of the colour bar, pixels.
const BAR_W: u32 = 16;
/// Gap between a raster and its colour bar, pixels.
const BAR_GAP: u32 = 12;
/// Room right of the colour bar for its tick labels, pixels.
const LABELS_W: u32 = 120;
/// Font size of titles and labels.
const FONT_SIZE: f64 = 15.0;

/// Colour of the pixels highlighted over the saturation channel (p > 0.5).
const HIGHLIGHT: [f64; 3] = [255.0, 140.0, 0.0];

/// The viridis colour of `t` in [0, 1] (clamped; NaN maps to 0), from plotters' colour map.
pub fn viridis(t: f64) -> [u8; 3] {
    // plotters clamps to [0, 1] but cannot place NaN.
    let t = if t.is_finite() { t } else { 0.0 };
    let RGBColor(r, g, b) = ViridisRGB::get_color(t);
    [r, g, b]
}

/// What a panel's raster shows.
#[derive(Debug, Clone)]
pub enum Layer {
    /// Values mapped to colour over `range`, with a colour bar labelled `label`. Non-finite
    /// values (pixels without a value, such as those between the points of a strided map) show
    /// the saturation channel in dark grey, when given.
    Scalar {
        /// One value per pixel, row-major.
        values: Vec<f64>,
        /// The values shown at the two ends of the colour scale.
        range: (f64, f64),
        /// The colour bar's caption.
        label: String,
        /// The saturation channel, shown where a value is missing.
        underlay: Option<Vec<f32>>,
    },
    /// The saturation channel in grey, with the `highlight`ed pixels tinted and a legend
    /// (`legend`) beside it.
    Overlay {
        /// Saturation in [0, 1] per pixel, row-major.
        saturation: Vec<f32>,
        /// Pixels to tint.
        highlight: Vec<bool>,
        /// Legend lines beside the raster.
        legend: Vec<String>,
    },
}

/// The shape of a mark drawn at a pixel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MarkKind {
    /// A successful grasp trial (+).
    Success,
    /// A failed grasp trial (x).
    Failure,
    /// The point of maximum predicted probability (triangle).
    MaxPredicted,
    /// The best point taking the control error into account (asterisk).
    NoiseAware,
}

/// A mark at a pixel position (`[u, v]`, pixel centres at integer + 0.5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mark {
    /// `[u, v]` in image pixels; the centre of pixel (u, v) is (u + 0.5, v + 0.5).
    pub at: [f64; 2],
    /// Its shape.
    pub kind: MarkKind,
}

impl Mark {
    /// A mark at the centre of `pixel`.
    pub fn at_pixel(pixel: [u32; 2], kind: MarkKind) -> Self {
        Self {
            at: [f64::from(pixel[0]) + 0.5, f64::from(pixel[1]) + 0.5],
            kind,
        }
    }
}

/// One picture of a figure: an image-sized raster, a title and marks.
#[derive(Debug, Clone)]
pub struct Panel {
    /// The title above the raster.
    pub title: String,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// What the raster shows.
    pub layer: Layer,
    /// Marks drawn over the raster.
    pub marks: Vec<Mark>,
}

impl Panel {
    /// Checks that every per-pixel buffer holds one value per pixel.
    fn check(&self) -> Result<()> {
        let n = self.width as usize * self.height as usize;
        if n == 0 {
            bail!("panel '{}' has an empty image", self.title);
        }
        let lengths = match &self.layer {
            Layer::Scalar {
                values, underlay, ..
            } => vec![values.len(), underlay.as_ref().map_or(n, Vec::len)],
            Layer::Overlay {
                saturation,
                highlight,
                ..
            } => vec![saturation.len(), highlight.len()],
        };
        if lengths.iter().any(|&l| l != n) {
            bail!(
                "panel '{}': a buffer does not hold one value per pixel of {}x{}",
                self.title,
                self.width,
                self.height
            );
        }
        Ok(())
    }
}

/// Where one panel sits in the figure, in figure pixels.
struct Placement {
    /// Top left corner of the raster.
    x: u32,
    y: u32,
    /// Magnification.
    scale: u32,
}

/// The whole-number magnification that brings `width` near [`TARGET_WIDTH`].
fn scale_for(width: u32) -> u32 {
    (TARGET_WIDTH as f64 / f64::from(width.max(1)))
        .round()
        .max(1.0) as u32
}

/// Renders `panels` on a grid of `columns` columns and returns the PNG bytes. Every panel gets
/// a cell of the same size (that of the largest magnified raster).
pub fn render_png(panels: &[Panel], columns: usize) -> Result<Vec<u8>> {
    if panels.is_empty() || columns == 0 {
        bail!("a figure needs at least one panel and one column");
    }
    for panel in panels {
        panel.check()?;
    }
    let columns = columns.min(panels.len());
    let rows = panels.len().div_ceil(columns);
    let scales: Vec<u32> = panels.iter().map(|p| scale_for(p.width)).collect();
    let cell_w = panels
        .iter()
        .zip(&scales)
        .map(|(p, s)| p.width * s)
        .max()
        .unwrap_or(1)
        + 2 * MARGIN
        + BAR_GAP
        + BAR_W
        + LABELS_W;
    let cell_h = panels
        .iter()
        .zip(&scales)
        .map(|(p, s)| p.height * s)
        .max()
        .unwrap_or(1)
        + TITLE_H
        + MARGIN;
    let (fig_w, fig_h) = (cell_w * columns as u32, cell_h * rows as u32);
    let mut buffer = vec![255u8; fig_w as usize * fig_h as usize * 3];
    let placements: Vec<Placement> = (0..panels.len())
        .map(|i| Placement {
            x: (i % columns) as u32 * cell_w + MARGIN,
            y: (i / columns) as u32 * cell_h + TITLE_H,
            scale: scales[i],
        })
        .collect();
    for (panel, place) in panels.iter().zip(&placements) {
        paint_raster(&mut buffer, fig_w, panel, place);
    }
    png_over(fig_w, fig_h, buffer, |root| {
        for (panel, place) in panels.iter().zip(&placements) {
            annotate(root, panel, place).map_err(|e| anyhow::anyhow!("drawing failed: {e}"))?;
        }
        root.present()
            .map_err(|e| anyhow::anyhow!("drawing failed: {e}"))
    })
}

/// Sets one figure pixel.
fn put(buffer: &mut [u8], fig_w: u32, x: u32, y: u32, rgb: [u8; 3]) {
    let i = (y as usize * fig_w as usize + x as usize) * 3;
    buffer[i..i + 3].copy_from_slice(&rgb);
}

/// The colour of image pixel `i` of `panel`.
fn pixel_colour(layer: &Layer, i: usize) -> [u8; 3] {
    match layer {
        Layer::Scalar {
            values,
            range,
            underlay,
            ..
        } => {
            let v = values[i];
            if v.is_finite() {
                let span = range.1 - range.0;
                let t = if span > 0.0 {
                    (v - range.0) / span
                } else {
                    0.5
                };
                viridis(t)
            } else {
                let s = underlay.as_ref().map_or(0.0, |u| f64::from(u[i]));
                let g = (40.0 + 60.0 * s.clamp(0.0, 1.0)).round() as u8;
                [g, g, g]
            }
        }
        Layer::Overlay {
            saturation,
            highlight,
            ..
        } => {
            let g = 255.0 * f64::from(saturation[i]).clamp(0.0, 1.0);
            if highlight[i] {
                HIGHLIGHT.map(|c| (0.35 * g + 0.65 * c).round() as u8)
            } else {
                let g = g.round() as u8;
                [g, g, g]
            }
        }
    }
}

/// Paints the magnified raster of `panel` and, for a scalar layer, its colour bar's gradient.
fn paint_raster(buffer: &mut [u8], fig_w: u32, panel: &Panel, place: &Placement) {
    let s = place.scale;
    for v in 0..panel.height {
        for u in 0..panel.width {
            let rgb = pixel_colour(&panel.layer, (v * panel.width + u) as usize);
            for dy in 0..s {
                for dx in 0..s {
                    put(
                        buffer,
                        fig_w,
                        place.x + u * s + dx,
                        place.y + v * s + dy,
                        rgb,
                    );
                }
            }
        }
    }
    if let Layer::Scalar { .. } = panel.layer {
        let bar_x = place.x + panel.width * s + BAR_GAP;
        let bar_h = panel.height * s;
        for y in 0..bar_h {
            let t = 1.0 - f64::from(y) / f64::from((bar_h - 1).max(1));
            let rgb = viridis(t);
            for x in 0..BAR_W {
                put(buffer, fig_w, bar_x + x, place.y + y, rgb);
            }
        }
    }
}

/// A tick label: enough decimals to tell ticks of `span` apart.
fn tick_label(value: f64, span: f64) -> String {
    let decimals = (1.0 - span.max(1e-12).log10().floor()).clamp(2.0, 8.0) as usize;
    format!("{value:.decimals$}")
}

/// Draws the title, frames, colour-bar ticks or legend, and marks of one panel.
fn annotate<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    panel: &Panel,
    place: &Placement,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let s = place.scale;
    let (x0, y0) = (place.x as i32, place.y as i32);
    let (w, h) = ((panel.width * s) as i32, (panel.height * s) as i32);
    let text = (FONT, FONT_SIZE).into_font().color(&BLACK);
    root.draw(&Text::new(
        panel.title.clone(),
        (x0, y0 - 6),
        text.pos(Pos::new(HPos::Left, VPos::Bottom)),
    ))?;
    root.draw(&Rectangle::new(
        [(x0 - 1, y0 - 1), (x0 + w, y0 + h)],
        BLACK.stroke_width(1),
    ))?;
    let side_x = x0 + w + BAR_GAP as i32;
    match &panel.layer {
        Layer::Scalar { range, label, .. } => {
            let bar_w = BAR_W as i32;
            root.draw(&Rectangle::new(
                [(side_x - 1, y0 - 1), (side_x + bar_w, y0 + h)],
                BLACK.stroke_width(1),
            ))?;
            let span = range.1 - range.0;
            for k in 0..=4 {
                let f = f64::from(k) / 4.0;
                let y = y0 + ((1.0 - f) * f64::from(h - 1)).round() as i32;
                root.draw(&PathElement::new(
                    vec![(side_x + bar_w, y), (side_x + bar_w + 4, y)],
                    BLACK.stroke_width(1),
                ))?;
                root.draw(&Text::new(
                    tick_label(range.0 + f * span, span),
                    (side_x + bar_w + 6, y),
                    text.pos(Pos::new(HPos::Left, VPos::Center)),
                ))?;
            }
            root.draw(&Text::new(
                label.clone(),
                (side_x + bar_w, y0 - 6),
                text.pos(Pos::new(HPos::Center, VPos::Bottom)),
            ))?;
        }
        Layer::Overlay { legend, .. } => {
            for (i, line) in legend.iter().enumerate() {
                root.draw(&Text::new(
                    line.clone(),
                    (side_x, y0 + 4 + 20 * i as i32),
                    text.pos(Pos::new(HPos::Left, VPos::Top)),
                ))?;
            }
        }
    }
    for mark in &panel.marks {
        let cx = x0 + (mark.at[0] * f64::from(s)).round() as i32;
        let cy = y0 + (mark.at[1] * f64::from(s)).round() as i32;
        draw_mark(root, (cx, cy), mark.kind)?;
    }
    Ok(())
}

/// The strokes of a mark centred at `c`, each a polyline.
fn mark_strokes(c: (i32, i32), kind: MarkKind) -> Vec<Vec<(i32, i32)>> {
    let (x, y) = c;
    match kind {
        MarkKind::Success => vec![vec![(x - 5, y), (x + 5, y)], vec![(x, y - 5), (x, y + 5)]],
        MarkKind::Failure => vec![
            vec![(x - 4, y - 4), (x + 4, y + 4)],
            vec![(x - 4, y + 4), (x + 4, y - 4)],
        ],
        MarkKind::MaxPredicted => {
            vec![vec![(x, y - 8), (x + 7, y + 5), (x - 7, y + 5), (x, y - 8)]]
        }
        MarkKind::NoiseAware => vec![
            vec![(x - 8, y), (x + 8, y)],
            vec![(x - 4, y - 7), (x + 4, y + 7)],
            vec![(x - 4, y + 7), (x + 4, y - 7)],
        ],
    }
}

/// Draws one mark: its strokes in its colour over a black outline, so it shows on any colour.
fn draw_mark<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    c: (i32, i32),
    kind: MarkKind,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let colour = match kind {
        MarkKind::Success => RGBColor(60, 255, 60),
        MarkKind::Failure => RGBColor(255, 40, 40),
        MarkKind::MaxPredicted => WHITE,
        MarkKind::NoiseAware => RGBColor(255, 0, 255),
    };
    for stroke in mark_strokes(c, kind) {
        root.draw(&PathElement::new(stroke.clone(), BLACK.stroke_width(4)))?;
        root.draw(&PathElement::new(stroke, colour.stroke_width(2)))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(width: u32, height: u32) -> Vec<f64> {
        (0..width * height)
            .map(|i| f64::from(i % width) / f64::from(width - 1))
            .collect()
    }

    #[test]
    fn viridis_ends_and_clamps() {
        assert_eq!(viridis(0.0), [68, 1, 84]);
        assert_eq!(viridis(1.0), [254, 232, 37]);
        assert_eq!(viridis(-3.0), viridis(0.0));
        assert_eq!(viridis(7.0), viridis(1.0));
        assert_eq!(viridis(f64::NAN), viridis(0.0));
    }

    #[test]
    fn figure_decodes_with_the_grid_size_and_shows_the_colours() {
        let (w, h) = (80, 60);
        let scalar = Panel {
            title: "p".into(),
            width: w,
            height: h,
            layer: Layer::Scalar {
                values: ramp(w, h),
                range: (0.0, 1.0),
                label: "p".into(),
                underlay: None,
            },
            marks: vec![Mark::at_pixel([3, 3], MarkKind::NoiseAware)],
        };
        let overlay = Panel {
            title: "overlay".into(),
            width: w,
            height: h,
            layer: Layer::Overlay {
                saturation: vec![0.5; (w * h) as usize],
                highlight: (0..w * h).map(|i| i % w > 40).collect(),
                legend: vec!["+ success".into()],
            },
            marks: vec![Mark::at_pixel([10, 10], MarkKind::Success)],
        };
        let png = render_png(&[scalar, overlay], 2).unwrap();
        let img = image::load_from_memory(&png).unwrap().to_rgb8();
        let scale = scale_for(w);
        assert_eq!(scale, 6);
        let cell_w = w * scale + 2 * MARGIN + BAR_GAP + BAR_W + LABELS_W;
        assert_eq!(img.width(), 2 * cell_w);
        assert_eq!(img.height(), h * scale + TITLE_H + MARGIN);
        // The right end of the ramp is viridis(1) (away from the marks).
        let px = img.get_pixel(MARGIN + w * scale - 2, TITLE_H + h * scale - 2);
        assert_eq!(px.0, viridis(1.0));
        let px = img.get_pixel(MARGIN + 1, TITLE_H + h * scale - 2);
        assert_eq!(px.0, viridis(0.0));
        // The overlay's highlighted half is orange-tinted, the rest plain grey.
        let px = img.get_pixel(cell_w + MARGIN + 70 * scale, TITLE_H + 50 * scale);
        assert!(px.0[0] > px.0[2] + 100, "{:?}", px.0);
        let px = img.get_pixel(cell_w + MARGIN + 20 * scale, TITLE_H + 50 * scale);
        assert_eq!(px.0, [128, 128, 128]);
    }

    #[test]
    fn missing_values_show_grey_and_bad_buffers_are_refused() {
        let layer = Layer::Scalar {
            values: vec![f64::NAN, 0.5],
            range: (0.0, 1.0),
            label: String::new(),
            underlay: Some(vec![0.0, 1.0]),
        };
        assert_eq!(pixel_colour(&layer, 0), [40, 40, 40]);
        assert_eq!(pixel_colour(&layer, 1), viridis(0.5));
        let bad = Panel {
            title: "bad".into(),
            width: 3,
            height: 1,
            layer,
            marks: vec![],
        };
        assert!(render_png(&[bad], 1).is_err());
    }

    #[test]
    fn tick_labels_have_enough_decimals() {
        assert_eq!(tick_label(0.5, 1.0), "0.50");
        assert_eq!(tick_label(0.0624, 0.083), "0.062");
        assert_eq!(tick_label(0.00126, 0.005), "0.0013");
    }
}
