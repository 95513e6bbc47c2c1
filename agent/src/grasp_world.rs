//! The physics world as a [`World`]: the env's `GraspEnv` seen through the agent's
//! [`Perception`].

use afford_env::{Action, Camera, GraspEnv, Observation, ValidEnvConfig};

use crate::error::Result;
use crate::perception::{FeatureParams, Perception, View};
use crate::world::{Outcome, World};

/// The simulator with its camera image seen through [`Perception`]. Each reset keeps the
/// [`View`] of the env's observation; descriptors are computed at the asked pixels only.
#[derive(Debug, Clone)]
pub struct GraspWorld {
    env: GraspEnv,
    perception: Perception,
    view: View,
}

impl GraspWorld {
    /// The world of `config` described through the channels of `features`, showing its first
    /// scene.
    pub fn new(config: ValidEnvConfig, features: &FeatureParams) -> Result<Self> {
        let env = GraspEnv::from_valid_config(config)?;
        let observation = env.observation();
        let perception = Perception::new(observation.width, observation.height, features)?;
        let view = perception.look(observation)?;
        Ok(Self {
            env,
            perception,
            view,
        })
    }

    /// The env.
    pub fn env(&self) -> &GraspEnv {
        &self.env
    }

    /// The observation of the last reset.
    pub fn observation(&self) -> &Observation {
        self.env.observation()
    }

    /// How the world's images are described.
    pub fn perception(&self) -> &Perception {
        &self.perception
    }

    /// The last reset's image, seen.
    pub fn view(&self) -> &View {
        &self.view
    }
}

impl World for GraspWorld {
    fn reset(&mut self, scene_seed: u64) -> Result<String> {
        let (observation, info) = self.env.reset(Some(scene_seed));
        self.view = self.perception.look(observation)?;
        Ok(info.object)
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
        self.env.config().noise
    }

    fn offset_pixel(&self, pixel: [u32; 2], offset: [f64; 2]) -> [u32; 2] {
        let obs = self.env.observation();
        offset_on_table(
            &obs.camera,
            &obs.depth,
            (obs.width, obs.height),
            pixel,
            offset,
        )
    }

    fn grasp(&mut self, action: Action) -> Result<Outcome> {
        let step = self.env.step(&action)?;
        let info = step.info;
        Ok(Outcome {
            success: info.success,
            reason: info.reason,
            actual_pixel: info.actual_pixel,
            lift: info.lift,
            randomization: info.randomization,
        })
    }
}

/// The pixel of a `width × height` image taken by `camera` with `depth` that the hand reaches
/// aiming at `pixel` with `offset`: the pixel lifted to the 3-D point its depth gives, moved
/// by `offset` along world x and z (the table plane; y is up), and projected back, clamped into
/// the image. A pixel with no depth (the ray meets nothing) stays where it is.
pub fn offset_on_table(
    camera: &Camera,
    depth: &[f32],
    (width, height): (u32, u32),
    pixel: [u32; 2],
    offset: [f64; 2],
) -> [u32; 2] {
    let index = pixel[1] as usize * width as usize + pixel[0] as usize;
    let depth = f64::from(depth.get(index).copied().unwrap_or(f32::INFINITY));
    if !depth.is_finite() {
        return pixel;
    }
    let (dir, cosine) = camera.ray_at(f64::from(pixel[0]) + 0.5, f64::from(pixel[1]) + 0.5);
    let distance = depth / cosine;
    let point = [
        camera.position[0] + dir[0] * distance + offset[0],
        camera.position[1] + dir[1] * distance,
        camera.position[2] + dir[2] * distance + offset[1],
    ];
    match camera.project(point) {
        Some([u, v]) => [
            u.floor().clamp(0.0, f64::from(width - 1)) as u32,
            v.floor().clamp(0.0, f64::from(height - 1)) as u32,
        ],
        None => pixel,
    }
}
