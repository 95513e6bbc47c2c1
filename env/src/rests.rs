//! Rest poses of an object that gives none, and the catalogue in use, whose every object has
//! its rests. They live above the catalogue because finding them runs the world: parsing a
//! catalogue runs no physics.
//!
//! An object's rests are found by being dropped onto the table from [`DROPS`] orientations
//! drawn from the seed tree (`labelled("rest/<object>")`, `nth(i)` for drop i), each simulated
//! until it lies still, and grouped by the direction of world up in the object's frame (so two
//! poses that differ by a yaw about the vertical are one), within [`GROUP_TOLERANCE_DEG`].
//! Each group becomes a rest whose weight is its share of the drops, most frequent first.
//!
//! The drops run with damping on the object (linear 1/s, angular 2/s): it changes how fast a
//! pose is reached, not which poses are stable, and stops a lying cylinder from rolling off.

use std::path::Path;
use std::sync::Arc;

use afford_seeds::Seed;
use rand_distr::{Distribution, StandardNormal};
use rapier3d::prelude::RigidBodyHandle;

use crate::catalogue::{Catalogue, Geometry, ObjectSpec, Rest};
use crate::config::EnvConfig;
use crate::error::EnvError;
use crate::math::{Pose, Rotation, Vec3, arr3};
use crate::world::{PreparedObject, build_world, lowest_point};

/// Number of drops.
pub(crate) const DROPS: u64 = 64;
/// Largest angle between the up directions of two poses of one group, degrees.
pub(crate) const GROUP_TOLERANCE_DEG: f64 = 10.0;
/// Height of the lowest point above the table at release, metres.
const RELEASE_HEIGHT: f32 = 0.02;
/// Longest simulated time of one drop, seconds.
const MAX_TIME: f64 = 4.0;
/// Speeds under which the object counts as still (m/s, rad/s), for [`STILL_STEPS`] steps.
const STILL_SPEED: (f32, f32) = (2e-3, 2e-2);
const STILL_STEPS: usize = 30;

impl Catalogue {
    /// The catalogue in use for a world: the built-in one, or with `user` (a catalogue file,
    /// [`Catalogue::load_file`]) laid over it, every object with its rests.
    pub fn resolve(user: Option<&Path>) -> Result<Arc<Catalogue>, EnvError> {
        let builtin = Self::builtin()?;
        let Some(path) = user else {
            return Ok(builtin);
        };
        let objects = Self::load_file(path)?
            .into_iter()
            .map(with_rests)
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Arc::new(builtin.overlaid(path, objects)?))
    }
}

/// `spec` with its rests: found by dropping it if it gives none.
pub(crate) fn with_rests(mut spec: ObjectSpec) -> Result<ObjectSpec, EnvError> {
    if spec.rests.is_empty() {
        spec.rests = computed_rests(&spec)?;
    }
    Ok(spec)
}

/// The rest poses of `spec` found by dropping it, kept in the derived store under the whole
/// entry and its meshes' fingerprints; an error if no drop stays on the table.
fn computed_rests(spec: &ObjectSpec) -> Result<Vec<Rest>, EnvError> {
    let mut key = format!(
        "rests\u{1f}{}",
        serde_json::to_string(spec).map_err(|e| EnvError::InvalidArgument(e.to_string()))?
    );
    for part in &spec.parts {
        if let Geometry::Mesh(mesh) = &part.geometry {
            key.push('\u{1f}');
            key.push_str(&crate::mesh::fingerprint(&mesh.file)?);
        }
    }
    crate::mesh::derived(&key, || dropped_rests(spec))
}

/// The rest poses of `spec` found by dropping it.
fn dropped_rests(spec: &ObjectSpec) -> Result<Vec<Rest>, EnvError> {
    let config = EnvConfig::default().validate()?;
    let object = PreparedObject::new(spec.clone(), 0)?;
    let seed = Seed::labelled(&format!("rest/{}", spec.name));
    let cos_tolerance = GROUP_TOLERANCE_DEG.to_radians().cos() as f32;
    // Per group: the sum of its up directions and its count.
    let mut groups: Vec<(Vec3, usize)> = Vec::new();
    for i in 0..DROPS {
        let mut rng = seed.nth(i).rng();
        let q: [f32; 4] = std::array::from_fn(|_| {
            let x: f64 = StandardNormal.sample(&mut rng);
            x as f32
        });
        let rotation = Rotation::from_xyzw(q[0], q[1], q[2], q[3]).normalize();
        let lowest = lowest_point(
            spec,
            &object.shapes,
            &Pose::from_parts(Vec3::ZERO, rotation),
        );
        let start = Pose::from_parts(Vec3::new(0.0, RELEASE_HEIGHT - lowest, 0.0), rotation);
        let Some(end) = drop_once(&config, &object, &start) else {
            continue;
        };
        let up = end.rotation.inverse() * Vec3::Y;
        match groups
            .iter_mut()
            .find(|(sum, _)| sum.normalize().dot(up) >= cos_tolerance)
        {
            Some((sum, count)) => {
                *sum += up;
                *count += 1;
            }
            None => groups.push((up, 1)),
        }
    }
    let total: usize = groups.iter().map(|g| g.1).sum();
    if total == 0 {
        return Err(EnvError::InvalidArgument(format!(
            "object `{}`: no drop came to rest on the table, so it has no rest pose; give [[object.rest]]",
            spec.name
        )));
    }
    // Stable: equal counts keep the order of first appearance.
    groups.sort_by_key(|g| std::cmp::Reverse(g.1));
    Ok(groups
        .iter()
        .enumerate()
        .map(|(k, (sum, count))| Rest {
            name: format!("drop_{}", k + 1),
            rotation: arr3(Rotation::from_rotation_arc(sum.normalize(), Vec3::Y).to_scaled_axis()),
            weight: *count as f64 / total as f64,
        })
        .collect())
}

/// The pose in which `object` released at `start` comes to rest, or `None` if it leaves the
/// table or is still moving after [`MAX_TIME`].
fn drop_once(
    config: &crate::config::ValidEnvConfig,
    object: &PreparedObject,
    start: &Pose,
) -> Option<Pose> {
    let (mut world, handles) = build_world(config, object, start);
    let body: RigidBodyHandle = handles.object;
    world.bodies[body].set_linear_damping(1.0);
    world.bodies[body].set_angular_damping(2.0);
    let steps = (MAX_TIME / config.dt).ceil() as usize;
    let mut still = 0;
    for _ in 0..steps {
        world.step();
        let b = &world.bodies[body];
        if b.translation().y < -0.05 {
            return None;
        }
        let calm = b.linvel().length() < STILL_SPEED.0 && b.angvel().length() < STILL_SPEED.1;
        still = if calm { still + 1 } else { 0 };
        if still >= STILL_STEPS {
            return Some(*b.position());
        }
    }
    None
}
