//! The software camera: analytic ray casting of the table and of each part's own shape, Lambert
//! shading with a directional light, ambient term and cast shadows.
//!
//! Rays are never sent through a scene-wide query pipeline: the table is a plane intersected in
//! closed form, object parts are tested only inside the object's projected bounding box, and
//! shadow rays only for table points inside the projected shadow of the object's bounding box.
//! Parts are intersected analytically (spheres, boxes, cylinders, and convex hulls as the
//! intersection of their face half-spaces, taken from the very hull the physics uses), so RGB,
//! depth and mask come from one ray per pixel and agree pixel for pixel.

mod intersect;
mod shape;

use rapier3d::math::Pose;
use rapier3d::prelude::SharedShape;

use crate::camera::Camera;
use crate::catalogue::Pattern;
use crate::math::Vec3;
use crate::observation::Observation;

pub(crate) use shape::LocalShape;

type Mat3 = rapier3d::glamx::Mat3;

/// Half extents of the table top (x, z), metres; its top is the plane y = 0.
pub const TABLE_HALF: [f32; 2] = [0.6, 0.5];
/// Grey of the table (zero saturation).
pub const TABLE_GREY: u8 = 150;
/// Grey of the background, where a ray meets nothing.
pub const BACKGROUND_GREY: u8 = 45;

/// A part placed in the world, ready for ray casting.
#[derive(Debug, Clone)]
pub(crate) struct Solid {
    pub(crate) shape: LocalShape,
    /// Local to world rotation, and its transpose.
    rot: Mat3,
    rot_t: Mat3,
    pos: Vec3,
    pub(crate) colour: [u8; 3],
    pub(crate) pattern: Pattern,
    /// Mask id (0 is table and background).
    pub(crate) id: u8,
    pub(crate) aabb: (Vec3, Vec3),
    /// Bounding sphere of the AABB, for cheap rejection of shadow rays.
    centre: Vec3,
    radius: f32,
}

impl Solid {
    /// A solid of `shape` (closed form `local`) at world `pose`.
    pub(crate) fn new(
        local: LocalShape,
        shape: &SharedShape,
        pose: &Pose,
        colour: [u8; 3],
        pattern: Pattern,
        id: u8,
    ) -> Self {
        let rot = Mat3::from_quat(pose.rotation);
        let aabb = match &local {
            LocalShape::Mesh { model } => model.aabb(pose),
            _ => shape.compute_aabb(pose),
        };
        Self {
            shape: local,
            rot,
            rot_t: rot.transpose(),
            pos: pose.translation,
            colour,
            pattern,
            id,
            aabb: (aabb.mins, aabb.maxs),
            centre: (aabb.mins + aabb.maxs) * 0.5,
            radius: 0.5 * (aabb.maxs - aabb.mins).length(),
        }
    }

    /// Whether the half-line from `p` along the unit vector `l` misses the bounding sphere.
    #[inline]
    fn misses(&self, p: Vec3, l: Vec3) -> bool {
        let v = self.centre - p;
        let along = v.dot(l);
        along < -self.radius || v.length_squared() - along * along > self.radius * self.radius
    }

    /// The world ray `o + t d` in the part's frame.
    #[inline]
    fn local_ray(&self, o: Vec3, d: Vec3) -> (Vec3, Vec3) {
        (self.rot_t * (o - self.pos), self.rot_t * d)
    }
}

/// The closest hit of a world ray among solids.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Hit {
    /// Distance along the ray (in units of its direction's length).
    pub(crate) t: f32,
    /// Which solid.
    pub(crate) solid: usize,
    /// The point hit, in the solid's frame.
    pub(crate) local: Vec3,
    /// The outward normal there, in the world.
    pub(crate) normal: Vec3,
    /// The colour of the material hit, where the surface has materials (else the solid's).
    pub(crate) material: Option<[u8; 3]>,
}

/// The closest hit of a world ray among `solids`.
pub(crate) fn cast(solids: &[Solid], o: Vec3, d: Vec3, t_max: f32) -> Option<Hit> {
    cast_some(solids, o, d, t_max, |_| true)
}

