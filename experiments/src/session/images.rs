//! The images of a session's decisions, stored in its folder: `images/<trial>.png` (RGB),
//! beside it `<trial>-depth.npy` and `<trial>-camera.json` where the image had depth, and
//! `<trial>-mask.png` (0 background, 255 object) where it had a mask. A resumed session rebuilds
//! its world from them: the first image sets the model's standardisation, the pending one is
//! the scene the next outcome is described on.

use afford_agent::SceneImage;
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};

use crate::io::write_all_atomic;
use crate::io::{npy, png};

/// The folder of the images inside a session folder.
pub const IMAGES_DIR: &str = "images";

/// The path of `trial`'s file with `suffix` (`.png`, `-depth.npy`, …) in the session `dir`.
fn file(dir: &Path, trial: usize, suffix: &str) -> PathBuf {
    dir.join(IMAGES_DIR).join(format!("{trial:06}{suffix}"))
}

/// Writes `image` as the images of `trial`, each file atomically, the RGB last (its presence
/// marks the set whole).
pub fn store(dir: &Path, trial: usize, image: &SceneImage) -> Result<()> {
    std::fs::create_dir_all(dir.join(IMAGES_DIR))
        .with_context(|| format!("{}: cannot create", dir.join(IMAGES_DIR).display()))?;
    let (width, height) = (image.width, image.height);
    let mut files: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    if let Some((depth, camera)) = &image.depth {
        let shape = [height as usize, width as usize];
        files.push((
            file(dir, trial, "-depth.npy"),
            npy::to_bytes(&shape, depth)?,
        ));
        files.push((
            file(dir, trial, "-camera.json"),
            serde_json::to_vec_pretty(camera)?,
        ));
    }
    if let Some(mask) = &image.mask {
        let grey = mask.iter().map(|&m| if m { 255 } else { 0 }).collect();
        files.push((
            file(dir, trial, "-mask.png"),
            png::encode_grey(width, height, grey)?,
        ));
    }
    files.push((
        file(dir, trial, ".png"),
        png::encode_rgb(width, height, image.rgb.clone())?,
    ));
    let refs: Vec<(&Path, &[u8])> = files
        .iter()
        .map(|(p, b)| (p.as_path(), b.as_slice()))
        .collect();
    write_all_atomic(&refs)
}

/// The images of `trial` as [`store`] wrote them.
pub fn load(dir: &Path, trial: usize) -> Result<SceneImage> {
    let rgb_path = file(dir, trial, ".png");
    let (rgb, width, height) = read_rgb(&rgb_path)?;
    let depth_path = file(dir, trial, "-depth.npy");
    let depth = if depth_path.exists() {
        let camera_path = file(dir, trial, "-camera.json");
        let (depth, camera) = crate::io::depth_input::read(
            &depth_path,
            &camera_path,
            width as usize,
            height as usize,
        )?;
        Some((depth, camera))
    } else {
        None
    };
    let mask_path = file(dir, trial, "-mask.png");
    let mask = if mask_path.exists() {
        Some(read_mask(&mask_path, width, height)?)
    } else {
        None
    };
    Ok(SceneImage {
        width,
        height,
        rgb,
        depth,
        mask,
    })
}

/// The image of the files a caller names: the RGB image, its depth with the camera that took
/// it (both or neither), and its object mask, each checked against the RGB's size.
pub fn from_files(
    rgb: &Path,
    depth: Option<&Path>,
    camera: Option<&Path>,
    mask: Option<&Path>,
) -> Result<SceneImage> {
    let (rgb, width, height) = read_rgb(rgb)?;
    let depth = match (depth, camera) {
        (Some(depth), Some(camera)) => Some(crate::io::depth_input::read(
            depth,
            camera,
            width as usize,
            height as usize,
        )?),
        (None, None) => None,
        (Some(_), None) => bail!("--depth needs --camera C.json, which turns depth into height"),
        (None, Some(_)) => bail!("--camera goes with --depth D.npy"),
    };
    let mask = mask
        .map(|path| read_mask(path, width, height))
        .transpose()?;
    Ok(SceneImage {
        width,
        height,
        rgb,
        depth,
        mask,
    })
}

/// An image file as 8-bit RGB: its bytes, width and height.
pub fn read_rgb(path: &Path) -> Result<(Vec<u8>, u32, u32)> {
    let image = image::open(path)
        .with_context(|| format!("{}: not a readable image", path.display()))?
        .to_rgb8();
    let (width, height) = image.dimensions();
    Ok((image.into_raw(), width, height))
}

/// A mask image (any format `image` reads; a pixel is object where its grey level is not 0)
/// of a `width × height` image.
pub fn read_mask(path: &Path, width: u32, height: u32) -> Result<Vec<bool>> {
    let image = image::open(path)
        .with_context(|| format!("{}: not a readable image", path.display()))?
        .to_luma8();
    if image.dimensions() != (width, height) {
        let (w, h) = image.dimensions();
        bail!(
            "{}: the mask is {w}×{h}, the image {width}×{height}",
            path.display()
        );
    }
    Ok(image.into_raw().into_iter().map(|g| g != 0).collect())
}
