//! The closed form of each part's shape, which the camera's rays are intersected with.

use std::sync::Arc;

use rapier3d::prelude::SharedShape;

use super::intersect;
use crate::catalogue::{Geometry, Part};
use crate::math::Vec3;
use crate::mesh::MeshModel;

/// A part's shape in closed form, in the part's frame.
#[derive(Debug, Clone)]
pub(crate) enum LocalShape {
    Sphere {
        radius: f32,
    },
    Cuboid {
        half: Vec3,
    },
    Cylinder {
        half_height: f32,
        radius: f32,
    },
    /// A truncated cone along y: radius `a + b y` for |y| <= half_height.
    Cone {
        half_height: f32,
        a: f32,
        b: f32,
    },
    /// A sphere cut by the plane y = -cut.
    CutSphere {
        radius: f32,
        cut: f32,
    },
    /// Face planes `n · x <= d` of a convex hull.
    Convex {
        planes: Arc<[(Vec3, f32)]>,
    },
    /// The exact triangles of a mesh part, through their BVH.
    Mesh {
        model: Arc<MeshModel>,
    },
}

impl LocalShape {
    /// The closed form of `part`, whose physics shape is `shape` (a mesh part's is
    /// [`LocalShape::Mesh`], built from its model).
    pub(crate) fn of(part: &Part, shape: &SharedShape) -> Self {
        let f = |x: f64| x as f32;
        match &part.geometry {
            Geometry::Sphere { radius } => Self::Sphere { radius: f(*radius) },
            Geometry::Cuboid { half } => Self::Cuboid {
                half: Vec3::new(f(half[0]), f(half[1]), f(half[2])),
            },
            Geometry::Cylinder {
                half_height,
                radius,
            } => Self::Cylinder {
                half_height: f(*half_height),
                radius: f(*radius),
            },
            Geometry::Frustum {
                half_height,
                bottom_radius,
                top_radius,
            } => Self::Cone {
                half_height: f(*half_height),
                a: f(0.5 * (bottom_radius + top_radius)),
                b: f(0.5 * (top_radius - bottom_radius) / half_height),
            },
            Geometry::CutSphere { radius, cut } => Self::CutSphere {
                radius: f(*radius),
                cut: f(*cut),
            },
            Geometry::Hull { .. } => {
                let planes: Vec<(Vec3, f32)> = match shape.as_convex_polyhedron() {
                    Some(poly) => poly
                        .faces()
                        .iter()
                        .map(|face| {
                            let vertex = poly.vertices_adj_to_face()
                                [face.first_vertex_or_edge as usize]
                                as usize;
                            (face.normal, face.normal.dot(poly.points()[vertex]))
                        })
                        .collect(),
                    None => Vec::new(),
                };
                Self::Convex {
                    planes: planes.into(),
                }
            }
            // As its physics shape, an unloadable mesh (refused earlier) falls back to a dot.
            Geometry::Mesh(geometry) => crate::mesh::model(geometry)
                .map_or(Self::Sphere { radius: 1e-3 }, |model| Self::Mesh { model }),
        }
    }

    /// The first intersection with `t > t_min` of the local ray `o + t d` (d need not be unit),
    /// as (t, outward normal).
    #[inline]
    pub(super) fn intersect(
        &self,
        o: Vec3,
        d: Vec3,
        t_min: f32,
        t_max: f32,
    ) -> Option<(f32, Vec3)> {
        match self {
            Self::Sphere { radius } => intersect::sphere(o, d, *radius, t_min, t_max),
            Self::Cuboid { half } => intersect::cuboid(o, d, *half, t_min, t_max),
            Self::Cylinder {
                half_height,
                radius,
            } => intersect::cylinder(o, d, *half_height, *radius, t_min, t_max),
            Self::Cone { half_height, a, b } => {
                intersect::cone(o, d, (*half_height, *a, *b), t_min, t_max)
            }
            Self::CutSphere { radius, cut } => {
                intersect::cut_sphere(o, d, *radius, *cut, t_min, t_max)
            }
            Self::Convex { planes } => intersect::convex(o, d, planes, t_min, t_max),
            Self::Mesh { model } => model.intersect(o, d, t_min, t_max).map(|(t, n, _)| (t, n)),
        }
    }

    /// [`LocalShape::intersect`], with the triangle hit on a mesh (0 on a primitive), which
    /// [`LocalShape::material`] turns into a colour once the closest hit is known.
    #[inline]
    pub(super) fn intersect_surface(
        &self,
        o: Vec3,
        d: Vec3,
        t_min: f32,
        t_max: f32,
    ) -> Option<(f32, Vec3, u32)> {
        match self {
            Self::Mesh { model } => model.intersect(o, d, t_min, t_max),
            _ => self.intersect(o, d, t_min, t_max).map(|(t, n)| (t, n, 0)),
        }
    }

    /// The colour of the material of `triangle` where the surface has materials of its own
    /// (a mesh's `.mtl`).
    pub(super) fn material(&self, triangle: u32) -> Option<[u8; 3]> {
        match self {
            Self::Mesh { model } => model.colour_of(triangle),
            _ => None,
        }
    }
}
