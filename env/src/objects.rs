//! The object catalogue: 6 training and 9 test objects built from primitives and convex hulls.
//!
//! Sizes are those of real household objects; masses are real masses (the effective density of a
//! hollow object is its mass over its volume); friction is the coefficient of the object's surface
//! against a rubber finger pad, from published dry-friction tables (rubber on cardboard 0.5-0.6,
//! on smooth plastic 0.4-0.5, on glazed ceramic 0.5-0.6, on varnished wood 0.5, on tinplate
//! 0.3-0.4) and, for the salt shaker, on glass with a film of grease and salt (0.15). Whether a
//! part can be grasped then follows from its width against the hand's opening, its height
//! against the fingers' reach, and its slope against friction.

use std::sync::OnceLock;

use rapier3d::prelude::SharedShape;
use serde::Serialize;

use crate::error::EnvError;
use crate::math::{Vec3, pose_of};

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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ObjectSet {
    /// One of [`TRAIN_OBJECTS`].
    Train,
    /// One of [`TEST_OBJECTS`].
    Test,
}

/// The shape of one part, in the part's own frame (y up), metres.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Geometry {
    /// A box with the given half extents.
    Cuboid {
        /// Half extents along x, y, z.
        half: [f64; 3],
    },
    /// A cylinder along y.
    Cylinder {
        /// Half of the height.
        half_height: f64,
        /// Radius.
        radius: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// A truncated cone along y (a convex hull of two 16-gons; drawn as the exact cone).
    Frustum {
        /// Half of the height.
        half_height: f64,
        /// Radius at the bottom (y = -half_height).
        bottom_radius: f64,
        /// Radius at the top (y = +half_height).
        top_radius: f64,
    },
    /// A sphere of `radius` cut flat at `cut` below its centre (a convex hull).
    CutSphere {
        /// Radius.
        radius: f64,
        /// Distance of the flat cut below the centre.
        cut: f64,
    },
    /// The convex hull of points.
    Hull {
        /// The points.
        points: Vec<[f64; 3]>,
    },
}

/// A printed pattern on a part: a second colour laid over the base colour.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Pattern {
    /// Only the base colour.
    Plain,
    /// Bands across one axis of the part's frame.
    Stripes {
        /// 0 = x, 1 = y, 2 = z.
        axis: usize,
        /// Width of one band, metres.
        period: f64,
        /// Colour of every other band.
        colour: [u8; 3],
    },
    /// A 3-D checkerboard of cubes.
    Checks {
        /// Side of one square, metres.
        period: f64,
        /// Colour of every other square.
        colour: [u8; 3],
    },
}

impl Pattern {
    /// The colour at point `p` of the part's frame, given the base colour.
    pub fn colour_at(&self, base: [u8; 3], p: [f32; 3]) -> [u8; 3] {
        let odd = |x: f32, period: f64| ((x as f64 / period).floor() as i64).rem_euclid(2) == 1;
        match *self {
            Pattern::Plain => base,
            Pattern::Stripes {
                axis,
                period,
                colour,
            } => {
                if odd(p[axis.min(2)], period) {
                    colour
                } else {
                    base
                }
            }
            Pattern::Checks { period, colour } => {
                let n: i64 = p.iter().map(|&x| (x as f64 / period).floor() as i64).sum();
                if n.rem_euclid(2) == 1 { colour } else { base }
            }
        }
    }
}

/// One rigid part of an object.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Part {
    /// The shape.
    pub geometry: Geometry,
    /// The part's centre in the object's frame, metres.
    pub offset: [f64; 3],
    /// The part's rotation in the object's frame, as an axis-angle vector (radians).
    pub rotation: [f64; 3],
    /// Base colour, sRGB.
    pub colour: [u8; 3],
    /// Printed pattern.
    pub pattern: Pattern,
}

/// A stable resting orientation: the object's frame rotated by `rotation` (axis-angle, radians)
/// before a random yaw, then lowered onto the table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rest {
    /// What the pose is (for example `upright`, `lying`).
    pub name: &'static str,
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
    pub material: &'static str,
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

impl Part {
    fn new(geometry: Geometry, offset: [f64; 3], colour: [u8; 3]) -> Self {
        Self {
            geometry,
            offset,
            rotation: [0.0; 3],
            colour,
            pattern: Pattern::Plain,
        }
    }

