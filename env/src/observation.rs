//! What the camera gives: the observation of a scene (RGB, depth, mask and the camera), and the
//! RGB frames of a trial with the hand drawn.

use serde::Serialize;

use crate::camera::Camera;

/// What the camera sees: RGB, depth and mask from the same rays, and the camera model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Observation {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Row-major RGB, `height * width * 3` bytes.
    pub rgb: Vec<u8>,
    /// Row-major depth along the optical axis, metres; `+inf` where the ray meets nothing.
    pub depth: Vec<f32>,
    /// Row-major object id per pixel (catalogue index + 1); 0 on table and background.
    pub mask: Vec<u8>,
    /// The camera.
    pub camera: Camera,
}

impl Observation {
    /// An observation of `camera` with no pixels yet, for the renderer to fill.
    pub(crate) fn empty(camera: Camera) -> Self {
        Self {
            width: camera.width,
            height: camera.height,
            rgb: Vec::new(),
            depth: Vec::new(),
            mask: Vec::new(),
            camera,
        }
    }

    /// The pixel at the centroid of the object's mask (rounded down), if the object is in view.
    /// The centroid of a non-convex silhouette may fall off the mask.
    pub fn mask_centre(&self) -> Option<[u32; 2]> {
        let (mut su, mut sv, mut n) = (0u64, 0u64, 0u64);
        for (i, m) in self.mask.iter().enumerate() {
            if *m != 0 {
                su += i as u64 % self.width as u64;
                sv += i as u64 / self.width as u64;
                n += 1;
            }
        }
        let u = su.checked_div(n)?;
        let v = sv.checked_div(n)?;
        Some([u as u32, v as u32])
    }
}

/// One RGB frame of a trial, with the hand drawn (`step_with_frames`).
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Simulated time since the fingers started closing, seconds.
    pub time: f64,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Row-major RGB.
    pub rgb: Vec<u8>,
}
