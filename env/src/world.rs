//! Scenes: an object at a random stable pose, a jittered camera and light; and the rapier world
//! (table and object) built from a scene.

use std::sync::Arc;

use rand::{Rng, RngExt};
use rand_distr::{Distribution, Normal};
use rapier3d::parry::mass_properties::MassProperties;
use rapier3d::prelude::*;

use crate::camera::Camera;
use crate::catalogue::{Geometry, ObjectSpec};
use crate::config::ValidEnvConfig;
use crate::error::EnvError;
use crate::math::{Pose, Rotation, Vec3, pose_of, vec3};
use crate::mesh::{self, MeshModel};
use crate::randomize::Randomization;
use crate::render::{Light, LocalShape, Solid, TABLE_GREY, TABLE_HALF};

/// Friction of the table top (laminated wood against the objects' materials).
pub const TABLE_FRICTION: f32 = 0.5;
/// Half thickness of the table slab, metres.
const TABLE_HALF_THICKNESS: f32 = 0.025;

/// An object of the catalogue with its shapes built once.
#[derive(Debug, Clone)]
pub(crate) struct PreparedObject {
    pub(crate) spec: ObjectSpec,
    /// Mask id of the object.
    pub(crate) id: u8,
    /// Per part, the contact shape.
    pub(crate) shapes: Vec<SharedShape>,
    /// Per part, the mesh model of a mesh part.
    meshes: Vec<Option<Arc<MeshModel>>>,
    pub(crate) locals: Vec<LocalShape>,
    /// Uniform effective density, kg/m³: mass over the parts' volume.
    pub(crate) density: f32,
    /// The mass properties of the mesh parts, whose colliders carry none (hulls overlap).
    mesh_mass: Option<MassProperties>,
    /// Per rest pose: height of the object's origin above the table when resting so.
    pub(crate) rest_heights: Vec<f32>,
}

impl PreparedObject {
    /// The object `spec` with mask id `id`; an error if one of its meshes cannot be loaded.
    pub(crate) fn new(spec: ObjectSpec, id: u8) -> Result<Self, EnvError> {
        let meshes = spec
            .parts
            .iter()
            .map(|p| match &p.geometry {
                Geometry::Mesh(geometry) => mesh::model(geometry).map(Some),
                _ => Ok(None),
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self::assemble(spec, id, meshes))
    }

    /// This object as one randomised scene draws it: colours shifted, friction and mass scaled,
    /// and every length scaled about the object's origin (a mesh's model scaled with it, its
    /// decomposition kept).
    pub(crate) fn varied(&self, draw: &Randomization) -> Self {
        let mut spec = self.spec.clone();
        spec.friction *= draw.friction_scale.unwrap_or(1.0);
        spec.mass *= draw.mass_scale.unwrap_or(1.0);
        let scale = draw.scale.unwrap_or(1.0);
        for part in &mut spec.parts {
            part.colour = draw.colour(part.colour);
            part.pattern = part.pattern.recoloured(|c| draw.colour(c));
            if scale != 1.0 {
                part.offset = part.offset.map(|x| x * scale);
                part.geometry = part.geometry.scaled(scale);
            }
        }
        if scale != 1.0 {
            spec.size = spec.size.map(|x| x * scale);
        }
        let recolours = draw.hue_shift_deg.is_some() || draw.saturation_scale.is_some();
        let meshes = self
            .meshes
            .iter()
            .map(|m| {
                m.as_ref().map(|model| {
                    if scale == 1.0 && (model.colours.is_empty() || !recolours) {
                        model.clone()
                    } else {
                        Arc::new(model.varied(scale as f32, |c| draw.colour(c)))
                    }
                })
            })
            .collect();
        Self::assemble(spec, self.id, meshes)
    }

    /// The object `spec` with mask id `id` whose mesh parts have the given models.
    fn assemble(spec: ObjectSpec, id: u8, meshes: Vec<Option<Arc<MeshModel>>>) -> Self {
        let shapes: Vec<SharedShape> = spec
            .parts
            .iter()
            .zip(&meshes)
            .map(|(p, m)| {
                m.as_ref()
                    .map_or_else(|| p.shape(), |m| m.collision.clone())
            })
            .collect();
        let locals = spec
            .parts
            .iter()
            .zip(&shapes)
            .zip(&meshes)
            .map(|((p, s), m)| match m {
                Some(model) => LocalShape::Mesh {
                    model: model.clone(),
                },
                None => LocalShape::of(p, s),
            })
            .collect();
        let volume: f32 = shapes
            .iter()
            .zip(&meshes)
            .map(|(s, m)| {
                m.as_ref()
                    .map_or_else(|| s.mass_properties(1.0).mass(), |m| m.volume as f32)
            })
            .sum();
        let density = spec.mass as f32 / volume.max(1e-9);
        let mesh_mass = spec
            .parts
            .iter()
            .zip(&meshes)
            .filter_map(|(p, m)| {
                m.as_ref()
                    .map(|m| m.mass_properties(density).transform_by(&p.local_pose()))
            })
            .reduce(|a, b| a + b);
        let rest_heights = spec
            .rests
            .iter()
            .map(|rest| lowest_point(&spec, &shapes, &pose_of([0.0; 3], rest.rotation)))
            .map(|lowest| -lowest)
            .collect();
        Self {
            density,
            spec,
            id,
            shapes,
            meshes,
            locals,
            mesh_mass,
            rest_heights,
        }
    }

    /// The world pose of each part when the object is at `pose`.
    pub(crate) fn part_poses(&self, pose: &Pose) -> impl Iterator<Item = Pose> + '_ {
        let pose = *pose;
        self.spec.parts.iter().map(move |p| pose * p.local_pose())
    }