    fn rotated(mut self, rotation: [f64; 3]) -> Self {
        self.rotation = rotation;
        self
    }

    fn patterned(mut self, pattern: Pattern) -> Self {
        self.pattern = pattern;
        self
    }

    /// The parry shape of this part, in its own frame.
    pub fn shape(&self) -> SharedShape {
        let f = |x: f64| x as f32;
        match &self.geometry {
            Geometry::Cuboid { half } => SharedShape::cuboid(f(half[0]), f(half[1]), f(half[2])),
            Geometry::Cylinder {
                half_height,
                radius,
            } => SharedShape::cylinder(f(*half_height), f(*radius)),
            Geometry::Sphere { radius } => SharedShape::ball(f(*radius)),
            Geometry::Frustum {
                half_height,
                bottom_radius,
                top_radius,
            } => {
                let mut points = ring(*bottom_radius, -half_height);
                points.extend(ring(*top_radius, *half_height));
                hull(&points)
            }
            Geometry::CutSphere { radius, cut } => hull(&cut_sphere_points(*radius, *cut)),
            Geometry::Hull { points } => {
                let points: Vec<Vec3> = points
                    .iter()
                    .map(|p| Vec3::new(f(p[0]), f(p[1]), f(p[2])))
                    .collect();
                hull(&points)
            }
        }
    }

    /// The part's pose in the object's frame.
    pub fn local_pose(&self) -> rapier3d::math::Pose {
        pose_of(self.offset, self.rotation)
    }
}

/// Number of sides of the polygons that approximate circles in hulls.
const RING_SIDES: usize = 16;

fn ring(radius: f64, y: f64) -> Vec<Vec3> {
    (0..RING_SIDES)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / RING_SIDES as f64;
            Vec3::new(
                (radius * a.cos()) as f32,
                y as f32,
                (radius * a.sin()) as f32,
            )
        })
        .collect()
}

fn cut_sphere_points(radius: f64, cut: f64) -> Vec<Vec3> {
    let mut points = Vec::new();
    let bottom = (radius * radius - cut * cut).max(0.0).sqrt();
    points.extend(ring(bottom, -cut));
    let low = (-cut / radius).asin();
    let rows = 4;
    for k in 1..=rows {
        let lat = low + (std::f64::consts::FRAC_PI_2 - low) * k as f64 / rows as f64;
        if k == rows {
            points.push(Vec3::new(0.0, radius as f32, 0.0));
        } else {
            points.extend(ring(radius * lat.cos(), radius * lat.sin()));
        }
    }
    points
}

fn hull(points: &[Vec3]) -> SharedShape {
    // The catalogue's point sets are non-degenerate by construction, so the hull exists; a
    // user-built degenerate hull falls back to a tiny ball rather than panicking.
    SharedShape::convex_hull(points).unwrap_or_else(|| SharedShape::ball(1e-3))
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
            }
        }
        spec.size = bounding_size(&spec.parts);
        Ok(spec)
    }
}

/// Extents of the bounding box of `parts` in the object's frame.
fn bounding_size(parts: &[Part]) -> [f64; 3] {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for part in parts {
        let aabb = part.shape().compute_aabb(&part.local_pose());
        for k in 0..3 {
            lo[k] = lo[k].min(aabb.mins[k] as f64);
            hi[k] = hi[k].max(aabb.maxs[k] as f64);
        }
    }
    std::array::from_fn(|k| ((hi[k] - lo[k]) * 1e4).round() / 1e4)
}

/// The catalogue: the 6 training objects, then the 9 test objects, in the order of
/// [`TRAIN_OBJECTS`] and [`TEST_OBJECTS`].
pub fn catalogue() -> &'static [ObjectSpec] {
    static CATALOGUE: OnceLock<Vec<ObjectSpec>> = OnceLock::new();
    CATALOGUE.get_or_init(build_catalogue)
}

/// The catalogue entry called `name`, or an error listing the known names.
pub fn find_object(name: &str) -> Result<&'static ObjectSpec, EnvError> {
    catalogue()
        .iter()
        .find(|o| o.name == name)
        .ok_or_else(|| EnvError::UnknownObject {
            name: name.to_string(),
            known: catalogue()
                .iter()
                .map(|o| o.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        })
}

