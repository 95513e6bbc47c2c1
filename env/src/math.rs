//! Small geometric helpers shared by the world, the renderer and the controller.

pub use rapier3d::math::{Pose, Rotation, Vector as Vec3};

/// A pose from a translation and an axis-angle rotation vector (radians), both in f64.
pub fn pose_of(translation: [f64; 3], axis_angle: [f64; 3]) -> Pose {
    Pose::from_parts(
        vec3(translation),
        Rotation::from_scaled_axis(vec3(axis_angle)),
    )
}

/// An f32 vector from f64 components.
pub fn vec3(v: [f64; 3]) -> Vec3 {
    Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32)
}

/// f64 components of an f32 vector.
pub fn arr3(v: Vec3) -> [f64; 3] {
    [v.x as f64, v.y as f64, v.z as f64]
}
