//! The catalogue file formats (documented in `README.md` beside this module) and their loader:
//! typed entries that refuse unknown keys, checked and turned into [`ObjectSpec`]s.
//!
//! The TOML file is written for people, so it differs from the in-memory form where a person is
//! helped: rotations in degrees, stripe axes as letters, a cuboid's `half_extents`, and defaults
//! for what most parts and objects share. The JSON file is the in-memory form itself, as
//! `afford objects --json` prints it, so that output reads back exactly (no degree round trip).
//! Both are checked by one function, and the object's `size` is always computed from its parts.

use std::path::Path;

use rapier3d::prelude::SharedShape;
use serde::Deserialize;

use super::shapes::{Geometry, Part, Pattern};
use super::{ObjectSpec, Rest, bounding_size};
use crate::error::{EnvError, readable};
use crate::math::Vec3;

/// How a catalogue file is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Format {
    /// `[[object]]` tables, documented in `README.md`.
    Toml,
    /// An array of objects in the form `afford objects --json` prints.
    Json,
}

/// A whole catalogue file: its objects, in order.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CatalogueFile {
    #[serde(rename = "object", default)]
    objects: Vec<ObjectEntry>,
}

/// One `[[object]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectEntry {
    name: String,
    set: String,
    material: String,
    #[serde(default)]
    mass: Option<f64>,
    #[serde(default)]
    density: Option<f64>,
    friction: f64,
    restitution: f64,
    #[serde(rename = "part", default)]
    parts: Vec<PartEntry>,
    #[serde(rename = "rest", default)]
    rests: Vec<RestEntry>,
}

/// One `[[object.part]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PartEntry {
    geometry: Geometry,
    #[serde(default)]
    offset: [f64; 3],
    #[serde(default)]
    rotation_deg: [f64; 3],
    colour: [u8; 3],
    #[serde(default)]
    pattern: PatternEntry,
}

/// A part's `pattern`, tagged by `kind`.
#[derive(Debug, Default, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum PatternEntry {
    #[default]
    Plain,
    Stripes {
        axis: Axis,
        period: f64,
        colour: [u8; 3],
    },
    Checks {
        period: f64,
        colour: [u8; 3],
    },
}

/// An axis of the part's frame.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "lowercase")]
enum Axis {
    X,
    Y,
    Z,
}

/// One `[[object.rest]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RestEntry {
    name: String,
    #[serde(default)]
    rotation_deg: [f64; 3],
    #[serde(default = "unit_weight")]
    weight: f64,
}

fn unit_weight() -> f64 {
    1.0
}

/// The objects of the catalogue file `origin` whose text is `text`. `origin` names the file in
/// errors, and its folder is where relative paths inside the file (meshes) are resolved. Every
/// mesh is loaded and checked here, so a bad one is refused with the catalogue (as an
/// [`EnvError::InvalidMesh`]).
pub(super) fn parse(
    origin: &Path,
    text: &str,
    format: Format,
) -> Result<Vec<ObjectSpec>, EnvError> {
    let error = |problem: String| EnvError::InvalidCatalogue {
        origin: origin.display().to_string(),
        problem,
    };
    let base_dir = origin.parent().unwrap_or(Path::new(""));
    let objects: Vec<ObjectSpec> = match format {
        Format::Toml => {
            let file: CatalogueFile = crate::exact::from_toml(text).map_err(|e| {
                let message = e.message().trim().to_string();
                error(match e.span() {
                    Some(span) => {
                        let (line, column) = line_column(text, span.start);
                        format!("line {line}, column {column}: {message}")
                    }
                    None => message,
                })
            })?;
            file.objects
                .into_iter()
                .map(|entry| entry.into_spec(base_dir, &error))
                .collect::<Result<_, _>>()?
        }
        // serde_json's message ends with the line and column.
        Format::Json => {
            let mut specs: Vec<ObjectSpec> =
                serde_json::from_str(text).map_err(|e| error(e.to_string()))?;
            for spec in &mut specs {
                load_meshes(spec.parts.iter_mut().map(|p| &mut p.geometry), base_dir)?;
            }
            specs
        }
    };
    for (i, spec) in objects.iter().enumerate() {
        if objects[..i].iter().any(|o| o.name == spec.name) {
            return Err(error(format!("object `{}` is defined twice", spec.name)));
        }
    }
    if objects.is_empty() {
        return Err(error("the file holds no object".into()));
    }
    objects
        .into_iter()
        .map(|spec| checked(spec).map_err(error))
        .collect()
}

/// The 1-based line and column of byte `offset` of `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

/// The smallest length of a part's geometry or pattern, metres: half a millimetre (a real
/// object's part, not 1e-300).
const MIN_LENGTH: f64 = 0.0005;
/// The smallest mass of an object, kilograms: a gram.
const MIN_MASS: f64 = 0.001;

/// `Err` naming `object`'s `key` unless `value` is finite and `ok` holds.
fn require(object: &str, key: &str, value: f64, ok: bool, problem: &str) -> Result<(), String> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(format!(
            "object `{object}`: {key} = {}: {problem}",
            readable(value)
        ))
    }
}

