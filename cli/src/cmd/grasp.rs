//! `afford grasp`: one grasp trial at a pixel of a scene, printed as JSON; optionally PNG frames
//! of the trial with the hand drawn. `--yaw` turns the hand about the vertical (degrees here,
//! radians in the printed JSON, which names the yaw only when it is not 0 so that the unturned
//! hand's output keeps its bytes).

use std::path::PathBuf;

use afford_env::Action;
use anyhow::{Result, anyhow};
use serde::Serialize;

use crate::args::{SceneArgs, YawArg, parse_pixel};
use afford_experiments::env_config::check_noise;
use afford_experiments::io::png::encode_rgb;

/// Physics steps between two frames of `--frames` (4 steps = 30 frames per simulated second at
/// the default 120 Hz).
const FRAME_EVERY: usize = 4;

/// Arguments of `afford grasp`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    scene: SceneArgs,
    /// The pixel to grasp at, U,V (column, row from the top left).
    #[arg(long, value_name = "U,V")]
    pixel: String,
    #[command(flatten)]
    yaw: YawArg,
    /// Standard deviation of the control noise, metres (overrides the config).
    #[arg(long, value_name = "METRES", allow_negative_numbers = true)]
    noise: Option<f64>,
    /// Write PNG frames of the trial (hand drawn) into this folder.
    #[arg(long, value_name = "DIR")]
    frames: Option<PathBuf>,
}

/// What `afford grasp` prints.
#[derive(Serialize)]
struct Output<'a> {
    #[serde(flatten)]
    info: &'a afford_env::Info,
    reward: f64,
    frames: Option<usize>,
}

/// Runs `afford grasp`.
pub fn run(args: Args) -> Result<()> {
    let noise = check_noise(args.noise)?;
    let yaw = args.yaw.radians()?;
    let mut env = args.scene.env(noise)?;
    let (w, h) = (env.observation().width, env.observation().height);
    let action = Action::turned(parse_pixel(&args.pixel, w, h)?, yaw);
    let (step, frames) = match &args.frames {
        Some(_) => env
            .step_with_frames(&action, FRAME_EVERY)
            .map_err(|e| anyhow!("{e}"))?,
        None => (env.step(&action).map_err(|e| anyhow!("{e}"))?, Vec::new()),
    };
    if let Some(dir) = &args.frames {
        let encoded = frames
            .iter()
            .map(|f| encode_rgb(f.width, f.height, f.rgb.clone()))
            .collect::<Result<Vec<_>>>()?;
        for (i, bytes) in encoded.iter().enumerate() {
            afford_experiments::io::write_atomic(&dir.join(format!("frame_{i:04}.png")), bytes)?;
        }
    }
    afford_experiments::io::print_json(&Output {
        info: &step.info,
        reward: step.reward,
        frames: args.frames.as_ref().map(|_| frames.len()),
    })
}