    /// The object's parts at `pose`, ready for rendering.
    pub(crate) fn solids(&self, pose: &Pose) -> Vec<Solid> {
        self.part_poses(pose)
            .enumerate()
            .map(|(i, world)| {
                let part = &self.spec.parts[i];
                Solid::new(
                    self.locals[i].clone(),
                    &self.shapes[i],
                    &world,
                    part.colour,
                    part.pattern,
                    self.id,
                )
            })
            .collect()
    }
}

/// The lowest world height of the contact shapes of `spec`'s parts when its frame is at `pose`.
pub(crate) fn lowest_point(spec: &ObjectSpec, shapes: &[SharedShape], pose: &Pose) -> f32 {
    spec.parts
        .iter()
        .zip(shapes)
        .map(|(p, s)| s.compute_aabb(&(*pose * p.local_pose())).mins.y)
        .fold(f32::INFINITY, f32::min)
}

/// One scene: which object, where, and how it is seen.
#[derive(Debug, Clone)]
pub(crate) struct Scene {
    pub(crate) seed: u64,
    pub(crate) object: usize,
    pub(crate) rest: usize,
    pub(crate) pose: Pose,
    pub(crate) camera: Camera,
    pub(crate) light_dir: Vec3,
    /// What `[randomize]` drew for this scene (`None` when nothing is randomised).
    pub(crate) randomization: Option<Randomization>,
}