/// [`cast`] restricted to the solids `keep` accepts.
#[inline]
fn cast_some(
    solids: &[Solid],
    o: Vec3,
    d: Vec3,
    t_max: f32,
    keep: impl Fn(usize) -> bool,
) -> Option<Hit> {
    // The material is looked up once, for the closest hit: the loop stays as light as a
    // primitive's test.
    let mut best: Option<(f32, usize, Vec3, Vec3, u32)> = None;
    let mut limit = t_max;
    for (i, s) in solids.iter().enumerate() {
        if !keep(i) {
            continue;
        }
        let (lo, ld) = s.local_ray(o, d);
        if let Some((t, normal, triangle)) = s.shape.intersect_surface(lo, ld, 0.0, limit) {
            limit = t;
            best = Some((t, i, lo + ld * t, normal, triangle));
        }
    }
    best.map(|(t, i, local, normal, triangle)| Hit {
        t,
        solid: i,
        local,
        normal: solids[i].rot * normal,
        material: solids[i].shape.material(triangle),
    })
}

/// Whether the half-line from `o` along the unit `d` meets a solid that `keep` accepts.
fn occluded(solids: &[Solid], keep: impl Fn(usize) -> bool, o: Vec3, d: Vec3) -> bool {
    solids.iter().enumerate().any(|(i, s)| {
        if !keep(i) || s.misses(o, d) {
            return false;
        }
        let (lo, ld) = s.local_ray(o, d);
        s.shape.intersect(lo, ld, 1e-5, f32::INFINITY).is_some()
    })
}

/// The light of a scene: a directional light and an ambient term, and the colour of the table
/// it falls on.
#[derive(Debug, Clone)]
pub(crate) struct Light {
    /// Unit direction towards the light.
    pub(crate) dir: Vec3,
    /// Ambient share.
    pub(crate) ambient: f32,
    /// The table's colour, [`TABLE_GREY`] unless randomised.
    pub(crate) table: [u8; 3],
}

/// Inclusive pixel rectangle [u0, u1] x [v0, v1], empty if u0 > u1.
#[derive(Debug, Clone, Copy)]
struct Rect {
    u0: i64,
    u1: i64,
    v0: i64,
    v1: i64,
}

impl Rect {
    fn contains(&self, u: i64, v: i64) -> bool {
        u >= self.u0 && u <= self.u1 && v >= self.v0 && v <= self.v1
    }
}

/// The pixel rectangle covering the projections of `points`; the whole image if one of them is
/// behind the camera.
fn projected_rect(camera: &Camera, points: &[Vec3]) -> Rect {
    let mut r = Rect {
        u0: i64::MAX,
        u1: i64::MIN,
        v0: i64::MAX,
        v1: i64::MIN,
    };
    for p in points {
        match camera.project([p.x as f64, p.y as f64, p.z as f64]) {
            Some([u, v]) => {
                r.u0 = r.u0.min(u.floor() as i64 - 1);
                r.u1 = r.u1.max(u.ceil() as i64 + 1);
                r.v0 = r.v0.min(v.floor() as i64 - 1);
                r.v1 = r.v1.max(v.ceil() as i64 + 1);
            }
            None => {
                return Rect {
                    u0: 0,
                    u1: camera.width as i64,
                    v0: 0,
                    v1: camera.height as i64,
                };
            }
        }
    }
    r
}

fn corners(lo: Vec3, hi: Vec3) -> [Vec3; 8] {
    std::array::from_fn(|i| {
        Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    })
}

fn shade(colour: [u8; 3], intensity: f32) -> [u8; 3] {
    colour.map(|c| (c as f32 * intensity).round().clamp(0.0, 255.0) as u8)
}

