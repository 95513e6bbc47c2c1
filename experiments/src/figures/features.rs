//! The pictures of the filter bank (`afford features --kernels`, `--maps`): labelled fields of
//! values on a grid, coloured blue–white–red for signed fields and grey for non-negative ones.

use afford_learner::features::{FilterBank, feature_names};
use anyhow::{Context, Result};
use plotters::prelude::*;

use super::{FONT, png_over};

/// The 151 kernels of the bank for `width`-pixel images, each labelled with its name and size,
/// as PNG bytes.
pub fn kernel_grid(width: usize) -> Result<Vec<u8>> {
    let bank = FilterBank::new(width, 1).context("--width")?;
    let cells = feature_names()
        .into_iter()
        .enumerate()
        .map(|(index, name)| {
            let (kw, kh, values) = bank.kernel_2d(index)?;
            Ok(Cell {
                label: format!("{name}\n{kw}x{kh}"),
                width: kw,
                height: kh,
                values,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    grid(&cells, 110)
}

/// The response maps `maps` (one `height × width` map per name of `names`, in order), each
/// labelled with its name, as PNG bytes.
pub fn map_grid(names: &[String], maps: &[f32], width: usize, height: usize) -> Result<Vec<u8>> {
    let cells: Vec<Cell> = maps
        .chunks_exact(width * height)
        .zip(names)
        .map(|(map, name)| Cell {
            label: name.clone(),
            width,
            height,
            values: map.iter().map(|&v| f64::from(v)).collect(),
        })
        .collect();
    grid(&cells, 160)
}

/// One labelled picture of a grid: a `height × width` field of values, row-major.
struct Cell {
    /// One or two lines of text drawn under the picture.
    label: String,
    width: usize,
    height: usize,
    values: Vec<f64>,
}

const GRID_COLUMNS: usize = 12;
const MARGIN: usize = 6;
const LABEL_HEIGHT: usize = 26;
const LINE_HEIGHT: usize = 12;

/// The colour of `v`: blue–white–red around zero for signed fields (scaled by the largest
/// magnitude), black to white from the minimum to the maximum for non-negative ones (a field
/// whose negative values are only rounding noise, below 1e-4 of its largest, counts as one).
fn colour(v: f64, min: f64, max: f64) -> [u8; 3] {
    if min < -1e-4 * max.abs() {
        let t = v / min.abs().max(max.abs()).max(f64::MIN_POSITIVE);
        let fade = |t: f64| (255.0 * (1.0 - t.abs().min(1.0))) as u8;
        if t >= 0.0 {
            [255, fade(t), fade(t)]
        } else {
            [fade(t), fade(t), 255]
        }
    } else {
        let level = if max > min {
            (v - min) / (max - min)
        } else {
            0.5
        };
        let g = (255.0 * level) as u8;
        [g, g, g]
    }
}

/// Draws `cells` in a grid of [`GRID_COLUMNS`] columns, each scaled (nearest neighbour) to fit a
/// `box_size`-pixel square, labelled below, as PNG bytes.
fn grid(cells: &[Cell], box_size: usize) -> Result<Vec<u8>> {
    let (cell_w, cell_h) = (box_size + MARGIN, box_size + LABEL_HEIGHT + MARGIN);
    let rows = cells.len().div_ceil(GRID_COLUMNS);
    let (img_w, img_h) = (GRID_COLUMNS * cell_w + MARGIN, rows * cell_h + MARGIN);
    let mut buffer = vec![255u8; img_w * img_h * 3];
    for (i, cell) in cells.iter().enumerate() {
        let (x0, y0) = (
            MARGIN + (i % GRID_COLUMNS) * cell_w,
            MARGIN + (i / GRID_COLUMNS) * cell_h,
        );
        let scale = box_size as f64 / cell.width.max(cell.height) as f64;
        let (dw, dh) = (
            ((cell.width as f64 * scale).round() as usize).max(1),
            ((cell.height as f64 * scale).round() as usize).max(1),
        );
        let (ox, oy) = (
            x0 + (box_size - dw.min(box_size)) / 2,
            y0 + (box_size - dh.min(box_size)) / 2,
        );
        let min = cell.values.iter().copied().fold(f64::INFINITY, f64::min);
        let max = cell
            .values
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        for py in 0..dh.min(box_size) {
            let sy = ((py as f64 + 0.5) / scale) as usize;
            for px in 0..dw.min(box_size) {
                let sx = ((px as f64 + 0.5) / scale) as usize;
                let v = cell.values[sy.min(cell.height - 1) * cell.width + sx.min(cell.width - 1)];
                let at = ((oy + py) * img_w + ox + px) * 3;
                buffer[at..at + 3].copy_from_slice(&colour(v, min, max));
            }
        }
    }
    png_over(img_w as u32, img_h as u32, buffer, |root| {
        let style = TextStyle::from((FONT, 10).into_font()).color(&BLACK);
        for (i, cell) in cells.iter().enumerate() {
            let x = MARGIN + (i % GRID_COLUMNS) * cell_w;
            let y = MARGIN + (i / GRID_COLUMNS) * cell_h + box_size + 2;
            for (l, text) in cell.label.lines().enumerate() {
                let line_y = y + l * LINE_HEIGHT;
                root.draw_text(text, &style, (x as i32, line_y as i32))
                    .map_err(|e| anyhow::anyhow!("drawing labels: {e}"))?;
            }
        }
        root.present()
            .map_err(|e| anyhow::anyhow!("drawing labels: {e}"))
    })
}
