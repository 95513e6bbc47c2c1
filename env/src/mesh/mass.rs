//! Volume, centre of mass and inertia of the solid a closed surface bounds, by the divergence
//! theorem: the solid is the signed sum of the tetrahedra joining a reference point to each
//! outward triangle, so overlapping convex hulls never count a region twice.

use rapier3d::parry::mass_properties::MassProperties;

use crate::math::Vec3;

/// The signed volume bounded by `triangles` (positive when they face outwards), m³, summed in
/// f64: one tetrahedron from the origin per triangle.
pub(crate) fn volume(vertices: &[Vec3], triangles: &[[u32; 3]]) -> f64 {
    triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| vertices[i as usize].as_dvec3());
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

/// The mass properties of the solid bounded by the outward `triangles` at `density`, kg/m³
/// (parry's tetrahedral sum about the centre of mass).
pub(crate) fn of_closed_surface(
    vertices: &[Vec3],
    triangles: &[[u32; 3]],
    density: f32,
) -> MassProperties {
    MassProperties::from_trimesh(density, vertices, triangles)
}
