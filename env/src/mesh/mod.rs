//! Triangle-mesh parts: a part's geometry may be a mesh file (Wavefront OBJ, binary or ASCII
//! STL) instead of a primitive.
//!
//! One mesh serves three consumers, each with the form it needs:
//! - the camera and the grasp's aimed ray intersect the exact triangles through parry's
//!   `TriMesh` and its BVH (`ray`), so what is seen is what is aimed at;
//! - contacts use convex hulls: the mesh's own hull when the mesh is convex, otherwise parry's
//!   VHACD decomposition (`decompose`), because rapier's contacts against a triangle soup are
//!   hollow and slow;
//! - mass and inertia come from the closed surface itself by the divergence theorem (`mass`),
//!   not from the overlapping hulls.
//!
//! A mesh is loaded (`load`), checked (`validate`: finite, non-degenerate, closed and
//! consistently oriented, with a volume, 1-50 cm across) and decomposed once per process: models
//! are cached in memory under a key of the file's bytes and every parameter, so an edited file
//! is never served stale. Open (non-watertight) meshes are refused rather than warned about:
//! their volume, mass and inside are undefined, and guessing one would decide grasps. The
//! decomposition and the dropped rests are also kept between processes by a [`DerivedStore`]
//! when the binary installs one (this crate writes no files itself; module `store`).

mod decompose;
mod generate;
pub(crate) mod load;
mod mass;
mod ray;
mod store;
mod validate;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

use rapier3d::parry::bounding_volume::Aabb;
use rapier3d::parry::mass_properties::MassProperties;
use rapier3d::parry::shape::TriMesh;
use rapier3d::prelude::SharedShape;
use serde::{Deserialize, Serialize};

use crate::error::EnvError;
use crate::math::Vec3;

pub use generate::{box_obj, mug_obj};
pub(crate) use store::derived;
pub use store::{DerivedStore, set_derived_store};

/// A mesh part's geometry as a catalogue file gives it: `{ kind = "mesh", file = "mug.obj" }`
/// plus optional keys.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshGeometry {
    /// The mesh file (`.obj` or `.stl`); relative paths are relative to the catalogue file.
    pub file: PathBuf,
    /// Factor from the file's units to metres.
    #[serde(default = "unit_scale")]
    pub scale: f64,
    /// How the camera shades the surface.
    #[serde(default)]
    pub normals: Normals,
    /// Parameters of the convex decomposition used for contacts.
    #[serde(default)]
    pub decomposition: Decomposition,
}

fn unit_scale() -> f64 {
    1.0
}

/// Shading normals of a mesh.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Normals {
    /// Interpolated across each triangle from the normals of the faces meeting at its corners,
    /// except across creases sharper than [`CREASE_DEG`] (so a box stays flat-shaded).
    #[default]
    Smooth,
    /// Each triangle's own normal.
    Flat,
}

/// Faces meeting at more than this angle keep a sharp edge under smooth normals, degrees.
pub const CREASE_DEG: f64 = 40.0;

/// Parameters of the convex decomposition (parry's VHACD) of a non-convex mesh.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Decomposition {
    /// Voxels along the mesh's longest side.
    pub resolution: u32,
    /// Most convex hulls kept.
    pub max_hulls: u32,
    /// Largest concavity a hull may keep, as a share of the mesh's size.
    pub concavity: f64,
}

impl Default for Decomposition {
    fn default() -> Self {
        Self {
            resolution: 64,
            max_hulls: 8,
            concavity: 0.01,
        }
    }
}

/// A loaded, checked mesh in its part's frame (metres), with everything derived from it.
#[derive(Debug)]
pub(crate) struct MeshModel {
    /// The exact surface with its BVH, for the camera and the aimed ray.
    pub(crate) trimesh: TriMesh,
    /// Per triangle, the shading normal at each corner (all three equal under flat normals).
    pub(crate) corner_normals: Vec<[Vec3; 3]>,
    /// The contact shape: one convex hull, or a compound of the decomposition's hulls.
    pub(crate) collision: SharedShape,
    /// Number of convex hulls of `collision`.
    pub(crate) hulls: usize,
    /// Per triangle, the colour of its material (`Kd` of the OBJ's `.mtl`) where it has one,
    /// in place of the part's colour; empty when no triangle has one.
    pub(crate) colours: Vec<Option<[u8; 3]>>,
    /// Enclosed volume, m³.
    pub(crate) volume: f64,
}

