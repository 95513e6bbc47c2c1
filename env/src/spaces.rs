//! Action and observation spaces, as in Gymnasium: `sample` and `contains`.

use rand::{Rng, RngExt};
use serde::Serialize;

use crate::action::Action;
use crate::error::EnvError;
use crate::observation::Observation;

/// The pixels of a `width` x `height` image (Gymnasium's `MultiDiscrete([width, height])`), each
/// with a yaw in [0, π) (see [`Action`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ActionSpace {
    /// Image width: `u < width`.
    pub width: u32,
    /// Image height: `v < height`.
    pub height: u32,
}

impl ActionSpace {
    /// A uniformly random pixel, the hand unturned.
    pub fn sample(&self, rng: &mut impl Rng) -> Action {
        Action::at([
            rng.random_range(0..self.width),
            rng.random_range(0..self.height),
        ])
    }

    /// Whether the action's pixel is inside the image and its yaw in [0, π).
    pub fn contains(&self, action: &Action) -> bool {
        self.contains_pixel(action.pixel) && action.check_yaw().is_ok()
    }

    fn contains_pixel(&self, pixel: [u32; 2]) -> bool {
        pixel[0] < self.width && pixel[1] < self.height
    }

    /// `Ok` if the action is in the space, else an error stating the bounds or naming the yaw.
    pub fn check(&self, action: &Action) -> Result<(), EnvError> {
        if self.contains_pixel(action.pixel) {
            action.check_yaw()
        } else {
            Err(EnvError::ActionOutOfSpace {
                u: action.pixel[0],
                v: action.pixel[1],
                width: self.width,
                height: self.height,
            })
        }
    }
}

/// Observations of a `width` x `height` camera: RGB bytes, depth that is positive (or +inf),
/// and mask ids among `ids` or 0.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ObservationSpace {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// The object ids a mask may hold besides 0.
    pub ids: Vec<u8>,
}

impl ObservationSpace {
    /// A random element of the space (random bytes, depths and ids; the camera is a nominal
    /// default one), for testing consumers of observations.
    pub fn sample(&self, rng: &mut impl Rng) -> Observation {
        let n = (self.width * self.height) as usize;
        let config = crate::config::CameraConfig {
            width: self.width,
            height: self.height,
            ..Default::default()
        };
        Observation {
            width: self.width,
            height: self.height,
            rgb: (0..3 * n).map(|_| rng.random::<u8>()).collect(),
            depth: (0..n)
                .map(|_| {
                    if rng.random_bool(0.1) {
                        f32::INFINITY
                    } else {
                        rng.random_range(0.05f32..3.0)
                    }
                })
                .collect(),
            mask: (0..n)
                .map(|_| {
                    if self.ids.is_empty() || rng.random_bool(0.5) {
                        0
                    } else {
                        self.ids[rng.random_range(0..self.ids.len())]
                    }
                })
                .collect(),
            camera: crate::camera::Camera::nominal(&config),
        }
    }

    /// Whether `obs` has this space's size and valid contents.
    pub fn contains(&self, obs: &Observation) -> bool {
        let n = (self.width * self.height) as usize;
        obs.width == self.width
            && obs.height == self.height
            && obs.camera.width == self.width
            && obs.camera.height == self.height
            && obs.rgb.len() == 3 * n
            && obs.depth.len() == n
            && obs.mask.len() == n
            && obs.depth.iter().all(|d| *d > 0.0 && !d.is_nan())
            && obs.mask.iter().all(|m| *m == 0 || self.ids.contains(m))
    }
}
