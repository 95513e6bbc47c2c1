//! The object catalogue: 6 training and 9 test objects built from primitives and convex hulls,
//! and the user's own objects.
//!
//! The built-in catalogue is data, not code: `builtin.toml` beside this module, embedded in the
//! binary and parsed once (module `file`; its format is documented in `README.md`). Parsing
//! yields the typed [`ObjectSpec`]s the world is built from; their shapes are module `shapes`.
//! A [`Catalogue`] is a value, so a world can use the built-in objects with a user file laid
//! over them (objects added, or built-in ones replaced by name); the validated world
//! configuration carries the one it uses, and the built-in one is shared, not copied.

mod file;
mod inputs;
mod shapes;

use std::path::Path;
use std::sync::{Arc, OnceLock};

use serde::{Deserialize, Serialize};

use crate::error::EnvError;
use file::Format;

pub use inputs::input_files;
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

/// A stable resting orientation: the object's frame rotated by `rotation` (axis-angle, radians)
/// before a random yaw, then lowered onto the table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rest {
    /// What the pose is (for example `upright`, `lying`).
    pub name: String,
    /// Axis-angle rotation from the object's frame.
    pub rotation: [f64; 3],
    /// Relative probability of this pose at reset.
    pub weight: f64,
}

/// An object of the catalogue. Its serialised form (`afford objects --json`) is also the JSON
/// catalogue format: radians, a cuboid's `half`, stripe axes as 0, 1, 2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// The catalogue name.
    pub name: String,
    /// The set the object belongs to: `train` or `test` in the built-in catalogue ([`TRAIN_OBJECTS`],
    /// [`TEST_OBJECTS`]), any label in a user's. A label names its objects wherever a list of
    /// objects is given (`--objects train`), so it may not be an object's name.
    pub set: String,
    /// What it is made of (documents `friction`).
    pub material: String,
    /// Extents of the bounding box in the object's frame (x, y = height, z), metres; computed
    /// from the parts (ignored when read from a file).
    #[serde(default)]
    pub size: [f64; 3],
    /// Mass, kilograms.
    pub mass: f64,
    /// Friction coefficient against a rubber pad.
    pub friction: f64,
    /// Restitution (bounciness), in [0, 1].
    pub restitution: f64,
    /// The rigid parts.
    pub parts: Vec<Part>,
    /// The stable resting poses; none for a mesh object of a parsed file that gives none, until
    /// [`Catalogue::resolve`] (or [`crate::GraspEnv::with_objects`]) drops it to find them.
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

/// The embedded built-in catalogue file.
const BUILTIN: &str = include_str!("builtin.toml");

/// The most objects a catalogue may hold: the mask labels an object by its catalogue index
/// plus one in a byte, and keeps 0 for the background and 255 for an object of no catalogue
/// (a narrowed variant is labelled as the object it was made from).
pub const MAX_OBJECTS: usize = 254;

/// A catalogue in use: the built-in objects, or the built-in ones with a user file's added or
/// put in place of the built-in ones of the same name. An object's index here is its mask label
/// minus one.
#[derive(Debug, Clone, PartialEq)]
pub struct Catalogue {
    objects: Vec<ObjectSpec>,
}

impl Catalogue {
    /// The built-in catalogue: the 6 training objects, then the 9 test objects, in the order of
    /// [`TRAIN_OBJECTS`] and [`TEST_OBJECTS`]. The embedded file is parsed on the first call
    /// and shared; an error in it is returned by every call.
    pub fn builtin() -> Result<Arc<Catalogue>, EnvError> {
        builtin().cloned()
    }

    /// The objects of the catalogue file at `path`, TOML or JSON by its extension (`.toml`,
    /// `.json`; any other extension is refused). Relative paths inside the file are relative to
    /// the file's folder. Errors name the file, and the line where the parser gives one.
    /// Parsing runs no physics: a mesh object that gives no rest has none here, and
    /// [`Catalogue::resolve`] finds them.
    pub fn load_file(path: &Path) -> Result<Vec<ObjectSpec>, EnvError> {
        let refuse = |problem: String| EnvError::InvalidCatalogue {
            origin: path.display().to_string(),
            problem,
        };
        let format = match path.extension().and_then(|e| e.to_str()) {
            Some("toml") => Format::Toml,
            Some("json") => Format::Json,
            _ => {
                return Err(refuse(
                    "a catalogue file's name must end in .toml or .json".into(),
                ));
            }
        };
        let bytes = crate::files::read(path).map_err(|e| refuse(format!("cannot read: {e}")))?;
        // The words of `read_to_string`'s error, which this message had before shipped files.
        let text = String::from_utf8(bytes)
            .map_err(|_| refuse("cannot read: stream did not contain valid UTF-8".into()))?;
        file::parse(path, &text, format)
    }

    /// This catalogue with `user`'s objects (from the file `origin`) laid over it: an object
    /// of a built-in name takes that object's place (and mask label), a new one is appended.
    pub(crate) fn overlaid(
        &self,
        origin: &Path,
        user: Vec<ObjectSpec>,
    ) -> Result<Catalogue, EnvError> {
        let mut objects = self.objects.clone();
        for spec in user {
            match objects.iter_mut().find(|o| o.name == spec.name) {
                Some(slot) => *slot = spec,
                None => objects.push(spec),
            }
        }
        let refuse = |problem: String| EnvError::InvalidCatalogue {
            origin: origin.display().to_string(),
            problem,
        };
        for o in &objects {
            let label = &o.set;
            let word = !label.is_empty()
                && label
                    .chars()
                    .all(|c| c.is_alphanumeric() || "_-.".contains(c));
            if !word {
                return Err(refuse(format!(
                    "object `{}`: set `{label}` must be a non-empty word of letters, digits, `_`, `-` or `.`",
                    o.name
                )));
            }
            if objects.iter().any(|other| other.name == *label) {
                return Err(refuse(format!(
                    "object `{}`: set `{label}` is also an object's name, so `--objects {label}` would be ambiguous",
                    o.name
                )));
            }
        }
        if objects.len() > MAX_OBJECTS {
            return Err(refuse(format!(
                "{} objects with the built-in ones; a catalogue holds at most {MAX_OBJECTS} \
                 (the mask labels objects in a byte)",
                objects.len()
            )));
        }
        Ok(Catalogue { objects })
    }

