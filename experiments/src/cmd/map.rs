//! `afford map`: the predicted grasp probability and its posterior variance over every pixel of an image.

use afford_agent::FeatureParams;
use afford_learner::SmoothedBeta;
use anyhow::{Context, Result, anyhow};
use serde::Serialize;
use std::path::PathBuf;

use crate::heatmap::render_png;
use crate::io::{print_json, read_json, write_atomic};
use crate::npy;
use crate::pixel_maps::PixelMaps;

/// Arguments of `afford map`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A fitted model (`model.json`, as written by `afford learner fit` or `afford reproduce`).
    #[arg(long)]
    pub model: PathBuf,
    /// The image (PNG, converted to 8-bit RGB; at least 80 pixels wide).
    #[arg(long)]
    pub image: PathBuf,
    /// The folder to write into: `probability.png` and `variance.png` (with colour bars), and
    /// `probability.npy` and `variance.npy` (float32, height × width).
    #[arg(long)]
    pub out: PathBuf,
}

/// What `afford map` prints.
#[derive(Serialize)]
struct Summary {
    width: u32,
    height: u32,
    active_features: usize,
    mean_min: f64,
    mean_max: f64,
    best_pixel: Option<[u32; 2]>,
    variance_max: f64,
    files: Vec<String>,
}

/// Runs `afford map`.
pub fn run(args: Args) -> Result<()> {
    let model: SmoothedBeta = read_json(&args.model, "model")?;
    let image = image::open(&args.image)
        .map_err(|e| anyhow!("{}: cannot read image: {e}", args.image.display()))?
        .to_rgb8();
    let (width, height) = image.dimensions();
    let maps = PixelMaps::of_image(
        &model,
        &FeatureParams::default(),
        image.as_raw(),
        None,
        width,
        height,
    )
    .with_context(|| args.image.display().to_string())?;
    let shape = [height as usize, width as usize];
    let as_f32 = |values: &[f64]| values.iter().map(|&v| v as f32).collect::<Vec<f32>>();
    let files = [
        (
            "probability.png",
            render_png(&[maps.probability_panel("predicted p", Vec::new())], 1)?,
        ),
        (
            "variance.png",
            render_png(&[maps.variance_panel("posterior variance", Vec::new())], 1)?,
        ),
        (
            "probability.npy",
            npy::to_bytes(&shape, &as_f32(&maps.mean))?,
        ),
        (
            "variance.npy",
            npy::to_bytes(&shape, &as_f32(&maps.variance))?,
        ),
    ];
    for (name, bytes) in &files {
        write_atomic(&args.out.join(name), bytes)?;
    }
    let fold =
        |values: &[f64], f: fn(f64, f64) -> f64, init: f64| values.iter().copied().fold(init, f);
    print_json(&Summary {
        width,
        height,
        active_features: model.active_features().len(),
        mean_min: fold(&maps.mean, f64::min, f64::INFINITY),
        mean_max: fold(&maps.mean, f64::max, f64::NEG_INFINITY),
        best_pixel: maps.argmax(|_| true),
        variance_max: fold(&maps.variance, f64::max, 0.0),
        files: files
            .iter()
            .map(|(name, _)| args.out.join(name).display().to_string())
            .collect(),
    })
}
