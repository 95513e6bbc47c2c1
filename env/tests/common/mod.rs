//! Helpers shared by the env tests.
#![allow(dead_code)]

use afford_env::{EnvConfig, GraspEnv, Observation};

/// An env showing only `name`.
pub fn env_of(name: &str) -> GraspEnv {
    env_with(name, EnvConfig::default())
}

/// An env showing only `name`, otherwise configured by `config`.
pub fn env_with(name: &str, config: EnvConfig) -> GraspEnv {
    GraspEnv::new(EnvConfig {
        objects: vec![name.to_string()],
        ..config
    })
    .expect("valid config")
}

/// Mask pixels on a grid of `stride`.
pub fn mask_pixels(obs: &Observation, stride: u32) -> Vec<[u32; 2]> {
    let mut out = Vec::new();
    for v in (0..obs.height).step_by(stride as usize) {
        for u in (0..obs.width).step_by(stride as usize) {
            if obs.mask[(v * obs.width + u) as usize] != 0 {
                out.push([u, v]);
            }
        }
    }
    out
}

/// HSV saturation of an RGB pixel.
pub fn saturation(rgb: &[u8]) -> f64 {
    let max = *rgb.iter().max().unwrap_or(&0) as f64;
    let min = *rgb.iter().min().unwrap_or(&0) as f64;
    if max == 0.0 { 0.0 } else { (max - min) / max }
}

/// How many of seeds `0..n` succeed when grasping at the centre of the mask.
pub fn centre_successes(env: &mut GraspEnv, n: u64) -> usize {
    (0..n)
        .filter(|seed| {
            let (obs, _) = env.reset(Some(*seed));
            let pixel = obs.mask_centre().expect("object visible");
            env.step(&afford_env::Action::at(pixel))
                .expect("valid action")
                .info
                .success
        })
        .count()
}
