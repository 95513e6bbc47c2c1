//! The catalogue file format (TOML, documented in `README.md` beside this module) and its
//! loader: typed entries that refuse unknown keys, checked and turned into [`ObjectSpec`]s.
//!
//! The file is written for people, so it differs from the in-memory (and JSON) form where a
//! person is helped: rotations in degrees, stripe axes as letters, a cuboid's `half_extents`,
//! and defaults for what most parts and objects share. Conversions are exact: the object's
//! `size` is computed from its parts as before, and degrees become radians by `to_radians`.

use std::path::Path;

use serde::Deserialize;

use super::shapes::{Geometry, Part, Pattern};
use super::{ObjectSet, ObjectSpec, Rest, bounding_size};
use crate::error::EnvError;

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
    set: ObjectSet,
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

/// The objects of the catalogue file `text`; `origin` names the file in errors, and relative
/// mesh paths are relative to `base_dir`. Every mesh is loaded and checked here, so a bad one
/// is refused with the catalogue (as an [`EnvError::InvalidMesh`]).
pub(super) fn parse(
    origin: &str,
    text: &str,
    base_dir: &Path,
) -> Result<Vec<ObjectSpec>, EnvError> {
    let error = |problem: String| EnvError::InvalidCatalogue {
        origin: origin.to_string(),
        problem,
    };
    let file: CatalogueFile = toml::from_str(text).map_err(|e| error(e.to_string()))?;
    let mut objects: Vec<ObjectSpec> = Vec::with_capacity(file.objects.len());
    for mut entry in file.objects {
        if objects.iter().any(|o| o.name == entry.name) {
            return Err(error(format!("object `{}` is defined twice", entry.name)));
        }
        for part in &mut entry.parts {
            if let Geometry::Mesh(mesh) = &mut part.geometry {
                mesh.file = base_dir.join(&mesh.file);
                crate::mesh::model(mesh)?;
            }
        }
        let drop_for_rests = entry.rests.is_empty()
            && entry
                .parts
                .iter()
                .any(|p| matches!(p.geometry, Geometry::Mesh(_)));
        let mut spec = entry.into_spec().map_err(error)?;
        if drop_for_rests {
            spec.rests = crate::mesh::computed_rests(&spec)?;
        }
        objects.push(spec);
    }
    if objects.is_empty() {
        return Err(error("no [[object]] in the file".into()));
    }
    Ok(objects)
}

/// `Err` naming `object`'s `key` unless `value` is finite and `ok` holds.
fn require(object: &str, key: &str, value: f64, ok: bool, problem: &str) -> Result<(), String> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(format!("object `{object}`: {key} = {value}: {problem}"))
    }
}

/// Degrees to radians, per component.
fn radians(degrees: [f64; 3]) -> [f64; 3] {
    degrees.map(f64::to_radians)
}

impl ObjectEntry {
    fn into_spec(self) -> Result<ObjectSpec, String> {
        let name = self.name;
        require(
            &name,
            "friction",
            self.friction,
            self.friction >= 0.0,
            "must be >= 0",
        )?;
        require(
            &name,
            "restitution",
            self.restitution,
            (0.0..=1.0).contains(&self.restitution),
            "must be in [0, 1]",
        )?;
        if self.parts.is_empty() {
            return Err(format!(
                "object `{name}`: needs at least one [[object.part]]"
            ));
        }
        for rest in &self.rests {
            require(
                &name,
                &format!("rest `{}` weight", rest.name),
                rest.weight,
                rest.weight > 0.0,
                "must be > 0",
            )?;
        }
        let parts: Vec<Part> = self.parts.into_iter().map(PartEntry::into_part).collect();
        let mass = match (self.mass, self.density) {
            (Some(mass), None) => {
                require(&name, "mass", mass, mass > 0.0, "must be > 0 kg")?;
                mass
            }
            (None, Some(density)) => {
                require(
                    &name,
                    "density",
                    density,
                    density > 0.0,
                    "must be > 0 kg/m³",
                )?;
                density * parts.iter().map(|p| p.volume() as f64).sum::<f64>()
            }
            (Some(_), Some(_)) => {
                return Err(format!("object `{name}`: give mass or density, not both"));
            }
            (None, None) => {
                return Err(format!(
                    "object `{name}`: needs mass (kg) or density (kg/m³)"
                ));
            }
        };
        let rests = if self.rests.is_empty() {
            vec![Rest {
                name: "upright".into(),
                rotation: [0.0; 3],
                weight: 1.0,
            }]
        } else {
            self.rests
                .into_iter()
                .map(|r| Rest {
                    name: r.name,
                    rotation: radians(r.rotation_deg),
                    weight: r.weight,
                })
                .collect()
        };
        Ok(ObjectSpec {
            size: bounding_size(&parts),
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
        let objects = parse("ball.toml", BALL, Path::new("")).unwrap();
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
            match parse("user.toml", &text, Path::new("")) {
                Err(EnvError::InvalidCatalogue { origin, .. }) => assert_eq!(origin, "user.toml"),
                other => panic!("{text}: expected an error, got {other:?}"),
            }
        }
    }
}