/// Renders `solids` on the table as seen by `out.camera` into `out`'s images, in place.
pub(crate) fn render(light: &Light, solids: &[Solid], out: &mut Observation) {
    let camera = &out.camera;
    let (w, h) = (camera.width as usize, camera.height as usize);
    out.width = camera.width;
    out.height = camera.height;
    out.rgb.resize(w * h * 3, 0);
    out.depth.resize(w * h, 0.0);
    out.mask.resize(w * h, 0);
    let f = |x: f64| x as f32;
    let o = Vec3::new(
        f(camera.position[0]),
        f(camera.position[1]),
        f(camera.position[2]),
    );
    let ax = |k: usize| {
        let a = camera.axis(k);
        Vec3::new(f(a[0]), f(a[1]), f(a[2]))
    };
    let (right, down, forward) = (ax(0), ax(1), ax(2));
    let step_u = right / f(camera.fx);
    let step_v = down / f(camera.fy);
    let origin_dir = forward - step_u * f(camera.cx - 0.5) - step_v * f(camera.cy - 0.5);

    // Per solid: the pixels its bounding box covers, and those of its box's shadow on y = 0
    // (the box corners pushed along the light onto the table).
    let rects: Vec<(Rect, Rect)> = solids
        .iter()
        .map(|s| {
            let box_corners = corners(s.aabb.0, s.aabb.1);
            let mut s_lo = Vec3::splat(f32::INFINITY);
            let mut s_hi = Vec3::splat(f32::NEG_INFINITY);
            for c in box_corners {
                let p = c - light.dir * (c.y.max(0.0) / light.dir.y.max(1e-3));
                s_lo = s_lo.min(p.min(c));
                s_hi = s_hi.max(p.max(c));
            }
            (
                projected_rect(camera, &box_corners),
                projected_rect(camera, &corners(s_lo.with_y(0.0), s_hi.with_y(0.0))),
            )
        })
        .collect();
    let union = |pick: fn(&(Rect, Rect)) -> Rect| {
        rects.iter().map(pick).fold(
            Rect {
                u0: i64::MAX,
                u1: i64::MIN,
                v0: i64::MAX,
                v1: i64::MIN,
            },
            |a, b| Rect {
                u0: a.u0.min(b.u0),
                u1: a.u1.max(b.u1),
                v0: a.v0.min(b.v0),
                v1: a.v1.max(b.v1),
            },
        )
    };
    let object_rect = union(|r| r.0);
    let shadow_rect = union(|r| r.1);

    let table_lit = light.ambient + (1.0 - light.ambient) * light.dir.y.max(0.0);
    let table_colour = shade(light.table, table_lit);
    let table_shadow = shade(light.table, light.ambient);
    for v in 0..h {
        let row_dir = origin_dir + step_v * v as f32;
        for u in 0..w {
            let d = row_dir + step_u * u as f32;
            let i = v * w + u;
            let t_table = if d.y < 0.0 { -o.y / d.y } else { f32::INFINITY };
            let (ui, vi) = (u as i64, v as i64);
            let hit = if object_rect.contains(ui, vi) {
                cast_some(solids, o, d, t_table, |k| rects[k].0.contains(ui, vi))
            } else {
                None
            };
            let (rgb, depth, id) = match hit {
                Some(Hit {
                    t,
                    solid: k,
                    local,
                    normal,
                    material,
                }) => {
                    let s = &solids[k];
                    let n = if normal.dot(d) > 0.0 { -normal } else { normal };
                    let lambert = n.dot(light.dir).max(0.0);
                    let lit = lambert > 0.0 && !occluded(solids, |j| j != k, o + d * t, light.dir);
                    let intensity = light.ambient
                        + if lit {
                            (1.0 - light.ambient) * lambert
                        } else {
                            0.0
                        };
                    let base = s
                        .pattern
                        .colour_at(material.unwrap_or(s.colour), local.to_array());
                    (shade(base, intensity), t, s.id)
                }
                None if t_table.is_finite() => {
                    let p = o + d * t_table;
                    if p.x.abs() <= TABLE_HALF[0] && p.z.abs() <= TABLE_HALF[1] {
                        let shadowed = shadow_rect.contains(ui, vi)
                            && occluded(solids, |k| rects[k].1.contains(ui, vi), p, light.dir);
                        let c = if shadowed { table_shadow } else { table_colour };
                        (c, t_table, 0)
                    } else {
                        ([BACKGROUND_GREY; 3], f32::INFINITY, 0)
                    }
                }
                None => ([BACKGROUND_GREY; 3], f32::INFINITY, 0),
            };
            out.rgb[3 * i..3 * i + 3].copy_from_slice(&rgb);
            out.depth[i] = depth;
            out.mask[i] = id;
        }
    }
}