impl Scene {
    /// A random scene of `objects` under `config`, drawn from `rng`, with the values
    /// `randomization` drew in place of the configured camera and light ones.
    pub(crate) fn random(
        config: &ValidEnvConfig,
        objects: &[PreparedObject],
        seed: u64,
        rng: &mut impl Rng,
        randomization: Option<Randomization>,
    ) -> Self {
        let drawn = randomization.clone().unwrap_or_default();
        let object = rng.random_range(0..objects.len());
        let prepared = &objects[object];
        let total: f64 = prepared.spec.rests.iter().map(|r| r.weight).sum();
        let mut pick = rng.random::<f64>() * total;
        let mut rest = 0;
        for (i, r) in prepared.spec.rests.iter().enumerate() {
            rest = i;
            if pick < r.weight {
                break;
            }
            pick -= r.weight;
        }
        let yaw = rng.random::<f64>() * std::f64::consts::TAU;
        let half = config.workspace;
        let x = if half > 0.0 {
            rng.random_range(-half..=half)
        } else {
            0.0
        };
        let z = if half > 0.0 {
            rng.random_range(-half..=half)
        } else {
            0.0
        };
        let rest_rotation = prepared
            .spec
            .rests
            .get(rest)
            .map(|r| r.rotation)
            .unwrap_or([0.0; 3]);
        let rotation =
            Rotation::from_rotation_y(yaw as f32) * Rotation::from_scaled_axis(vec3(rest_rotation));
        let height = prepared.rest_heights.get(rest).copied().unwrap_or(0.0)
            * drawn.scale.unwrap_or(1.0) as f32;
        let pose = Pose::from_parts(Vec3::new(x as f32, height, z as f32), rotation);
        let camera = match (drawn.camera_distance, drawn.camera_pitch_deg) {
            (None, None) => Camera::random(&config.camera, rng),
            (distance, pitch) => {
                let mut camera = config.camera.clone();
                camera.distance = distance.unwrap_or(camera.distance);
                camera.pitch_deg = pitch.unwrap_or(camera.pitch_deg);
                Camera::random(&camera, rng)
            }
        };
        let jitter = Normal::new(0.0, config.light.jitter_deg.to_radians())
            .unwrap_or_else(|_| Normal::new(0.0, 0.0).expect("a zero standard deviation is valid"));
        let azimuth_deg = drawn.light_azimuth_deg.unwrap_or(config.light.azimuth_deg);
        let elevation_deg = drawn
            .light_elevation_deg
            .unwrap_or(config.light.elevation_deg);
        let azimuth = azimuth_deg.to_radians() + jitter.sample(rng);
        let elevation = (elevation_deg.to_radians() + jitter.sample(rng))
            .clamp(0.05, std::f64::consts::FRAC_PI_2);
        // Azimuth 0 = from behind the camera (+z), positive towards the camera's right (+x).
        let light_dir = Vec3::new(
            (elevation.cos() * azimuth.sin()) as f32,
            elevation.sin() as f32,
            (elevation.cos() * azimuth.cos()) as f32,
        )
        .normalize();
        Self {
            seed,
            object,
            rest,
            pose,
            camera,
            light_dir,
            randomization,
        }
    }

    pub(crate) fn light(&self, config: &ValidEnvConfig) -> Light {
        Light {
            dir: self.light_dir,
            ambient: config.light.ambient as f32,
            table: self
                .randomization
                .as_ref()
                .and_then(|r| r.table_colour)
                .unwrap_or([TABLE_GREY; 3]),
        }
    }
}

/// Handles of the table and the object in a world built by [`build_world`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct WorldHandles {
    pub(crate) object: RigidBodyHandle,
}

/// A rapier world with the table and the object of `scene` at rest, nothing else.
pub(crate) fn build_world(
    config: &ValidEnvConfig,
    object: &PreparedObject,
    pose: &Pose,
) -> (PhysicsWorld, WorldHandles) {
    let mut world = PhysicsWorld::new();
    let p = &mut world.integration_parameters;
    p.dt = config.dt as f32;
    p.length_unit = 0.1;
    // Stiff contacts: a 12 N squeeze sinks the fingers under 0.5 mm into the object.
    p.contact_softness.natural_frequency = 120.0;
    world.insert(
        RigidBodyBuilder::fixed().translation(Vec3::new(0.0, -TABLE_HALF_THICKNESS, 0.0)),
        ColliderBuilder::cuboid(TABLE_HALF[0], TABLE_HALF_THICKNESS, TABLE_HALF[1])
            .friction(TABLE_FRICTION)
            .friction_combine_rule(CoefficientCombineRule::Min),
    );
    let mut body = RigidBodyBuilder::dynamic().pose(*pose);
    if let Some(mass) = object.mesh_mass {
        body = body.additional_mass_properties(mass);
    }
    let body = world.insert_body(body);
    for ((part, shape), mesh) in object
        .spec
        .parts
        .iter()
        .zip(&object.shapes)
        .zip(&object.meshes)
    {
        let density = if mesh.is_some() { 0.0 } else { object.density };
        let collider = ColliderBuilder::new(shape.clone())
            .position(part.local_pose())
            .density(density)
            .friction(object.spec.friction as f32)
            .friction_combine_rule(CoefficientCombineRule::Min)
            .restitution(object.spec.restitution as f32)
            .restitution_combine_rule(CoefficientCombineRule::Min);
        world.insert_collider(collider, Some(body));
    }
    (world, WorldHandles { object: body })
}