/// The index of an object in the catalogue; its mask id is this plus one.
pub fn object_index(name: &str) -> Result<usize, EnvError> {
    let spec = find_object(name)?;
    Ok(catalogue()
        .iter()
        .position(|o| std::ptr::eq(o, spec))
        .unwrap_or(0))
}

const UPRIGHT: Rest = Rest {
    name: "upright",
    rotation: [0.0; 3],
    weight: 1.0,
};
const QUARTER: f64 = std::f64::consts::FRAC_PI_2;

fn cuboid(hx: f64, hy: f64, hz: f64) -> Geometry {
    Geometry::Cuboid { half: [hx, hy, hz] }
}
fn cylinder(half_height: f64, radius: f64) -> Geometry {
    Geometry::Cylinder {
        half_height,
        radius,
    }
}
fn frustum(half_height: f64, bottom_radius: f64, top_radius: f64) -> Geometry {
    Geometry::Frustum {
        half_height,
        bottom_radius,
        top_radius,
    }
}

#[allow(clippy::too_many_arguments)]
fn object(
    name: &str,
    set: ObjectSet,
    material: &'static str,
    mass: f64,
    friction: f64,
    restitution: f64,
    parts: Vec<Part>,
    rests: Vec<Rest>,
) -> ObjectSpec {
    ObjectSpec {
        name: name.to_string(),
        set,
        material,
        size: bounding_size(&parts),
        mass,
        friction,
        restitution,
        parts,
        rests,
    }
}