/// `Err` naming `object`'s `key` unless every component of `values` is finite.
fn require_finite(object: &str, key: &str, values: &[f64]) -> Result<(), String> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(v) => Err(format!(
            "object `{object}`: {key} = {}: must be finite",
            readable(*v)
        )),
        None => Ok(()),
    }
}

/// Whether a part of `parts` is a mesh, whose object may give no rest.
fn has_mesh(parts: &[Part]) -> bool {
    parts
        .iter()
        .any(|p| matches!(p.geometry, Geometry::Mesh(_)))
}

/// Degrees to radians, per component.
fn radians(degrees: [f64; 3]) -> [f64; 3] {
    degrees.map(f64::to_radians)
}

/// `spec` with its values checked and its `size` computed from its parts.
fn checked(mut spec: ObjectSpec) -> Result<ObjectSpec, String> {
    let name = spec.name.as_str();
    if name.is_empty() {
        return Err("an object's name = \"\": must not be empty".into());
    }
    require(
        name,
        "mass",
        spec.mass,
        spec.mass >= MIN_MASS,
        "must be at least 0.001 kg (a gram)",
    )?;
    require(
        name,
        "friction",
        spec.friction,
        spec.friction >= 0.0,
        "must be >= 0",
    )?;
    require(
        name,
        "restitution",
        spec.restitution,
        (0.0..=1.0).contains(&spec.restitution),
        "must be in [0, 1]",
    )?;
    if spec.parts.is_empty() {
        return Err(format!("object `{name}`: needs at least one part"));
    }
    for (i, part) in spec.parts.iter().enumerate() {
        check_part(name, &format!("part[{i}]"), part)?;
    }
    if spec.rests.is_empty() && !has_mesh(&spec.parts) {
        return Err(format!("object `{name}`: needs at least one rest"));
    }
    for rest in &spec.rests {
        let key = format!("rest `{}`", rest.name);
        require(
            name,
            &format!("{key} weight"),
            rest.weight,
            rest.weight > 0.0,
            "must be > 0",
        )?;
        require_finite(name, &format!("{key} rotation"), &rest.rotation)?;
    }
    spec.size = bounding_size(&spec.parts);
    Ok(spec)
}

/// Checks one part of `object`, named `key` in errors: a finite pose, a shape of positive
/// finite size, a pattern of positive period.
fn check_part(object: &str, key: &str, part: &Part) -> Result<(), String> {
    require_finite(object, &format!("{key}.offset"), &part.offset)?;
    require_finite(object, &format!("{key}.rotation"), &part.rotation)?;
    let positive = |leaf: &str, value: f64| {
        require(
            object,
            &format!("{key}.geometry.{leaf}"),
            value,
            value >= MIN_LENGTH,
            "must be at least 0.0005 metres (half a millimetre)",
        )
    };
    match &part.geometry {
        Geometry::Cuboid { half } => {
            for h in half {
                positive("half_extents", *h)?;
            }
        }
        Geometry::Cylinder {
            half_height,
            radius,
        } => {
            positive("half_height", *half_height)?;
            positive("radius", *radius)?;
        }
        Geometry::Sphere { radius } => positive("radius", *radius)?,
        Geometry::Frustum {
            half_height,
            bottom_radius,
            top_radius,
        } => {
            positive("half_height", *half_height)?;
            positive("bottom_radius", *bottom_radius)?;
            positive("top_radius", *top_radius)?;
        }
        Geometry::CutSphere { radius, cut } => {
            positive("radius", *radius)?;
            require(
                object,
                &format!("{key}.geometry.cut"),
                *cut,
                *cut >= 0.0 && cut < radius,
                "must be in [0, radius) metres",
            )?;
        }
        Geometry::Hull { points } => {
            let flat: Vec<f64> = points.iter().flatten().copied().collect();
            require_finite(object, &format!("{key}.geometry.points"), &flat)?;
            let points: Vec<Vec3> = points
                .iter()
                .map(|p| Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32))
                .collect();
            let volume = SharedShape::convex_hull(&points).map(|h| h.mass_properties(1.0).mass());
            if points.len() < 4 || !volume.is_some_and(|v| v > 0.0) {
                return Err(format!(
                    "object `{object}`: {key}.geometry.points: needs at least 4 points not all \
                     in a plane"
                ));
            }
        }
        // Checked (finite, closed, a volume, 1-50 cm) when the mesh was loaded.
        Geometry::Mesh(_) => {}
    }
    match part.pattern {
        Pattern::Plain => Ok(()),
        Pattern::Stripes { axis, period, .. } => {
            if axis > 2 {
                return Err(format!(
                    "object `{object}`: {key}.pattern.axis = {axis}: must be 0, 1 or 2 (x, y, z)"
                ));
            }
            require(
                object,
                &format!("{key}.pattern.period"),
                period,
                period >= MIN_LENGTH,
                "must be at least 0.0005 metres (half a millimetre)",
            )
        }
        Pattern::Checks { period, .. } => require(
            object,
            &format!("{key}.pattern.period"),
            period,
            period >= MIN_LENGTH,
            "must be at least 0.0005 metres (half a millimetre)",
        ),
    }
}

