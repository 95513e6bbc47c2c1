//! The shapes of the catalogue's parts: their geometry, printed pattern and pose, and the
//! parry shape each becomes. Circles in convex hulls are 16-gons; the renderer draws the
//! frustum as the exact cone and the hulls as the physics' own hulls.

use rapier3d::prelude::SharedShape;
use serde::{Deserialize, Serialize};

use crate::math::{Vec3, pose_of};
use crate::mesh::{self, MeshGeometry};

/// The shape of one part, in the part's own frame (y up), metres. A catalogue file names it
/// by `kind` with these fields (a cuboid's `half` as `half_extents`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", deny_unknown_fields)]
pub enum Geometry {
    /// A box with the given half extents.
    Cuboid {
        /// Half extents along x, y, z.
        #[serde(alias = "half_extents")]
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
    /// A closed triangle mesh from a file (module `mesh`).
    Mesh(MeshGeometry),
}

impl Geometry {
    /// This shape with every length multiplied by `factor` (a mesh's `scale` too).
    pub(crate) fn scaled(&self, factor: f64) -> Self {
        let mut g = self.clone();
        match &mut g {
            Geometry::Cuboid { half } => *half = half.map(|x| x * factor),
            Geometry::Cylinder {
                half_height,
                radius,
            } => {
                *half_height *= factor;
                *radius *= factor;
            }
            Geometry::Sphere { radius } => *radius *= factor,
            Geometry::Frustum {
                half_height,
                bottom_radius,
                top_radius,
            } => {
                *half_height *= factor;
                *bottom_radius *= factor;
                *top_radius *= factor;
            }
            Geometry::CutSphere { radius, cut } => {
                *radius *= factor;
                *cut *= factor;
            }
            Geometry::Hull { points } => {
                for p in points {
                    *p = p.map(|x| x * factor);
                }
            }
            Geometry::Mesh(mesh) => mesh.scale *= factor,
        }
        g
    }
}

/// A printed pattern on a part: a second colour laid over the base colour.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", deny_unknown_fields)]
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
    /// This pattern with its colour mapped by `recolour`.
    pub(crate) fn recoloured(self, recolour: impl Fn([u8; 3]) -> [u8; 3]) -> Self {
        match self {
            Pattern::Plain => Pattern::Plain,
            Pattern::Stripes {
                axis,
                period,
                colour,
            } => Pattern::Stripes {
                axis,
                period,
                colour: recolour(colour),
            },
            Pattern::Checks { period, colour } => Pattern::Checks {
                period,
                colour: recolour(colour),
            },
        }
    }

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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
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

impl Part {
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
            // A mesh that cannot be loaded was refused when its catalogue or world was built;
            // here it falls back like a degenerate hull.
            Geometry::Mesh(geometry) => mesh::model(geometry)
                .map(|m| m.collision.clone())
                .unwrap_or_else(|_| SharedShape::ball(1e-3)),
        }
    }

    /// The bounding box of the part at `pose`: of the exact surface for a mesh, of the physics
    /// shape otherwise.
    pub(crate) fn aabb(
        &self,
        pose: &rapier3d::math::Pose,
    ) -> rapier3d::parry::bounding_volume::Aabb {
        match &self.geometry {
            Geometry::Mesh(geometry) => match mesh::model(geometry) {
                Ok(model) => model.aabb(pose),
                Err(_) => self.shape().compute_aabb(pose),
            },
            _ => self.shape().compute_aabb(pose),
        }
    }

    /// The part's volume, m³: the enclosed volume of a mesh, the physics shape's otherwise.
    pub(crate) fn volume(&self) -> f32 {
        match &self.geometry {
            Geometry::Mesh(geometry) => mesh::model(geometry).map_or(0.0, |m| m.volume as f32),
            _ => self.shape().mass_properties(1.0).mass(),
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