impl MeshModel {
    /// The mass properties of the solid at `density` (kg/m³), in the part's frame.
    pub(crate) fn mass_properties(&self, density: f32) -> MassProperties {
        mass::of_closed_surface(self.trimesh.vertices(), self.trimesh.indices(), density)
    }

    /// This model as a randomised scene varies it: every length multiplied by `factor` (the
    /// surface, its BVH and the contact hulls scaled, the normals kept) and the materials'
    /// colours mapped by `recolour`.
    pub(crate) fn varied(&self, factor: f32, recolour: impl Fn([u8; 3]) -> [u8; 3]) -> MeshModel {
        let scale = rapier3d::math::Vector::splat(factor);
        let hull = |shape: &SharedShape| {
            shape
                .as_convex_polyhedron()
                .and_then(|poly| poly.clone().scaled(scale))
                .map(SharedShape::new)
        };
        let collision = match self.collision.as_compound() {
            Some(compound) => SharedShape::compound(
                compound
                    .shapes()
                    .iter()
                    .filter_map(|(pose, shape)| {
                        let mut pose = *pose;
                        pose.translation *= factor;
                        hull(shape).map(|s| (pose, s))
                    })
                    .collect(),
            ),
            None => hull(&self.collision).unwrap_or_else(|| self.collision.clone()),
        };
        MeshModel {
            trimesh: self.trimesh.clone().scaled(scale),
            corner_normals: self.corner_normals.clone(),
            collision,
            hulls: self.hulls,
            colours: self.colours.iter().map(|c| c.map(&recolour)).collect(),
            volume: self.volume * (factor as f64).powi(3),
        }
    }

    /// The bounding box of the exact surface at `pose`.
    pub(crate) fn aabb(&self, pose: &rapier3d::math::Pose) -> Aabb {
        self.trimesh.aabb(pose)
    }
}

/// The mesh model of `geometry`, loaded and decomposed on the first call for these file bytes
/// and parameters, from the process's cache afterwards.
pub(crate) fn model(geometry: &MeshGeometry) -> Result<Arc<MeshModel>, EnvError> {
    type Slot = Arc<OnceLock<Result<Arc<MeshModel>, EnvError>>>;
    static CACHE: OnceLock<Mutex<HashMap<String, Slot>>> = OnceLock::new();
    let bytes = crate::files::read(&geometry.file)
        .map_err(|e| error(&geometry.file, None, format!("cannot read the file: {e}")))?;
    let key = format!(
        "{}\u{1f}{}\u{1f}{:?}\u{1f}{:?}",
        fingerprint_of(&geometry.file, &bytes),
        geometry.scale.to_bits(),
        geometry.normals,
        geometry.decomposition,
    );
    let slot: Slot = {
        let mut cache = CACHE
            .get_or_init(Default::default)
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        cache.entry(key.clone()).or_default().clone()
    };
    slot.get_or_init(|| build(geometry, &bytes, &key).map(Arc::new))
        .clone()
}

/// `<file>:<hash>` of a mesh file and of the material libraries it names (each
/// `+<library>:<hash>`, a missing one as `+<library>:missing`), so that editing either makes
/// another model and another battery.
pub fn fingerprint(file: &Path) -> Result<String, EnvError> {
    let bytes = crate::files::read(file)
        .map_err(|e| error(file, None, format!("cannot read the file: {e}")))?;
    Ok(fingerprint_of(file, &bytes))
}

