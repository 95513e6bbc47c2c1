//! A world whose images come from the caller: a camera image (and, where known, its depth,
//! camera and object mask) handed in decision by decision, seen through [`Perception`] as the
//! simulator's images are. The caller grasps in its own world (a robot, another simulator)
//! and reports the outcome, so this world never grasps: an ask/tell session drives
//! [`crate::Explorer::decide_next`] and [`crate::Explorer::record_outcome`] on it.

use afford_env::{Action, Camera};

use crate::error::{AgentError, Result};
use crate::grasp_world::offset_on_table;
use crate::perception::{DepthImage, FeatureParams, Perception, View};
use crate::world::{Outcome, World};

/// One image from outside: `width × height` RGB bytes, row-major, with the depth image
/// (metres along the optical axis, `+inf` for a miss) and the camera that took it, and the
/// object mask, each where the caller has it.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneImage {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// RGB bytes, `width × height × 3`.
    pub rgb: Vec<u8>,
    /// Depth and camera, if known (the depth channel and a turning hand need them).
    pub depth: Option<(Vec<f32>, Camera)>,
    /// The object mask, if known (used by the candidates with `use_mask`).
    pub mask: Option<Vec<bool>>,
}

/// The caller's images seen through [`Perception`]; every image has the first one's size.
#[derive(Debug, Clone)]
pub struct ImageWorld {
    perception: Perception,
    image: SceneImage,
    view: View,
    noise: f64,
}

impl ImageWorld {
    /// The world showing `image`, described through the channels of `features`, with control
    /// noise σ `noise` (metres on the table plane; used by noise-aware scoring only).
    pub fn new(image: SceneImage, features: &FeatureParams, noise: f64) -> Result<Self> {
        let perception = Perception::new(image.width, image.height, features)?;
        let view = see(&perception, &image)?;
        Ok(Self {
            perception,
            image,
            view,
            noise,
        })
    }

    /// Shows `image` instead, refused unless it has the first image's size.
    pub fn show(&mut self, image: SceneImage) -> Result<()> {
        let first = (self.image.width, self.image.height);
        if (image.width, image.height) != first {
            return Err(AgentError::BadParameter {
                name: "image",
                problem: format!(
                    "{}×{} pixels, the session's images are {}×{}",
                    image.width, image.height, first.0, first.1
                ),
            });
        }
        self.view = see(&self.perception, &image)?;
        self.image = image;
        Ok(())
    }

    /// The image shown.
    pub fn image(&self) -> &SceneImage {
        &self.image
    }
}

/// The view of `image`: its RGB with its depth and camera, and its mask when it has one.
fn see(perception: &Perception, image: &SceneImage) -> Result<View> {
    let expected = image.width as usize * image.height as usize * 3;
    if image.rgb.len() != expected {
        return Err(AgentError::BadParameter {
            name: "image",
            problem: format!(
                "{} bytes for a {}×{} RGB image",
                image.rgb.len(),
                image.width,
                image.height
            ),
        });
    }
    let depth = image
        .depth
        .as_ref()
        .map(|(depth, camera)| DepthImage { depth, camera });
    let view = perception.look_at(&image.rgb, depth)?;
    match &image.mask {
        Some(mask) => view.with_mask(mask.clone()),
        None => Ok(view),
    }
}

impl World for ImageWorld {
    /// The scene is the image shown: nothing to reset, and no object name known.
    fn reset(&mut self, _scene_seed: u64) -> Result<String> {
        Ok(String::new())
    }

    fn size(&self) -> (u32, u32) {
        self.view.size()
    }

    fn saturation(&self) -> &[f32] {
        self.view.saturation()
    }

    fn mask(&self) -> Option<&[bool]> {
        self.view.mask()
    }

    fn num_features(&self) -> usize {
        self.perception.num_features()
    }

    fn describe(&self, pixels: &[[u32; 2]], features: &[usize]) -> Result<Vec<f64>> {
        self.perception.describe(&self.view, pixels, features)
    }

    fn describe_at(&self, actions: &[Action], features: &[usize]) -> Result<Vec<f64>> {
        self.perception.describe_at(&self.view, actions, features)
    }

    fn control_noise(&self) -> f64 {
        self.noise
    }

    /// As in the simulator where the image has depth and camera; without them the pixel stays.
    fn offset_pixel(&self, pixel: [u32; 2], offset: [f64; 2]) -> [u32; 2] {
        match &self.image.depth {
            Some((depth, camera)) => offset_on_table(
                camera,
                depth,
                (self.image.width, self.image.height),
                pixel,
                offset,
            ),
            None => pixel,
        }
    }

    fn grasp(&mut self, _action: Action) -> Result<Outcome> {
        Err(AgentError::BadParameter {
            name: "grasp",
            problem: "a world of images from outside cannot grasp: the caller grasps and \
                      reports the outcome"
                .to_string(),
        })
    }
}