    /// The objects, in catalogue order.
    pub fn objects(&self) -> &[ObjectSpec] {
        &self.objects
    }

    /// The names of the objects of set `label`, in catalogue order (empty for a label no object
    /// carries).
    pub fn set_members(&self, label: &str) -> Vec<String> {
        self.objects
            .iter()
            .filter(|o| o.set == label)
            .map(|o| o.name.clone())
            .collect()
    }

    /// The set labels in use, each once, in catalogue order.
    pub fn set_labels(&self) -> Vec<&str> {
        let mut labels: Vec<&str> = Vec::new();
        for o in &self.objects {
            if !labels.contains(&o.set.as_str()) {
                labels.push(&o.set);
            }
        }
        labels
    }

    /// The entry called `name`, or an error listing the known names.
    pub fn find(&self, name: &str) -> Result<&ObjectSpec, EnvError> {
        self.objects
            .iter()
            .find(|o| o.name == name)
            .ok_or_else(|| EnvError::UnknownObject {
                name: name.to_string(),
                known: self
                    .objects
                    .iter()
                    .map(|o| o.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    /// The index of the object called `name`; its mask label is this plus one.
    pub fn index(&self, name: &str) -> Result<usize, EnvError> {
        let spec = self.find(name)?;
        Ok(self
            .objects
            .iter()
            .position(|o| std::ptr::eq(o, spec))
            .unwrap_or(0))
    }

    /// The mask label of an object called `name`: its index plus one, or 255 when the
    /// catalogue has no such object.
    pub(crate) fn mask_label(&self, name: &str) -> u8 {
        self.objects
            .iter()
            .position(|o| o.name == name)
            .map_or(u8::MAX, |i| i as u8 + 1)
    }
}

/// The shared built-in catalogue, parsed on the first call.
fn builtin() -> Result<&'static Arc<Catalogue>, EnvError> {
    static BUILT_IN: OnceLock<Result<Arc<Catalogue>, EnvError>> = OnceLock::new();
    BUILT_IN
        .get_or_init(|| {
            let objects = file::parse(Path::new("builtin.toml"), BUILTIN, Format::Toml)?;
            Ok(Arc::new(Catalogue { objects }))
        })
        .as_ref()
        .map_err(Clone::clone)
}

/// The objects of the built-in catalogue ([`Catalogue::builtin`]).
pub fn catalogue() -> Result<&'static [ObjectSpec], EnvError> {
    Ok(builtin()?.objects())
}

/// The built-in catalogue's entry called `name`, or an error listing the known names.
pub fn find_object(name: &str) -> Result<&'static ObjectSpec, EnvError> {
    builtin()?.find(name)
}

/// The index of an object in the built-in catalogue; its mask label is this plus one.
pub fn object_index(name: &str) -> Result<usize, EnvError> {
    builtin()?.index(name)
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
                "train"
            } else {
                "test"
            };
            assert_eq!(o.set, set, "{}", o.name);
        }
    }

    #[test]
    fn the_printed_json_reads_back_as_the_same_catalogue() {
        let builtin = Catalogue::builtin().unwrap();
        let json = serde_json::to_string_pretty(builtin.objects()).unwrap();
        let read = file::parse(Path::new("objects.json"), &json, Format::Json).unwrap();
        assert_eq!(read, builtin.objects());
        // `size` is derived: a wrong one on input is ignored, not believed.
        let mut wrong: serde_json::Value = serde_json::from_str(&json).unwrap();
        wrong[0]["size"] = serde_json::json!([9.0, 9.0, 9.0]);
        let wrong = wrong.to_string();
        let read = file::parse(Path::new("objects.json"), &wrong, Format::Json).unwrap();
        assert_eq!(read, builtin.objects());
    }

    #[test]
    fn a_user_object_replaces_its_namesake_in_place_and_a_new_one_is_appended() {
        let builtin = Catalogue::builtin().unwrap();
        let mut can = builtin.find("can").unwrap().clone();
        can.mass = 0.5;
        let mut new = can.clone();
        new.name = "heavy_can".into();
        let user = builtin
            .overlaid(Path::new("user.toml"), vec![new, can])
            .unwrap();
        assert_eq!(user.objects().len(), 16);
        assert_eq!(user.index("can").unwrap(), builtin.index("can").unwrap());
        assert_eq!(user.find("can").unwrap().mass, 0.5);
        assert_eq!(user.index("heavy_can").unwrap(), 15);
        assert_eq!(user.mask_label("heavy_can"), 16);
        assert_eq!(user.mask_label("nothing"), u8::MAX);
    }

    #[test]
    fn more_objects_than_the_mask_can_label_are_refused() {
        let builtin = Catalogue::builtin().unwrap();
        let many = (0..MAX_OBJECTS)
            .map(|i| ObjectSpec {
                name: format!("copy_{i}"),
                ..builtin.objects()[0].clone()
            })
            .collect();
        let err = builtin
            .overlaid(Path::new("many.toml"), many)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("many.toml") && err.contains("at most 254"),
            "{err}"
        );
    }
}
