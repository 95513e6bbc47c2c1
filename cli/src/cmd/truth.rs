//! `afford truth`: Monte-Carlo ground-truth success probability at a pixel, or a map of it over
//! the image on a pixel stride (PNG picture and `.npy` beside it), the hand turned by `--yaw`.

use std::path::PathBuf;

use afford_env::{Action, Truth};
use anyhow::{Result, anyhow, bail};
use rayon::prelude::*;

use crate::args::{SceneArgs, YawArg, parse_pixel};
use afford_experiments::env_config::{check_noise, check_truth_samples, truth_seed};
use afford_experiments::io::png::encode_rgb;
use afford_experiments::io::require_extension;

/// Arguments of `afford truth`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    scene: SceneArgs,
    /// The pixel, U,V (column, row from the top left).
    #[arg(
        long,
        value_name = "U,V",
        conflicts_with = "map",
        required_unless_present = "map"
    )]
    pixel: Option<String>,
    /// Write a map of the success probability over the image (PNG, and OUT.npy beside it).
    #[arg(long, value_name = "OUT.png")]
    map: Option<PathBuf>,
    /// Pixel stride of the map.
    #[arg(long, default_value_t = 4)]
    stride: u32,
    #[command(flatten)]
    yaw: YawArg,
    /// Standard deviation of the control noise, metres (overrides the config).
    #[arg(long, value_name = "METRES", allow_negative_numbers = true)]
    noise: Option<f64>,
    /// Monte-Carlo samples per pixel (1 to 100,000, the most a battery's `truth_samples` takes).
    #[arg(long, default_value_t = 64)]
    samples: usize,
}

/// Runs `afford truth`.
pub fn run(args: Args) -> Result<()> {
    check_truth_samples(args.samples)?;
    if args.stride == 0 {
        bail!("--stride 0: the stride must be at least 1");
    }
    if let Some(map) = &args.map {
        require_extension(map, "png", "--map")?;
    }
    let noise = check_noise(args.noise)?;
    let yaw = args.yaw.radians()?;
    let env = args.scene.env(noise)?;
    let (w, h) = (env.observation().width, env.observation().height);
    let seed = truth_seed(args.scene.seed);
    let truth = |pixel| {
        env.success_probability_at(&Action::turned(pixel, yaw), args.samples, seed)
            .map_err(|e| anyhow!("{e}"))
    };
    if let Some(text) = &args.pixel {
        let pixel = parse_pixel(text, w, h)?;
        return afford_experiments::io::print_json(&TruthAt {
            truth: truth(pixel)?,
            yaw,
        });
    }
    let Some(map_path) = &args.map else {
        bail!("give --pixel U,V or --map OUT.png");
    };
    let stride = args.stride;
    let (cols, rows) = (w.div_ceil(stride), h.div_ceil(stride));
    let cells: Vec<[u32; 2]> = (0..rows)
        .flat_map(|r| (0..cols).map(move |c| [c * stride + stride / 2, r * stride + stride / 2]))
        .map(|[u, v]| [u.min(w - 1), v.min(h - 1)])
        .collect();
    let truths: Vec<Truth> = cells.par_iter().map(|p| truth(*p)).collect::<Result<_>>()?;
    let p: Vec<f32> = truths.iter().map(|t| t.p as f32).collect();
    let npy = afford_experiments::io::npy::to_bytes(&[rows as usize, cols as usize], &p)?;
    let picture = map_picture(env.observation(), stride, cols, &p);
    let png = encode_rgb(w, h, picture)?;
    afford_experiments::io::write_all_atomic(&[
        (map_path, &png),
        (&map_path.with_extension("npy"), &npy),
    ])?;
    Ok(())
}

/// The observation darkened to grey, with each stride cell tinted by its probability (blue
/// for 0 through red for 1; NaN cells left grey).
fn map_picture(obs: &afford_env::Observation, stride: u32, cols: u32, p: &[f32]) -> Vec<u8> {
    let mut out = vec![0u8; obs.rgb.len()];
    for v in 0..obs.height {
        for u in 0..obs.width {
            let i = (v * obs.width + u) as usize;
            let grey = obs.rgb[3 * i..3 * i + 3]
                .iter()
                .map(|c| *c as f32)
                .sum::<f32>()
                / 3.0;
            let cell = p[((v / stride) * cols + u / stride) as usize];
            let tint = if cell.is_nan() {
                [grey; 3]
            } else {
                [255.0 * cell, 60.0, 255.0 * (1.0 - cell)]
            };
            for k in 0..3 {
                out[3 * i + k] = (0.45 * grey + 0.55 * tint[k]).round().clamp(0.0, 255.0) as u8;
            }
        }
    }
    out
}

/// The truth at a pixel as printed: the hand's yaw (radians) beside it when turned, as
/// `afford grasp` prints it.
#[derive(serde::Serialize)]
struct TruthAt {
    #[serde(flatten)]
    truth: Truth,
    #[serde(skip_serializing_if = "afford_env::is_unturned")]
    yaw: f64,
}
