//! The pinhole camera: intrinsics, pose, projection of points and rays through pixels.

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::config::CameraConfig;

/// A pinhole camera. Camera frame: x to the right of the image, y down, z along the optical
/// axis (OpenCV convention). `rotation` is row-major and maps camera to world coordinates:
/// `world = rotation * camera + position`; its columns are the camera axes in the world (y up,
/// table top at y = 0). Pixel (u, v) covers [u, u+1) x [v, v+1) and its centre is (u+0.5, v+0.5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    /// Focal length along x, pixels.
    pub fx: f64,
    /// Focal length along y, pixels.
    pub fy: f64,
    /// Principal point, column.
    pub cx: f64,
    /// Principal point, row.
    pub cy: f64,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Optical centre in the world, metres.
    pub position: [f64; 3],
    /// Camera-to-world rotation, row-major.
    pub rotation: [[f64; 3]; 3],
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn normalise(a: [f64; 3]) -> [f64; 3] {
    let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    [a[0] / n, a[1] / n, a[2] / n]
}

/// The point the camera aims at, a little above the table so that objects sit in the middle.
const AIM: [f64; 3] = [0.0, 0.03, 0.0];

impl Camera {
    /// A camera looking from `position` at `target`, image up towards world +y.
    pub fn look_at(
        config: &CameraConfig,
        width: u32,
        height: u32,
        position: [f64; 3],
        target: [f64; 3],
    ) -> Self {
        let forward = normalise(sub(target, position));
        let right = normalise(cross(forward, [0.0, 1.0, 0.0]));
        let down = cross(forward, right);
        let fy = 0.5 * height as f64 / (0.5 * config.fov_y_deg.to_radians()).tan();
        Self {
            fx: fy,
            fy,
            cx: 0.5 * width as f64,
            cy: 0.5 * height as f64,
            width,
            height,
            position,
            rotation: [
                [right[0], down[0], forward[0]],
                [right[1], down[1], forward[1]],
                [right[2], down[2], forward[2]],
            ],
        }
    }

    /// The nominal camera of `config` (no jitter).
    pub fn nominal(config: &CameraConfig) -> Self {
        Self::jittered(config, [0.0; 6])
    }

    /// The camera of `config` with seeded jitter of its position and aim.
    pub fn random(config: &CameraConfig, rng: &mut impl Rng) -> Self {
        let mut noise = [0.0; 6];
        for n in &mut noise {
            *n = StandardNormal.sample(rng);
        }
        Self::jittered(config, noise)
    }

    fn jittered(config: &CameraConfig, noise: [f64; 6]) -> Self {
        let pitch = config.pitch_deg.to_radians();
        let aim_jitter = config.distance * config.jitter_angle_deg.to_radians();
        let target = std::array::from_fn(|k| AIM[k] + aim_jitter * noise[k]);
        let position = std::array::from_fn(|k| {
            let nominal = [0.0, pitch.sin(), pitch.cos()][k] * config.distance + AIM[k];
            nominal + config.jitter_position * noise[3 + k]
        });
        Self::look_at(config, config.width, config.height, position, target)
    }

    /// The column `k` of the rotation: camera axis `k` in the world.
    pub fn axis(&self, k: usize) -> [f64; 3] {
        [
            self.rotation[0][k],
            self.rotation[1][k],
            self.rotation[2][k],
        ]
    }

    /// The continuous image position `[u, v]` of a world point, or `None` if the point is not in
    /// front of the camera (it may lie outside the image).
    pub fn project(&self, point: [f64; 3]) -> Option<[f64; 2]> {
        let d = sub(point, self.position);
        let r = &self.rotation;
        let c: [f64; 3] = std::array::from_fn(|k| r[0][k] * d[0] + r[1][k] * d[1] + r[2][k] * d[2]);
        if c[2] <= 1e-9 {
            return None;
        }
        Some([
            self.fx * c[0] / c[2] + self.cx,
            self.fy * c[1] / c[2] + self.cy,
        ])
    }

    /// The ray through the centre of `pixel` `[u, v]`: origin (the optical centre) and unit
    /// direction, in the world.
    pub fn ray(&self, pixel: [u32; 2]) -> ([f64; 3], [f64; 3]) {
        let (dir, _) = self.ray_at(pixel[0] as f64 + 0.5, pixel[1] as f64 + 0.5);
        (self.position, dir)
    }

    /// The unit world direction through the continuous image position (u, v), and the cosine
    /// between it and the optical axis (depth = distance × cosine).
    pub fn ray_at(&self, u: f64, v: f64) -> ([f64; 3], f64) {
        let c = [(u - self.cx) / self.fx, (v - self.cy) / self.fy, 1.0];
        let n = (c[0] * c[0] + c[1] * c[1] + 1.0).sqrt();
        let r = &self.rotation;
        let d = std::array::from_fn(|k| (r[k][0] * c[0] + r[k][1] * c[1] + r[k][2]) / n);
        (d, 1.0 / n)
    }

    /// The pixel containing a continuous image position, if inside the image.
    pub fn pixel_of(&self, uv: [f64; 2]) -> Option<[u32; 2]> {
        let inside =
            uv[0] >= 0.0 && uv[1] >= 0.0 && uv[0] < self.width as f64 && uv[1] < self.height as f64;
        inside.then(|| [uv[0] as u32, uv[1] as u32])
    }
}
