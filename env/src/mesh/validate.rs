//! The checks a mesh passes before it becomes a part, each refusal naming the file: finite
//! coordinates, triangles with three distinct corners and an area, a closed and consistently
//! oriented surface (every edge shared by exactly two triangles that traverse it in opposite
//! directions), a volume, and a largest extent of 1-50 cm after scaling. Corners at the same
//! position are welded first (STL files repeat them, OBJ files may). A surface whose triangles
//! all face inwards is turned outwards rather than refused.

use std::collections::HashMap;
use std::path::Path;

use super::load::RawMesh;
use super::{Surface, error, mass};
use crate::error::EnvError;
use crate::math::Vec3;

/// Smallest and largest allowed extent of a mesh after scaling, metres.
pub(crate) const EXTENT_RANGE: (f64, f64) = (0.01, 0.5);

/// Smallest enclosed volume, m³ (1 mm³): below it the mesh is a sheet.
const MIN_VOLUME: f64 = 1e-9;

/// `raw` scaled by `scale` (file units to metres), welded and checked.
pub(crate) fn closed_surface(file: &Path, raw: RawMesh, scale: f64) -> Result<Surface, EnvError> {
    if raw.triangles.is_empty() {
        return Err(error(file, None, "the mesh has no triangles"));
    }
    if let Some(k) = raw
        .positions
        .iter()
        .position(|p| !p.iter().all(|c| c.is_finite()))
    {
        return Err(error(file, None, format!("vertex {k} is not finite")));
    }
    let (vertices, mut triangles) = weld(&raw, scale);
    for (k, t) in triangles.iter().enumerate() {
        let [a, b, c] = t.map(|i| vertices[i as usize]);
        if (b - a).cross(c - a).length_squared() == 0.0 {
            return Err(error(
                file,
                None,
                format!(
                    "triangle {k} is degenerate (its corners are not three distinct, non-collinear points)"
                ),
            ));
        }
    }
    check_closed(file, &triangles)?;
    let (lo, hi) = vertices.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), v| (lo.min(*v), hi.max(*v)),
    );
    let extent = (hi - lo).max_element() as f64;
    if !(EXTENT_RANGE.0..=EXTENT_RANGE.1).contains(&extent) {
        return Err(error(
            file,
            None,
            format!(
                "largest extent {:.4} m after scale {scale} is outside {}-{} m",
                extent, EXTENT_RANGE.0, EXTENT_RANGE.1
            ),
        ));
    }
    let volume = mass::volume(&vertices, &triangles);
    if volume.abs() < MIN_VOLUME {
        return Err(error(
            file,
            None,
            format!("the mesh encloses no volume ({volume:e} m³)"),
        ));
    }
    if volume < 0.0 {
        for t in &mut triangles {
            t.swap(1, 2);
        }
    }
    Ok(Surface {
        vertices,
        triangles,
        colours: raw.colours,
    })
}

/// The positions of `raw` scaled to f32 metres with equal positions merged, and its triangles
/// re-indexed; vertices no triangle uses are dropped.
fn weld(raw: &RawMesh, scale: f64) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut index: HashMap<[u32; 3], u32> = HashMap::new();
    let mut vertices = Vec::new();
    let triangles = raw
        .triangles
        .iter()
        .map(|t| {
            t.map(|i| {
                let p = raw.positions[i as usize].map(|c| (c * scale) as f32);
                *index.entry(p.map(f32::to_bits)).or_insert_with(|| {
                    vertices.push(Vec3::from_array(p));
                    vertices.len() as u32 - 1
                })
            })
        })
        .collect();
    (vertices, triangles)
}

/// An error unless every directed edge occurs once and its reverse once.
fn check_closed(file: &Path, triangles: &[[u32; 3]]) -> Result<(), EnvError> {
    let mut edges: HashMap<(u32, u32), u32> = HashMap::with_capacity(triangles.len() * 3);
    for t in triangles {
        for k in 0..3 {
            *edges.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
        }
    }
    // Sorted, so the edge named in the error does not depend on the hash order.
    let mut sorted: Vec<(&(u32, u32), &u32)> = edges.iter().collect();
    sorted.sort_unstable();
    for (&(a, b), &count) in sorted {
        if count > 1 {
            return Err(error(
                file,
                None,
                format!(
                    "the edge from vertex {a} to {b} is used by {count} triangles in the same direction (non-manifold or inconsistently oriented)"
                ),
            ));
        }
        if !edges.contains_key(&(b, a)) {
            return Err(error(
                file,
                None,
                format!(
                    "the mesh is open: the edge between vertices {a} and {b} borders one triangle only (a closed surface is required)"
                ),
            ));
        }
    }
    Ok(())
}
