//! The contact shape of a mesh: the mesh itself as a convex polyhedron when it is convex (no
//! vertex in front of any triangle's plane), else parry's VHACD approximate convex
//! decomposition with the hulls computed from the mesh's own triangles inside each voxel part
//! (`compute_exact_convex_hulls`), so no hull reaches past the surface by a voxel. Convexity is
//! tested on the planes rather than by comparing with a recomputed hull: parry's quickhull can
//! lose faces on rings of many coplanar points (a 256-sided cap), which would call a mug convex.
//!
//! A hull of more than [`MAX_HULL_VERTICES`] vertices (a slice of a finely lathed cup has
//! hundreds) is replaced by the hull of that many of its vertices chosen by farthest-point
//! sampling: contacts against a polyhedron cost in its vertices, and the smaller hull lies
//! inside the exact one (on a 620-sided cup it is within a fraction of a millimetre).

use std::path::Path;

use rapier3d::math::Pose;
use rapier3d::parry::transformation::vhacd::{VHACD, VHACDParameters};
use rapier3d::prelude::SharedShape;

use super::{Decomposition, Surface, derived, error};
use crate::error::EnvError;
use crate::math::Vec3;

/// How far a vertex may stand in front of a triangle's plane in a convex mesh, as a share of
/// the mesh's largest extent (f32 rounding of the vertices).
const CONVEX_TOLERANCE: f32 = 1e-5;

/// Most vertices of one contact hull.
pub(crate) const MAX_HULL_VERTICES: usize = 32;

/// The contact shape of `surface` and its number of convex hulls; the decomposition's hulls
/// are kept in the derived store under `key` (the mesh's bytes and parameters).
pub(crate) fn collision_shape(
    file: &Path,
    surface: &Surface,
    params: &Decomposition,
    key: &str,
) -> Result<(SharedShape, usize), EnvError> {
    if is_convex(surface) {
        let hull = convex(&surface.vertices, &surface.triangles)
            .ok_or_else(|| error(file, None, "the mesh is flat: its points span no volume"))?;
        return Ok((hull, 1));
    }
    let vhacd = VHACDParameters {
        resolution: params.resolution,
        max_convex_hulls: params.max_hulls,
        concavity: params.concavity as f32,
        ..VHACDParameters::default()
    };
    // Per hull, its points and triangles as the decomposition gives them (before reduction).
    type Hulls = Vec<(Vec<[f32; 3]>, Vec<[u32; 3]>)>;
    let hulls: Hulls = derived(&format!("hulls\u{1f}{key}"), || {
        let decomposition = VHACD::decompose(&vhacd, &surface.vertices, &surface.triangles, true);
        Ok::<_, EnvError>(
            decomposition
                .compute_exact_convex_hulls(&surface.vertices, &surface.triangles)
                .into_iter()
                .map(|(points, triangles)| {
                    (points.iter().map(|p| p.to_array()).collect(), triangles)
                })
                .collect(),
        )
    })?;
    let parts: Vec<(Pose, SharedShape)> = hulls
        .into_iter()
        .filter_map(|(points, triangles)| {
            let points: Vec<Vec3> = points.into_iter().map(Vec3::from_array).collect();
            convex(&points, &triangles)
        })
        .map(|shape| (Pose::IDENTITY, shape))
        .collect();
    if parts.is_empty() {
        return Err(error(
            file,
            None,
            "the convex decomposition found no hull (is the mesh too thin for its resolution?)",
        ));
    }
    let count = parts.len();
    Ok((SharedShape::compound(parts), count))
}

/// Whether no vertex of `surface` stands in front of the plane of any of its triangles.
fn is_convex(surface: &Surface) -> bool {
    let (lo, hi) = surface.vertices.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), v| (lo.min(*v), hi.max(*v)),
    );
    let tolerance = CONVEX_TOLERANCE * (hi - lo).max_element();
    surface.triangles.iter().all(|t| {
        let [a, b, c] = t.map(|i| surface.vertices[i as usize]);
        let normal = (b - a).cross(c - a).normalize();
        surface
            .vertices
            .iter()
            .all(|v| normal.dot(*v - a) <= tolerance)
    })
}

/// The convex polyhedron of a convex triangle mesh (or the hull of its points where parry does
/// not accept the mesh as it is), reduced to [`MAX_HULL_VERTICES`] vertices.
fn convex(points: &[Vec3], triangles: &[[u32; 3]]) -> Option<SharedShape> {
    if points.len() > MAX_HULL_VERTICES {
        return SharedShape::convex_hull(&farthest_points(points, MAX_HULL_VERTICES));
    }
    SharedShape::convex_mesh(points.to_vec(), triangles)
        .or_else(|| SharedShape::convex_hull(points))
}

/// `count` of `points` chosen greedily, each the farthest from those chosen before, starting
/// with the farthest from their centroid (first in order on ties, so the choice is fixed).
fn farthest_points(points: &[Vec3], count: usize) -> Vec<Vec3> {
    let centroid = points.iter().copied().sum::<Vec3>() / points.len() as f32;
    let farthest = |distance: &[f32]| {
        (0..distance.len()).fold(0, |best, i| {
            if distance[i] > distance[best] {
                i
            } else {
                best
            }
        })
    };
    let mut distance: Vec<f32> = points
        .iter()
        .map(|p| p.distance_squared(centroid))
        .collect();
    let mut chosen = Vec::with_capacity(count);
    for _ in 0..count {
        let next = points[farthest(&distance)];
        chosen.push(next);
        for (d, p) in distance.iter_mut().zip(points) {
            *d = d.min(p.distance_squared(next));
        }
    }
    chosen
}
