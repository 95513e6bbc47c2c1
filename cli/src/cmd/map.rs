//! `afford map`: the predicted grasp probability and its posterior variance over every pixel of an image.

use afford_agent::{DepthImage, FeatureParams, Perception};
use anyhow::{Context, Result, anyhow, bail};
use serde::Serialize;
use std::path::PathBuf;

use afford_experiments::figures::heatmap::{Panel, render_png};
use afford_experiments::figures::pixel_maps::PixelMaps;
use afford_experiments::io::npy;
use afford_experiments::io::{print_json, read_model, write_atomic};

/// Arguments of `afford map`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A fitted model (`model.json`, as written by `afford learner fit`, `afford explore` or
    /// `afford reproduce`). Repeat it to draw several models' maps of the same image side by
    /// side (all with the same channels).
    #[arg(long, required = true)]
    pub model: Vec<PathBuf>,
    /// The title of each model's panel, in `--model` order (default: the name of the folder
    /// holding the model file).
    #[arg(long)]
    pub label: Vec<String>,
    /// The image (PNG, converted to 8-bit RGB; at least 80 pixels wide).
    #[arg(long)]
    pub image: PathBuf,
    /// The image's depth along the optical axis (float32 .npy, shape (H, W), as `afford render
    /// --depth` writes): needed, with --camera, by a model whose channels include depth (its
    /// `model.json` records the channels).
    #[arg(long, value_name = "D.npy")]
    pub depth: Option<PathBuf>,
    /// The camera of the image (JSON, as `afford render --camera` writes), which turns depth
    /// into height; read for the depth channel only.
    #[arg(long, value_name = "C.json")]
    pub camera: Option<PathBuf>,
    /// The folder to write into: `probability.png` and `variance.png` (with colour bars, one
    /// panel per model), and `probability.npy` and `variance.npy` (float32, height × width;
    /// models × height × width with several models).
    #[arg(long)]
    pub out: PathBuf,
}

/// What `afford map` prints for each model (one object for one model, a list for several).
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
    if !args.label.is_empty() && args.label.len() != args.model.len() {
        bail!(
            "--label: {} labels for {} models",
            args.label.len(),
            args.model.len()
        );
    }
    let models = args
        .model
        .iter()
        .map(|path| read_model(path))
        .collect::<Result<Vec<_>>>()?;
    if let Some(other) = models
        .iter()
        .position(|m| m.channels() != models[0].channels())
    {
        bail!(
            "{}: the model's channels differ from those of {}",
            args.model[other].display(),
            args.model[0].display()
        );
    }
    let image = image::open(&args.image)
        .map_err(|e| anyhow!("{}: cannot read image: {e}", args.image.display()))?
        .to_rgb8();
    let (width, height) = image.dimensions();
    let first = &args.model[0];
    let features = FeatureParams::from_recorded(models[0].channels())
        .with_context(|| first.display().to_string())?;
    let depth = afford_experiments::io::depth_input::for_channels(
        &features,
        args.depth.as_deref(),
        args.camera.as_deref(),
        (width as usize, height as usize),
        &format!(
            "{} (a model of channels {})",
            first.display(),
            models[0].channels().join(",")
        ),
    )?;
    let depth_image = depth
        .as_ref()
        .map(|(depth, camera)| DepthImage { depth, camera });
    let image_name = || args.image.display().to_string();
    let perception = Perception::new(width, height, &features).with_context(image_name)?;
    let view = perception
        .look_at(image.as_raw(), depth_image)
        .with_context(image_name)?;
    let maps = models
        .iter()
        .zip(&args.model)
        .map(|(model, path)| {
            PixelMaps::predict(model, &perception, &view)
                .with_context(|| path.display().to_string())
        })
        .collect::<Result<Vec<_>>>()?;
    let titles: Vec<String> = match args.label.is_empty() {
        false => args.label.clone(),
        true if maps.len() == 1 => vec![String::new()],
        true => args.model.iter().map(|path| folder_name(path)).collect(),
    };
    let panels = |draw: &dyn Fn(&PixelMaps, &str) -> Panel, what: &str| {
        let panels: Vec<Panel> = maps
            .iter()
            .zip(&titles)
            .map(|(m, title)| match title.is_empty() {
                true => draw(m, what),
                false => draw(m, &format!("{title}: {what}")),
            })
            .collect();
        render_png(&panels, panels.len())
    };
    let mut shape = vec![height as usize, width as usize];
    if maps.len() > 1 {
        shape.insert(0, maps.len());
    }
    let stacked = |values: fn(&PixelMaps) -> &[f64]| {
        let all: Vec<f32> = maps
            .iter()
            .flat_map(|m| values(m).iter().map(|&v| v as f32))
            .collect();
        npy::to_bytes(&shape, &all)
    };
    let files = [
        (
            "probability.png",
            panels(&|m, t| m.probability_panel(t, Vec::new()), "predicted p")?,
        ),
        (
            "variance.png",
            panels(
                &|m, t| m.variance_panel(t, Vec::new()),
                "posterior variance",
            )?,
        ),
        ("probability.npy", stacked(|m| &m.mean)?),
        ("variance.npy", stacked(|m| &m.variance)?),
    ];
    for (name, bytes) in &files {
        write_atomic(&args.out.join(name), bytes)?;
    }
    let files: Vec<String> = files
        .iter()
        .map(|(name, _)| args.out.join(name).display().to_string())
        .collect();
    let fold =
        |values: &[f64], f: fn(f64, f64) -> f64, init: f64| values.iter().copied().fold(init, f);
    let summaries: Vec<Summary> = models
        .iter()
        .zip(&maps)
        .map(|(model, maps)| Summary {
            width,
            height,
            active_features: model.active_features().len(),
            mean_min: fold(&maps.mean, f64::min, f64::INFINITY),
            mean_max: fold(&maps.mean, f64::max, f64::NEG_INFINITY),
            best_pixel: maps.argmax(|_| true),
            variance_max: fold(&maps.variance, f64::max, 0.0),
            files: files.clone(),
        })
        .collect();
    match summaries.as_slice() {
        [one] => print_json(one),
        all => print_json(&all),
    }
}

/// The name of the folder holding `path` (a run folder's name for its `model.json`).
fn folder_name(path: &std::path::Path) -> String {
    path.parent().and_then(|p| p.file_name()).map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}
