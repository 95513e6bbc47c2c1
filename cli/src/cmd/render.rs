//! `afford render`: one scene as RGB PNG, and optionally its mask PNG, depth `.npy` and camera
//! JSON.

use std::path::PathBuf;

use anyhow::Result;

use crate::args::SceneArgs;
use afford_experiments::io::png::{encode_grey, encode_rgb};
use afford_experiments::io::require_extension;

/// Arguments of `afford render`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    scene: SceneArgs,
    /// The RGB image, PNG.
    #[arg(long, value_name = "RGB.png")]
    out: PathBuf,
    /// Depth along the optical axis, metres, float32 `.npy` of shape (H, W); +inf where the
    /// ray meets nothing.
    #[arg(long, value_name = "D.npy")]
    depth: Option<PathBuf>,
    /// The object mask, 8-bit grey PNG: 255 on the object, 0 elsewhere.
    #[arg(long, value_name = "M.png")]
    mask: Option<PathBuf>,
    /// The camera's intrinsics and pose, JSON.
    #[arg(long, value_name = "C.json")]
    camera: Option<PathBuf>,
}

/// Runs `afford render`.
pub fn run(args: Args) -> Result<()> {
    require_extension(&args.out, "png", "--out")?;
    if let Some(p) = &args.mask {
        require_extension(p, "png", "--mask")?;
    }
    if let Some(p) = &args.depth {
        require_extension(p, "npy", "--depth")?;
    }
    if let Some(p) = &args.camera {
        require_extension(p, "json", "--camera")?;
    }
    let env = args.scene.env(None)?;
    let obs = env.observation();
    // Encode everything before writing anything.
    let rgb = encode_rgb(obs.width, obs.height, obs.rgb.clone())?;
    let mask = match &args.mask {
        Some(_) => {
            let grey: Vec<u8> = obs
                .mask
                .iter()
                .map(|m| if *m != 0 { 255 } else { 0 })
                .collect();
            Some(encode_grey(obs.width, obs.height, grey)?)
        }
        None => None,
    };
    let depth = match &args.depth {
        Some(_) => Some(afford_experiments::io::npy::to_bytes(
            &[obs.height as usize, obs.width as usize],
            &obs.depth,
        )?),
        None => None,
    };
    let camera = match &args.camera {
        Some(_) => Some(format!("{}\n", serde_json::to_string_pretty(&obs.camera)?)),
        None => None,
    };
    // All of them or none.
    let mut files: Vec<(&std::path::Path, &[u8])> = vec![(&args.out, &rgb)];
    for (path, bytes) in [
        (&args.mask, mask.as_deref()),
        (&args.depth, depth.as_deref()),
        (&args.camera, camera.as_deref().map(str::as_bytes)),
    ] {
        if let (Some(path), Some(bytes)) = (path, bytes) {
            files.push((path, bytes));
        }
    }
    afford_experiments::io::write_all_atomic(&files)?;
    Ok(())
}
