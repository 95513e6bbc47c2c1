//! `afford render`: one scene as RGB PNG, and optionally its mask PNG, depth `.npy` and camera
//! JSON.

use std::io::Cursor;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use crate::env_config::SceneArgs;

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

/// PNG bytes of an RGB image.
pub(crate) fn png_rgb(width: u32, height: u32, rgb: &[u8]) -> Result<Vec<u8>> {
    let image = image::RgbImage::from_raw(width, height, rgb.to_vec())
        .context("RGB buffer does not match the image size")?;
    let mut bytes = Vec::new();
    image.write_to(&mut Cursor::new(&mut bytes), image::ImageFormat::Png)?;
    Ok(bytes)
}

/// PNG bytes of an 8-bit grey image.
pub(crate) fn png_grey(width: u32, height: u32, grey: &[u8]) -> Result<Vec<u8>> {
    let image = image::GrayImage::from_raw(width, height, grey.to_vec())
        .context("grey buffer does not match the image size")?;
    let mut bytes = Vec::new();
    image.write_to(&mut Cursor::new(&mut bytes), image::ImageFormat::Png)?;
    Ok(bytes)
}

/// Refuses an output path whose extension is not `ext`.
pub(crate) fn require_extension(path: &Path, ext: &str, what: &str) -> Result<()> {
    let ok = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case(ext));
    if !ok {
        bail!("{}: {what} must be a .{ext} file", path.display());
    }
    Ok(())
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
    let rgb = png_rgb(obs.width, obs.height, &obs.rgb)?;
    let mask = match &args.mask {
        Some(_) => {
            let grey: Vec<u8> = obs
                .mask
                .iter()
                .map(|m| if *m != 0 { 255 } else { 0 })
                .collect();
            Some(png_grey(obs.width, obs.height, &grey)?)
        }
        None => None,
    };
    let depth = match &args.depth {
        Some(_) => Some(crate::npy::to_bytes(
            &[obs.height as usize, obs.width as usize],
            &obs.depth,
        )?),
        None => None,
    };
    crate::io::write_atomic(&args.out, &rgb)?;
    if let (Some(path), Some(bytes)) = (&args.mask, &mask) {
        crate::io::write_atomic(path, bytes)?;
    }
    if let (Some(path), Some(bytes)) = (&args.depth, &depth) {
        crate::io::write_atomic(path, bytes)?;
    }
    if let Some(path) = &args.camera {
        crate::io::write_json_atomic(path, &obs.camera)?;
    }
    Ok(())
}