impl ObjectEntry {
    /// The object this entry describes, with the documented defaults; [`checked`] checks it.
    fn into_spec(
        mut self,
        base_dir: &Path,
        error: &dyn Fn(String) -> EnvError,
    ) -> Result<ObjectSpec, EnvError> {
        load_meshes(self.parts.iter_mut().map(|p| &mut p.geometry), base_dir)?;
        let parts: Vec<Part> = self.parts.into_iter().map(PartEntry::into_part).collect();
        let rests = if !self.rests.is_empty() {
            self.rests
                .into_iter()
                .map(|r| Rest {
                    name: r.name,
                    rotation: radians(r.rotation_deg),
                    weight: r.weight,
                })
                .collect()
        } else if has_mesh(&parts) {
            // Found by dropping where the catalogue is resolved: parsing runs no physics.
            Vec::new()
        } else {
            vec![Rest {
                name: "upright".into(),
                rotation: [0.0; 3],
                weight: 1.0,
            }]
        };
        let name = self.name;
        let mass = match (self.mass, self.density) {
            (Some(mass), None) => mass,
            (None, Some(density)) => {
                require(
                    &name,
                    "density",
                    density,
                    density > 0.0,
                    "must be > 0 kg/m³",
                )
                .map_err(error)?;
                density * parts.iter().map(|p| p.volume() as f64).sum::<f64>()
            }
            (Some(_), Some(_)) => {
                return Err(error(format!(
                    "object `{name}`: give mass or density, not both"
                )));
            }
            (None, None) => {
                return Err(error(format!(
                    "object `{name}`: needs mass (kg) or density (kg/m³)"
                )));
            }
        };
        Ok(ObjectSpec {
            size: [0.0; 3],
            name,
            set: self.set,
            material: self.material,
            mass,
            friction: self.friction,
            restitution: self.restitution,
            parts,
            rests,
        })
    }
}

/// Resolves the mesh files among `geometries` against `base_dir` and loads (and checks) each.
fn load_meshes<'a>(
    geometries: impl Iterator<Item = &'a mut Geometry>,
    base_dir: &Path,
) -> Result<(), EnvError> {
    for geometry in geometries {
        if let Geometry::Mesh(mesh) = geometry {
            mesh.file = base_dir.join(&mesh.file);
            crate::mesh::model(mesh)?;
        }
    }
    Ok(())
}

impl PartEntry {
    fn into_part(self) -> Part {
        let pattern = match self.pattern {
            PatternEntry::Plain => Pattern::Plain,
            PatternEntry::Stripes {
                axis,
                period,
                colour,
            } => Pattern::Stripes {
                axis: axis as usize,
                period,
                colour,
            },
            PatternEntry::Checks { period, colour } => Pattern::Checks { period, colour },
        };
        Part {
            geometry: self.geometry,
            offset: self.offset,
            rotation: radians(self.rotation_deg),
            colour: self.colour,
            pattern,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BALL: &str = r#"
[[object]]
name = "ball"
set = "test"
material = "felt"
mass = 0.058
friction = 0.8
restitution = 0.5

[[object.part]]
geometry = { kind = "sphere", radius = 0.033 }
colour = [240, 120, 20]
"#;

    #[test]
    fn a_minimal_object_gets_the_documented_defaults() {
        let objects = parse(Path::new("ball.toml"), BALL, Format::Toml).unwrap();
        let ball = &objects[0];
        assert_eq!(ball.rests.len(), 1);
        assert_eq!(ball.rests[0].name, "upright");
        assert_eq!(ball.rests[0].weight, 1.0);
        assert_eq!(ball.parts[0].offset, [0.0; 3]);
        assert_eq!(ball.parts[0].rotation, [0.0; 3]);
        assert_eq!(ball.parts[0].pattern, Pattern::Plain);
        assert_eq!(ball.size, [0.066; 3]);
    }

    #[test]
    fn bad_files_are_errors_naming_the_file() {
        let bad = [
            BALL.replace("mass = 0.058", "mass = 0.058\ncolor = 1"),
            BALL.replace("radius = 0.033", "radius = 0.033, height = 1"),
            BALL.replace("\"sphere\"", "\"torus\""),
            BALL.replace("mass = 0.058", "mass = -1.0"),
            BALL.replace("restitution = 0.5", "restitution = 1.5"),
            format!("{BALL}{BALL}"),
            BALL.replace(
                "colour = [240, 120, 20]",
                "colour = [240, 120, 20]\npattern = { kind = \"stripes\", axis = \"w\", period = 0.01, colour = [0, 0, 0] }",
            ),
            String::new(),
        ];
        for text in bad {
            match parse(Path::new("user.toml"), &text, Format::Toml) {
                Err(EnvError::InvalidCatalogue { origin, .. }) => assert_eq!(origin, "user.toml"),
                other => panic!("{text}: expected an error, got {other:?}"),
            }
        }
    }
}