fn build_catalogue() -> Vec<ObjectSpec> {
    use ObjectSet::{Test, Train};
    let lying_x = |weight| Rest {
        name: "lying",
        rotation: [0.0, 0.0, QUARTER],
        weight,
    };
    let on_side = |weight| Rest {
        name: "on_side",
        rotation: [QUARTER, 0.0, 0.0],
        weight,
    };
    let upside_down = |weight| Rest {
        name: "upside_down",
        rotation: [std::f64::consts::PI, 0.0, 0.0],
        weight,
    };
    let blue = [30, 70, 220];
    let pink = [235, 80, 160];
    let iron = [120, 40, 200];
    let yellow = [245, 205, 20];
    vec![
        // A big foam play ball, 10 cm: barely narrower than the opening.
        object(
            "blue_ball",
            Train,
            "foam rubber",
            0.07,
            0.8,
            0.3,
            vec![Part::new(Geometry::Sphere { radius: 0.05 }, [0.0; 3], blue)],
            vec![UPRIGHT],
        ),
        // A 10 x 5 x 6.5 cm cardboard box: graspable across, not along its diagonal.
        object(
            "pink_box",
            Train,
            "printed cardboard",
            0.15,
            0.55,
            0.1,
            vec![Part::new(cuboid(0.05, 0.025, 0.0325), [0.0; 3], pink)],
            vec![
                Rest {
                    name: "flat",
                    rotation: [0.0; 3],
                    weight: 0.7,
                },
                on_side(0.3),
            ],
        ),
        // A 0.5 l PET bottle, empty, 23 cm tall: body, conic shoulder, neck and cap.
        object(
            "plastic_bottle",
            Train,
            "PET",
            0.04,
            0.45,
            0.2,
            vec![
                Part::new(cylinder(0.07, 0.032), [0.0, 0.07, 0.0], [40, 180, 90]),
                Part::new(frustum(0.02, 0.032, 0.013), [0.0, 0.16, 0.0], [40, 180, 90]),
                Part::new(cylinder(0.015, 0.013), [0.0, 0.195, 0.0], [40, 180, 90]),
                Part::new(cylinder(0.008, 0.015), [0.0, 0.218, 0.0], [230, 60, 20]),
            ],
            vec![
                Rest {
                    weight: 0.5,
                    ..UPRIGHT
                },
                lying_x(0.5),
            ],
        ),
        // A ceramic mug, 8.2 cm across and 9.5 cm tall, with a C-shaped handle.
        object(
            "mug",
            Train,
            "glazed ceramic",
            0.33,
            0.55,
            0.1,
            vec![
                Part::new(cylinder(0.0475, 0.041), [0.0, 0.0475, 0.0], [200, 30, 40]),
                Part::new(
                    cuboid(0.016, 0.005, 0.006),
                    [0.054, 0.078, 0.0],
                    [200, 30, 40],
                ),
                Part::new(
                    cuboid(0.016, 0.005, 0.006),
                    [0.054, 0.020, 0.0],
                    [200, 30, 40],
                ),
                Part::new(
                    cuboid(0.005, 0.034, 0.006),
                    [0.070, 0.049, 0.0],
                    [200, 30, 40],
                ),
            ],
            vec![UPRIGHT],
        ),
        // A travel steam iron, 25 x 12 cm, 0.9 kg: the body is too wide for the hand, the
        // handle is not.
        object(
            "steam_iron",
            Train,
            "plastic handle, steel sole",
            0.9,
            0.5,
            0.05,
            vec![
                Part::new(
                    Geometry::Hull {
                        points: iron_outline(0.0, 0.012, 1.0),
                    },
                    [0.0; 3],
                    [40, 150, 170],
                ),
                Part::new(
                    Geometry::Hull {
                        points: iron_outline(0.012, 0.06, 0.8),
                    },
                    [0.0; 3],
                    iron,
                ),
                Part::new(cuboid(0.065, 0.0125, 0.014), [0.0, 0.115, 0.0], iron),
                Part::new(cuboid(0.012, 0.025, 0.012), [-0.055, 0.085, 0.0], iron),
                Part::new(cuboid(0.012, 0.025, 0.012), [0.055, 0.085, 0.0], iron),
            ],
            vec![UPRIGHT],
        ),
        // A PVC bath duck: a flat-bottomed round body 9 cm across, a head, a beak.
        object(
            "rubber_duck",
            Train,
            "PVC",
            0.05,
            0.7,
            0.3,
            vec![
                Part::new(
                    Geometry::CutSphere {
                        radius: 0.045,
                        cut: 0.035,
                    },
                    [0.0, 0.035, 0.0],
                    yellow,
                ),
                Part::new(
                    Geometry::Sphere { radius: 0.026 },
                    [0.025, 0.098, 0.0],
                    yellow,
                ),
                Part::new(
                    cuboid(0.014, 0.005, 0.012),
                    [0.058, 0.093, 0.0],
                    [250, 120, 10],
                ),
            ],
            vec![UPRIGHT],
        ),
        // A tennis ball, 6.6 cm.
        object(
            "ball",
            Test,
            "felt",
            0.058,
            0.8,
            0.5,
            vec![Part::new(
                Geometry::Sphere { radius: 0.033 },
                [0.0; 3],
                [240, 120, 20],
            )],
            vec![UPRIGHT],
        ),
        // A 16 x 3 x 6 cm plastic pencil box.
        object(
            "pencil_box",
            Test,
            "smooth plastic",
            0.12,
            0.4,
            0.1,
            vec![
                Part::new(cuboid(0.08, 0.015, 0.03), [0.0; 3], [70, 60, 200]).patterned(
                    Pattern::Stripes {
                        axis: 0,
                        period: 0.025,
                        colour: [120, 200, 250],
                    },
                ),
            ],
            vec![
                Rest {
                    name: "flat",
                    rotation: [0.0; 3],
                    weight: 0.7,
                },
                on_side(0.3),
            ],
        ),
        // A polypropylene cup widening upwards, 8 cm across at the rim, 10 cm tall.
        object(
            "plastic_cup",
            Test,
            "polypropylene",
            0.012,
            0.45,
            0.2,
            vec![Part::new(
                frustum(0.05, 0.028, 0.04),
                [0.0; 3],
                [20, 180, 220],
            )],
            vec![
                Rest {
                    weight: 0.7,
                    ..UPRIGHT
                },
                upside_down(0.3),
            ],
        ),
        // A standing 5.5 x 13 x 5.5 cm tea box with printed stripes.
        object(
            "tea_box_1",
            Test,
            "printed cardboard",
            0.1,
            0.55,
            0.1,
            vec![
                Part::new(cuboid(0.0275, 0.065, 0.0275), [0.0; 3], [30, 160, 60]).patterned(
                    Pattern::Stripes {
                        axis: 1,
                        period: 0.02,
                        colour: [240, 220, 30],
                    },
                ),
            ],
            vec![UPRIGHT],
        ),
        // A standing 7.5 x 10 x 4.5 cm tea box printed with checks.
        object(
            "tea_box_2",
            Test,
            "printed cardboard",
            0.08,
            0.55,
            0.1,
            vec![
                Part::new(cuboid(0.0375, 0.05, 0.0225), [0.0; 3], [210, 40, 40]).patterned(
                    Pattern::Checks {
                        period: 0.015,
                        colour: [250, 170, 30],
                    },
                ),
            ],
            vec![UPRIGHT],
        ),
        // A 31 cm wooden toy bat lying on its barrel: barrel, taper, handle, knob along x.
        object(
            "bat",
            Test,
            "varnished wood",
            0.2,
            0.5,
            0.2,
            vec![
                Part::new(cylinder(0.07, 0.022), [0.07, 0.0, 0.0], [200, 110, 30])
                    .rotated([0.0, 0.0, QUARTER]),
                Part::new(
                    frustum(0.03, 0.012, 0.022),
                    [-0.03, 0.0, 0.0],
                    [200, 110, 30],
                )
                .rotated([0.0, 0.0, -QUARTER]),
                Part::new(cylinder(0.05, 0.012), [-0.11, 0.0, 0.0], [200, 110, 30])
                    .rotated([0.0, 0.0, QUARTER]),
                Part::new(cylinder(0.005, 0.018), [-0.165, 0.0, 0.0], [40, 40, 160])
                    .rotated([0.0, 0.0, QUARTER]),
            ],
            vec![Rest {
                name: "lying",
                ..UPRIGHT
            }],
        ),
        // A conic glass salt shaker with a metal cap: its slope beats the friction of greasy
        // glass.
        object(
            "salt_shaker",
            Test,
            "greasy glass",
            0.12,
            0.15,
            0.1,
            vec![
                Part::new(
                    frustum(0.035, 0.03, 0.016),
                    [0.0, 0.035, 0.0],
                    [150, 40, 180],
                ),
                Part::new(cylinder(0.008, 0.016), [0.0, 0.078, 0.0], [200, 170, 30]),
            ],
            vec![UPRIGHT],
        ),
        // A large food tin, 12 cm across: wider than the hand opens, and smooth.
        object(
            "can",
            Test,
            "tinplate",
            0.5,
            0.35,
            0.1,
            vec![
                Part::new(cylinder(0.06, 0.06), [0.0, 0.06, 0.0], [220, 50, 30]).patterned(
                    Pattern::Stripes {
                        axis: 1,
                        period: 0.03,
                        colour: [250, 210, 0],
                    },
                ),
            ],
            vec![UPRIGHT],
        ),
        // An open wicker basket, 18 x 9 x 14 cm, walls 8 mm thick: only a wall can be pinched.
        object(
            "basket",
            Test,
            "wicker",
            0.25,
            0.6,
            0.1,
            vec![
                Part::new(cuboid(0.09, 0.004, 0.07), [0.0, 0.004, 0.0], [180, 120, 40]),
                Part::new(
                    cuboid(0.09, 0.041, 0.004),
                    [0.0, 0.049, 0.066],
                    [180, 120, 40],
                ),
                Part::new(
                    cuboid(0.09, 0.041, 0.004),
                    [0.0, 0.049, -0.066],
                    [180, 120, 40],
                ),
                Part::new(
                    cuboid(0.004, 0.041, 0.062),
                    [0.086, 0.049, 0.0],
                    [160, 100, 30],
                ),
                Part::new(
                    cuboid(0.004, 0.041, 0.062),
                    [-0.086, 0.049, 0.0],
                    [160, 100, 30],
                ),
            ],
            vec![UPRIGHT],
        ),
    ]
}

/// The outline of a steam iron's sole (pointed at +x) between heights `y0` and `y1`, scaled by
/// `scale` in plan.
fn iron_outline(y0: f64, y1: f64, scale: f64) -> Vec<[f64; 3]> {
    let plan = [
        (-0.12, 0.06),
        (-0.12, -0.06),
        (0.04, 0.055),
        (0.04, -0.055),
        (0.13, 0.0),
    ];
    let mut points = Vec::new();
    for y in [y0, y1] {
        for (x, z) in plan {
            points.push([x * scale, y, z * scale]);
        }
    }
    points
}
