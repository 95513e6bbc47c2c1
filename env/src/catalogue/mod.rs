//! The object catalogue: 6 training and 9 test objects built from primitives and convex hulls.
//!
//! The built-in catalogue is data, not code: `builtin.toml` beside this module, embedded in the
//! binary and parsed once (module `file`; its format is documented in `README.md`). Parsing
//! yields the typed [`ObjectSpec`]s the world is built from; their shapes are module `shapes`.

mod file;
mod shapes;

use std::path::Path;
use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

use crate::error::EnvError;

pub use shapes::{Geometry, Part, Pattern};

/// Names of the training objects (the paper's Fig. 4 and Fig. 7).
pub const TRAIN_OBJECTS: [&str; 6] = [
    "blue_ball",
    "pink_box",
    "plastic_bottle",
    "mug",
    "steam_iron",
    "rubber_duck",
];

/// Names of the novel test objects (the paper's Table II).
pub const TEST_OBJECTS: [&str; 9] = [
    "ball",
    "pencil_box",
    "plastic_cup",
    "tea_box_1",
    "tea_box_2",
    "bat",
    "salt_shaker",
    "can",
    "basket",
];

/// Whether an object belongs to the training or the test set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ObjectSet {
    /// One of [`TRAIN_OBJECTS`].
    Train,
    /// One of [`TEST_OBJECTS`].
    Test,
}

/// A stable resting orientation: the object's frame rotated by `rotation` (axis-angle, radians)
/// before a random yaw, then lowered onto the table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rest {
    /// What the pose is (for example `upright`, `lying`).
    pub name: String,
    /// Axis-angle rotation from the object's frame.
    pub rotation: [f64; 3],
    /// Relative probability of this pose at reset.
    pub weight: f64,
}

/// An object of the catalogue.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectSpec {
    /// The catalogue name.
    pub name: String,
    /// Training or test set.
    pub set: ObjectSet,
    /// What it is made of (documents `friction`).
    pub material: String,
    /// Extents of the bounding box in the object's frame (x, y = height, z), metres.
    pub size: [f64; 3],
    /// Mass, kilograms.
    pub mass: f64,
    /// Friction coefficient against a rubber pad.
    pub friction: f64,
    /// Restitution (bounciness), in [0, 1].
    pub restitution: f64,
    /// The rigid parts.
    pub parts: Vec<Part>,
    /// The stable resting poses.
    pub rests: Vec<Rest>,
}

impl ObjectSpec {
    /// This object with every part's horizontal extent (x and z: radii, half widths, hull
    /// points, offsets) scaled by `factor`, mass and friction kept. Parts that are rotated or
    /// spheres cannot be narrowed and give an error.
    pub fn narrowed(&self, factor: f64) -> Result<ObjectSpec, EnvError> {
        if !(factor.is_finite() && factor > 0.0) {
            return Err(EnvError::InvalidArgument(format!(
                "narrowing factor {factor} must be > 0"
            )));
        }
        let mut spec = self.clone();
        for part in &mut spec.parts {
            if part.rotation != [0.0; 3] {
                return Err(EnvError::InvalidArgument(format!(
                    "{}: a rotated part cannot be narrowed",
                    self.name
                )));
            }
            part.offset[0] *= factor;
            part.offset[2] *= factor;
            match &mut part.geometry {
                Geometry::Cuboid { half } => {
                    half[0] *= factor;
                    half[2] *= factor;
                }
                Geometry::Cylinder { radius, .. } => *radius *= factor,
                Geometry::Frustum {
                    bottom_radius,
                    top_radius,
                    ..
                } => {
                    *bottom_radius *= factor;
                    *top_radius *= factor;
                }
                Geometry::Hull { points } => {
                    for p in points {
                        p[0] *= factor;
                        p[2] *= factor;
                    }
                }
                Geometry::Sphere { .. } | Geometry::CutSphere { .. } => {
                    return Err(EnvError::InvalidArgument(format!(
                        "{}: a sphere cannot be narrowed",
                        self.name
                    )));
                }
                Geometry::Mesh(_) => {
                    return Err(EnvError::InvalidArgument(format!(
                        "{}: a mesh cannot be narrowed",
                        self.name
                    )));
                }
            }
        }
        spec.size = bounding_size(&spec.parts);
        Ok(spec)
    }
}

/// Extents of the bounding box of `parts` in the object's frame, rounded to 0.1 mm.
pub(crate) fn bounding_size(parts: &[Part]) -> [f64; 3] {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for part in parts {
        let aabb = part.aabb(&part.local_pose());
        for k in 0..3 {
            lo[k] = lo[k].min(aabb.mins[k] as f64);
            hi[k] = hi[k].max(aabb.maxs[k] as f64);
        }
    }
    std::array::from_fn(|k| ((hi[k] - lo[k]) * 1e4).round() / 1e4)
}

/// The objects of the catalogue file `text`, named `origin` in errors, with relative mesh paths
/// taken from `base_dir` (the catalogue file's directory). Each mesh is loaded and checked.
pub fn parse_catalogue(
    origin: &str,
    text: &str,
    base_dir: &Path,
) -> Result<Vec<ObjectSpec>, EnvError> {
    file::parse(origin, text, base_dir)
}

/// The embedded built-in catalogue file.
const BUILTIN: &str = include_str!("builtin.toml");

/// The catalogue: the 6 training objects, then the 9 test objects, in the order of
/// [`TRAIN_OBJECTS`] and [`TEST_OBJECTS`]. The embedded file is parsed on the first call; an
/// error in it is returned by every call.
pub fn catalogue() -> Result<&'static [ObjectSpec], EnvError> {
    static CATALOGUE: OnceLock<Result<Vec<ObjectSpec>, EnvError>> = OnceLock::new();
    CATALOGUE
        .get_or_init(|| file::parse("builtin.toml", BUILTIN, Path::new("")))
        .as_deref()
        .map_err(Clone::clone)
}

/// The catalogue entry called `name`, or an error listing the known names.
pub fn find_object(name: &str) -> Result<&'static ObjectSpec, EnvError> {
    let objects = catalogue()?;
    objects
        .iter()
        .find(|o| o.name == name)
        .ok_or_else(|| EnvError::UnknownObject {
            name: name.to_string(),
            known: objects
                .iter()
                .map(|o| o.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        })
}

/// The index of an object in the catalogue; its mask id is this plus one.
pub fn object_index(name: &str) -> Result<usize, EnvError> {
    let spec = find_object(name)?;
    Ok(catalogue()?
        .iter()
        .position(|o| std::ptr::eq(o, spec))
        .unwrap_or(0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_file_parses_into_the_named_sets() {
        let objects = catalogue().unwrap();
        let names: Vec<&str> = objects.iter().map(|o| o.name.as_str()).collect();
        let expected: Vec<&str> = TRAIN_OBJECTS.iter().chain(&TEST_OBJECTS).copied().collect();
        assert_eq!(names, expected);
        for o in objects {
            let set = if TRAIN_OBJECTS.contains(&o.name.as_str()) {
                ObjectSet::Train
            } else {
                ObjectSet::Test
            };
            assert_eq!(o.set, set, "{}", o.name);
        }
    }
}