fn fingerprint_of(file: &Path, bytes: &[u8]) -> String {
    let mut text = format!("{}:{:016x}", file.display(), afford_seeds::fnv1a(bytes));
    for library in load::material_libraries(file, bytes) {
        let hash = crate::files::read(&library).map_or("missing".to_string(), |b| {
            format!("{:016x}", afford_seeds::fnv1a(&b))
        });
        text.push_str(&format!("+{}:{hash}", library.display()));
    }
    text
}

/// Loads, checks and decomposes the mesh `geometry` whose file holds `bytes`; `key` names
/// the file's bytes and every parameter (the decomposition is kept under it).
fn build(geometry: &MeshGeometry, bytes: &[u8], key: &str) -> Result<MeshModel, EnvError> {
    let file = &geometry.file;
    if !(geometry.scale.is_finite() && geometry.scale > 0.0) {
        return Err(error(
            file,
            None,
            format!("scale = {}: must be > 0", geometry.scale),
        ));
    }
    let decomposition = &geometry.decomposition;
    if decomposition.resolution < 8 || decomposition.max_hulls < 1 {
        return Err(error(
            file,
            None,
            "decomposition needs resolution >= 8 and max_hulls >= 1",
        ));
    }
    if !(decomposition.concavity.is_finite() && decomposition.concavity > 0.0) {
        return Err(error(
            file,
            None,
            format!(
                "decomposition concavity = {}: must be > 0",
                decomposition.concavity
            ),
        ));
    }
    let raw = load::read(file, bytes)?;
    let surface = validate::closed_surface(file, raw, geometry.scale)?;
    let volume = mass::volume(&surface.vertices, &surface.triangles);
    let (collision, hulls) = decompose::collision_shape(file, &surface, decomposition, key)?;
    let colours = surface.colours;
    let corner_normals =
        ray::corner_normals(&surface.vertices, &surface.triangles, geometry.normals);
    let trimesh = TriMesh::new(surface.vertices, surface.triangles)
        .map_err(|e| error(file, None, format!("not a usable triangle mesh: {e}")))?;
    Ok(MeshModel {
        trimesh,
        corner_normals,
        collision,
        hulls,
        colours,
        volume,
    })
}

/// What a loaded mesh became, for reports and benchmarks.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeshSummary {
    /// Triangles of the exact surface.
    pub triangles: usize,
    /// Convex hulls of the contact shape (1 for a convex mesh).
    pub hulls: usize,
    /// Enclosed volume, m³.
    pub volume: f64,
    /// Per hull, its bounding box in the part's frame (min, max), metres.
    pub hull_boxes: Vec<([f32; 3], [f32; 3])>,
}

/// Loads (or takes from the cache) the mesh of `geometry` and summarises it.
pub fn summary(geometry: &MeshGeometry) -> Result<MeshSummary, EnvError> {
    let model = model(geometry)?;
    let boxes = match model.collision.as_compound() {
        Some(compound) => compound
            .shapes()
            .iter()
            .map(|(pose, shape)| shape.compute_aabb(pose))
            .collect(),
        None => vec![model.collision.compute_local_aabb()],
    };
    Ok(MeshSummary {
        triangles: model.trimesh.indices().len(),
        hulls: model.hulls,
        volume: model.volume,
        hull_boxes: boxes
            .iter()
            .map(|b| (b.mins.to_array(), b.maxs.to_array()))
            .collect(),
    })
}

/// An [`EnvError::InvalidMesh`] for `file` (at `line` where known).
pub(crate) fn error(file: &Path, line: Option<usize>, problem: impl std::fmt::Display) -> EnvError {
    EnvError::InvalidMesh {
        file: file.display().to_string(),
        line,
        problem: problem.to_string(),
    }
}

/// A checked surface: welded vertices (metres) and outward-oriented triangles.
#[derive(Debug, Clone)]
pub(crate) struct Surface {
    pub(crate) vertices: Vec<Vec3>,
    pub(crate) triangles: Vec<[u32; 3]>,
    /// Per triangle, its material's colour where the file gives one (empty: none does).
    pub(crate) colours: Vec<Option<[u8; 3]>>,
}
