//! Training trials carried onto another scene of the same object: the grasped surface point in the object's frame, re-posed and re-projected.
//!
//! Every training trial is its own scene, so a Fig. 7 picture would carry a single mark. The
//! paper's pictures show many trials on one image; here each trial's grasped point (the
//! surface point under its actual pixel) is expressed in the object's own frame, moved with
//! the pictured scene's object pose, and projected with its camera. It is marked only where
//! that scene's depth shows the point itself (not a surface in front of it), so points on
//! faces hidden by a different resting pose drop out.

use afford_agent::{GraspWorld, TrialRecord, World};
use afford_env::Observation;
use anyhow::Result;

use crate::figures::heatmap::{Mark, MarkKind};

/// How far (metres, along the optical axis) a carried point may lie from the pictured surface
/// and still count as visible.
const VISIBLE_TOLERANCE: f64 = 0.006;

/// A trial's grasped point in its object's frame, and its outcome.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectPoint {
    /// Coordinates in the object's frame, metres.
    pub local: [f64; 3],
    /// Whether the trial succeeded.
    pub success: bool,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Rotates `v` by the scaled axis `axis` (angle = its length), by Rodrigues' formula.
fn rotate(axis: [f64; 3], v: [f64; 3]) -> [f64; 3] {
    let angle = dot(axis, axis).sqrt();
    if angle == 0.0 {
        return v;
    }
    let k = axis.map(|c| c / angle);
    let (s, c) = angle.sin_cos();
    let kxv = [
        k[1] * v[2] - k[2] * v[1],
        k[2] * v[0] - k[0] * v[2],
        k[0] * v[1] - k[1] * v[0],
    ];
    let kv = dot(k, v);
    std::array::from_fn(|i| v[i] * c + kxv[i] * s + k[i] * kv * (1.0 - c))
}

/// The object-frame points of `records`' trials: each scene is reset in `world`, and the trial
/// counts when its actual pixel lies on the object there.
pub fn object_points(world: &GraspWorld, records: &[&TrialRecord]) -> Result<Vec<ObjectPoint>> {
    let mut w = world.clone();
    let mut points = Vec::new();
    for record in records.iter().filter(|r| r.is_data()) {
        let Some(pixel) = record.actual_pixel else {
            continue;
        };
        w.reset(record.scene_seed)?;
        let on_object = w
            .mask()
            .is_some_and(|m| m[(pixel[1] * w.size().0 + pixel[0]) as usize]);
        let Some(point) = w.env().point_at(pixel).filter(|_| on_object) else {
            continue;
        };
        let (translation, axis) = w.env().object_pose();
        points.push(ObjectPoint {
            local: rotate(axis.map(|c| -c), sub(point, translation)),
            success: record.success,
        });
    }
    Ok(points)
}

/// The marks of `points` visible in the scene `world` currently shows.
pub fn marks_in_scene(world: &GraspWorld, points: &[ObjectPoint]) -> Vec<Mark> {
    let (translation, axis) = world.env().object_pose();
    let obs: &Observation = world.observation();
    let camera = &obs.camera;
    points
        .iter()
        .filter_map(|p| {
            let moved = rotate(axis, p.local);
            let point = std::array::from_fn(|i| moved[i] + translation[i]);
            let uv = camera.project(point)?;
            let [u, v] = camera.pixel_of(uv)?;
            let index = (v * obs.width + u) as usize;
            let depth = dot(sub(point, camera.position), camera.axis(2));
            let seen = f64::from(obs.depth[index]);
            let visible = obs.mask[index] != 0 && (depth - seen).abs() <= VISIBLE_TOLERANCE;
            visible.then_some(Mark {
                at: uv,
                kind: if p.success {
                    MarkKind::Success
                } else {
                    MarkKind::Failure
                },
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_by_a_scaled_axis() {
        let quarter = [0.0, std::f64::consts::FRAC_PI_2, 0.0];
        let r = rotate(quarter, [1.0, 0.0, 0.0]);
        assert!((r[0]).abs() < 1e-12 && (r[2] + 1.0).abs() < 1e-12, "{r:?}");
        let back = rotate(quarter.map(|c| -c), r);
        assert!(sub(back, [1.0, 0.0, 0.0]).iter().all(|c| c.abs() < 1e-12));
        assert_eq!(rotate([0.0; 3], [1.0, 2.0, 3.0]), [1.0, 2.0, 3.0]);
    }
}
