//! Ray casting the exact surface for the camera and the grasp's aimed ray (parry's `TriMesh`
//! ray cast through its BVH), and the shading normals: flat, or smooth by interpolating across
//! each triangle the corner normals, each the area-weighted mean of the faces at that corner
//! that bend less than [`CREASE_DEG`] from the triangle, so sharp edges stay sharp.

use rapier3d::parry::query::{Ray, RayCast};

use super::{CREASE_DEG, MeshModel, Normals};
use crate::math::Vec3;

impl MeshModel {
    /// The colour of `triangle`'s material, if it has one.
    pub(crate) fn colour_of(&self, triangle: u32) -> Option<[u8; 3]> {
        self.colours.get(triangle as usize).copied().flatten()
    }

    /// The first hit with `t_min < t < t_max` of the ray `o + t d` in the part's frame (d need
    /// not be unit), as (t, shading normal, triangle index).
    pub(crate) fn intersect(
        &self,
        o: Vec3,
        d: Vec3,
        t_min: f32,
        t_max: f32,
    ) -> Option<(f32, Vec3, u32)> {
        let ray = Ray::new(o + d * t_min, d);
        let hit = self
            .trimesh
            .cast_local_ray_and_get_normal(&ray, t_max - t_min, false)?;
        let t = hit.time_of_impact;
        if t <= 0.0 {
            return None;
        }
        let triangle = hit.subshape as usize;
        let normals = self.corner_normals.get(triangle)?;
        let [a, b, c] =
            self.trimesh.indices()[triangle].map(|i| self.trimesh.vertices()[i as usize]);
        let p = ray.point_at(t);
        let n = (b - a).cross(c - a);
        let area = n.length_squared();
        // Barycentric weights of p from the sub-triangle areas.
        let wb = (p - a).cross(c - a).dot(n) / area;
        let wc = (b - a).cross(p - a).dot(n) / area;
        let shading = normals[0] * (1.0 - wb - wc) + normals[1] * wb + normals[2] * wc;
        Some((
            t + t_min,
            shading.normalize_or(n.normalize()),
            triangle as u32,
        ))
    }
}

/// Per triangle, the shading normal at each of its corners.
pub(crate) fn corner_normals(
    vertices: &[Vec3],
    triangles: &[[u32; 3]],
    kind: Normals,
) -> Vec<[Vec3; 3]> {
    let face: Vec<Vec3> = triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| vertices[i as usize]);
            (b - a).cross(c - a)
        })
        .collect();
    if kind == Normals::Flat {
        return face.iter().map(|n| [n.normalize(); 3]).collect();
    }
    let mut incident: Vec<Vec<u32>> = vec![Vec::new(); vertices.len()];
    for (k, t) in triangles.iter().enumerate() {
        for &v in t {
            incident[v as usize].push(k as u32);
        }
    }
    let cos_crease = CREASE_DEG.to_radians().cos() as f32;
    triangles
        .iter()
        .zip(&face)
        .map(|(t, own)| {
            let own_unit = own.normalize();
            t.map(|v| {
                incident[v as usize]
                    .iter()
                    .map(|&s| face[s as usize])
                    .filter(|n| n.normalize().dot(own_unit) >= cos_crease)
                    .fold(Vec3::ZERO, |sum, n| sum + n)
                    .normalize_or(own_unit)
            })
        })
        .collect()
}
