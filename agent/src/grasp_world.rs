//! The physics world as a [`World`]: the env's `GraspEnv` seen through the learner's
//! saturation channel and 151-filter bank.

use afford_env::{Action, EnvConfig, GraspEnv, Observation};
use afford_learner::features::{FilterBank, saturation};

use crate::error::{AgentError, Result};
use crate::world::{Outcome, World};

/// The simulator with its camera image described by the filter bank. Each reset keeps the
/// observation, its saturation and its mask; descriptors are computed from the saturation at
/// the asked pixels only.
#[derive(Debug, Clone)]
pub struct GraspWorld {
    env: GraspEnv,
    bank: FilterBank,
    observation: Observation,
    saturation: Vec<f32>,
    mask: Vec<bool>,
}

impl GraspWorld {
    /// The world of `config` (checked by the env), showing its first scene.
    pub fn new(config: EnvConfig) -> Result<Self> {
        let env = GraspEnv::new(config)?;
        let observation = env.observation().clone();
        let bank = FilterBank::new(observation.width as usize, observation.height as usize)?;
        let mut world = Self {
            env,
            bank,
            observation,
            saturation: Vec::new(),
            mask: Vec::new(),
        };
        world.look()?;
        Ok(world)
    }

    /// Computes the saturation and mask of the stored observation.
    fn look(&mut self) -> Result<()> {
        let obs = &self.observation;
        self.saturation = saturation(&obs.rgb, obs.width as usize, obs.height as usize)?;
        self.mask = obs.mask.iter().map(|&id| id != 0).collect();
        Ok(())
    }

    /// The env.
    pub fn env(&self) -> &GraspEnv {
        &self.env
    }

    /// The observation of the last reset.
    pub fn observation(&self) -> &Observation {
        &self.observation
    }

    /// The filter bank.
    pub fn bank(&self) -> &FilterBank {
        &self.bank
    }
}

impl World for GraspWorld {
    fn reset(&mut self, scene_seed: u64) -> Result<String> {
        let (observation, info) = self.env.reset(Some(scene_seed));
        self.observation.clone_from(observation);
        self.look()?;
        Ok(info.object)
    }

    fn size(&self) -> (u32, u32) {
        (self.observation.width, self.observation.height)
    }

    fn saturation(&self) -> &[f32] {
        &self.saturation
    }

    fn mask(&self) -> Option<&[bool]> {
        Some(&self.mask)
    }

    fn num_features(&self) -> usize {
        afford_learner::features::NUM_FEATURES
    }

    fn describe(&self, pixels: &[[u32; 2]], features: &[usize]) -> Result<Vec<f64>> {
        Ok(self.bank.descriptors(&self.saturation, pixels, features)?)
    }

    fn control_noise(&self) -> f64 {
        self.env.config().noise
    }

    /// Lifts the pixel to the 3-D point its depth gives, moves it by `offset` along world x
    /// and z (the table plane; y is up), and projects it back. A pixel with no depth (the ray
    /// meets nothing) stays where it is.
    fn offset_pixel(&self, pixel: [u32; 2], offset: [f64; 2]) -> [u32; 2] {
        let obs = &self.observation;
        let index = pixel[1] as usize * obs.width as usize + pixel[0] as usize;
        let depth = f64::from(obs.depth.get(index).copied().unwrap_or(f32::INFINITY));
        if !depth.is_finite() {
            return pixel;
        }
        let camera = &obs.camera;
        let (dir, cosine) = camera.ray_at(f64::from(pixel[0]) + 0.5, f64::from(pixel[1]) + 0.5);
        let distance = depth / cosine;
        let point = [
            camera.position[0] + dir[0] * distance + offset[0],
            camera.position[1] + dir[1] * distance,
            camera.position[2] + dir[2] * distance + offset[1],
        ];
        match camera.project(point) {
            Some([u, v]) => [
                u.floor().clamp(0.0, f64::from(obs.width - 1)) as u32,
                v.floor().clamp(0.0, f64::from(obs.height - 1)) as u32,
            ],
            None => pixel,
        }
    }

    fn grasp(&mut self, pixel: [u32; 2]) -> Result<Outcome> {
        let step = self.env.step(&Action { pixel })?;
        let info = step.info;
        Ok(Outcome {
            success: info.success,
            reason: info.reason,
            actual_pixel: info.actual_pixel,
            lift: info.lift,
        })
    }
}

impl From<afford_env::EnvError> for AgentError {
    fn from(e: afford_env::EnvError) -> Self {
        AgentError::World(e.to_string())
    }
}

impl From<afford_learner::features::FeatureError> for AgentError {
    fn from(e: afford_learner::features::FeatureError) -> Self {
        AgentError::World(e.to_string())
    }
}
