//! A depth image and its camera read from the files `afford render --depth --camera` writes
//! (float32 `.npy` of shape (H, W), metres along the optical axis, and the camera's JSON), for
//! the descriptor channels that need depth (`afford features`, `afford map`).

use afford_agent::{Channel, FeatureParams};
use afford_env::Camera;
use anyhow::{Context, Result, anyhow, bail};
use std::path::Path;

use crate::io::npy;

/// The depth image and camera that `features` need for a `width × height` image: read from
/// `depth` and `camera` when the channels include depth (refused, naming `needed_by`, when
/// either file is not given), `None` otherwise.
pub fn for_channels(
    features: &FeatureParams,
    depth: Option<&Path>,
    camera: Option<&Path>,
    (width, height): (usize, usize),
    needed_by: &str,
) -> Result<Option<(Vec<f32>, Camera)>> {
    if !features.channels.contains(&Channel::Depth) {
        return Ok(None);
    }
    let (Some(depth), Some(camera)) = (depth, camera) else {
        bail!("{needed_by}: the depth channel needs --depth D.npy and --camera C.json");
    };
    read(depth, camera, width, height).map(Some)
}

/// The depth image at `depth` and the camera at `camera`, checked against a `width × height`
/// image: the depth's shape and the camera's size must both be the image's, and every depth at
/// least 0 (`+inf` a miss; a negative or NaN depth is refused, naming its pixel).
pub fn read(
    depth: &Path,
    camera: &Path,
    width: usize,
    height: usize,
) -> Result<(Vec<f32>, Camera)> {
    let (shape, values) = npy::read(depth)?;
    if shape != [height, width] {
        bail!(
            "{}: the depth image has shape {shape:?}, the image is {height}×{width} (H×W)",
            depth.display()
        );
    }
    if let Some((i, d)) = values
        .iter()
        .enumerate()
        .find(|(_, d)| d.is_nan() || **d < 0.0)
    {
        bail!(
            "{}: the depth at pixel [{}, {}] is {d}: depths are metres along the optical axis, \
             at least 0 (+inf where the ray meets nothing)",
            depth.display(),
            i % width,
            i / width
        );
    }
    let text = std::fs::read_to_string(camera)
        .with_context(|| format!("{}: cannot read", camera.display()))?;
    let model: Camera = serde_json::from_str(&text).map_err(|e| {
        anyhow!(
            "{}:{}:{}: not a camera file: {e}",
            camera.display(),
            e.line(),
            e.column()
        )
    })?;
    if (model.width as usize, model.height as usize) != (width, height) {
        bail!(
            "{}: the camera is {}×{}, the image {width}×{height}",
            camera.display(),
            model.width,
            model.height
        );
    }
    Ok((values, model))
}
