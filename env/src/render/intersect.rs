//! Ray intersections of the closed-form shapes, in the shape's frame: each gives the first hit
//! with `t_min < t < t_max` of the ray `o + t d` (d need not be unit) as (t, outward normal).

use crate::math::Vec3;

/// A sphere of `radius` about the origin.
#[inline]
pub(super) fn sphere(o: Vec3, d: Vec3, radius: f32, t_min: f32, t_max: f32) -> Option<(f32, Vec3)> {
    let a = d.dot(d);
    let b = o.dot(d);
    let c = o.dot(o) - radius * radius;
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    let s = disc.sqrt();
    let mut t = (-b - s) / a;
    if t <= t_min {
        t = (-b + s) / a;
    }
    (t > t_min && t < t_max).then(|| (t, (o + d * t) / radius))
}

/// A box of half extents `half` about the origin.
#[inline]
pub(super) fn cuboid(o: Vec3, d: Vec3, half: Vec3, t_min: f32, t_max: f32) -> Option<(f32, Vec3)> {
    let mut t0 = f32::NEG_INFINITY;
    let mut t1 = f32::INFINITY;
    let mut n0 = Vec3::ZERO;
    let mut n1 = Vec3::ZERO;
    for k in 0..3 {
        let (ok, dk, hk) = (o[k], d[k], half[k]);
        if dk.abs() < 1e-12 {
            if ok.abs() > hk {
                return None;
            }
            continue;
        }
        let inv = 1.0 / dk;
        let (mut ta, mut tb) = ((-hk - ok) * inv, (hk - ok) * inv);
        let mut sign = -1.0;
        if ta > tb {
            std::mem::swap(&mut ta, &mut tb);
            sign = 1.0;
        }
        if ta > t0 {
            t0 = ta;
            n0 = Vec3::ZERO;
            n0[k] = sign;
        }
        if tb < t1 {
            t1 = tb;
            n1 = Vec3::ZERO;
            n1[k] = -sign;
        }
    }
    finish(t0, n0, t1, n1, t_min, t_max)
}

/// A cylinder along y of `half_height` and `radius`.
#[inline]
pub(super) fn cylinder(
    o: Vec3,
    d: Vec3,
    half_height: f32,
    radius: f32,
    t_min: f32,
    t_max: f32,
) -> Option<(f32, Vec3)> {
    let mut t0 = f32::NEG_INFINITY;
    let mut t1 = f32::INFINITY;
    let mut n0 = Vec3::ZERO;
    let mut n1 = Vec3::ZERO;
    // Slab of the caps.
    if d.y.abs() < 1e-12 {
        if o.y.abs() > half_height {
            return None;
        }
    } else {
        let inv = 1.0 / d.y;
        let (mut ta, mut tb) = ((-half_height - o.y) * inv, (half_height - o.y) * inv);
        let mut sign = -1.0;
        if ta > tb {
            std::mem::swap(&mut ta, &mut tb);
            sign = 1.0;
        }
        t0 = ta;
        n0 = Vec3::new(0.0, sign, 0.0);
        t1 = tb;
        n1 = Vec3::new(0.0, -sign, 0.0);
    }
    // Infinite side.
    let a = d.x * d.x + d.z * d.z;
    let b = o.x * d.x + o.z * d.z;
    let c = o.x * o.x + o.z * o.z - radius * radius;
    if a < 1e-12 {
        if c > 0.0 {
            return None;
        }
    } else {
        let disc = b * b - a * c;
        if disc < 0.0 {
            return None;
        }
        let s = disc.sqrt();
        let (ta, tb) = ((-b - s) / a, (-b + s) / a);
        if ta > t0 {
            t0 = ta;
            let p = o + d * ta;
            n0 = Vec3::new(p.x, 0.0, p.z) / radius;
        }
        if tb < t1 {
            t1 = tb;
            let p = o + d * tb;
            n1 = Vec3::new(p.x, 0.0, p.z) / radius;
        }
    }
    finish(t0, n0, t1, n1, t_min, t_max)
}

/// A truncated cone along y: radius `a + b y` for |y| <= half_height.
#[inline]
pub(super) fn cone(
    o: Vec3,
    d: Vec3,
    (half_height, a, b): (f32, f32, f32),
    t_min: f32,
    t_max: f32,
) -> Option<(f32, Vec3)> {
    let h = half_height;
    let mut best: Option<(f32, Vec3)> = None;
    let mut consider = |t: f32, n: Vec3| {
        if t > t_min && t < t_max && best.is_none_or(|(bt, _)| t < bt) {
            best = Some((t, n));
        }
    };
    // Side: x² + z² = (a + b y)² with a + b y >= 0.
    let ry = a + b * o.y;
    let qa = d.x * d.x + d.z * d.z - b * b * d.y * d.y;
    let qb = o.x * d.x + o.z * d.z - b * d.y * ry;
    let qc = o.x * o.x + o.z * o.z - ry * ry;
    let disc = qb * qb - qa * qc;
    if disc >= 0.0 && qa.abs() > 1e-12 {
        let s = disc.sqrt();
        for t in [(-qb - s) / qa, (-qb + s) / qa] {
            let p = o + d * t;
            let r = a + b * p.y;
            if p.y.abs() <= h && r >= 0.0 {
                consider(t, Vec3::new(p.x, -r * b, p.z).normalize_or_zero());
            }
        }
    }
    // Caps.
    if d.y.abs() > 1e-12 {
        for (y, ny) in [(-h, -1.0), (h, 1.0)] {
            let t = (y - o.y) / d.y;
            let p = o + d * t;
            let r = a + b * y;
            if p.x * p.x + p.z * p.z <= r * r {
                consider(t, Vec3::new(0.0, ny, 0.0));
            }
        }
    }
    best
}

/// A sphere of `radius` about the origin cut by the plane y = -cut.
#[inline]
pub(super) fn cut_sphere(
    o: Vec3,
    d: Vec3,
    radius: f32,
    cut: f32,
    t_min: f32,
    t_max: f32,
) -> Option<(f32, Vec3)> {
    let mut best: Option<(f32, Vec3)> = None;
    let mut consider = |t: f32, n: Vec3| {
        if t > t_min && t < t_max && best.is_none_or(|(bt, _)| t < bt) {
            best = Some((t, n));
        }
    };
    let qa = d.dot(d);
    let qb = o.dot(d);
    let qc = o.dot(o) - radius * radius;
    let disc = qb * qb - qa * qc;
    if disc < 0.0 {
        return None;
    }
    let s = disc.sqrt();
    for t in [(-qb - s) / qa, (-qb + s) / qa] {
        let p = o + d * t;
        if p.y >= -cut {
            consider(t, p / radius);
        }
    }
    if d.y.abs() > 1e-12 {
        let t = (-cut - o.y) / d.y;
        let p = o + d * t;
        if p.x * p.x + p.z * p.z <= radius * radius - cut * cut {
            consider(t, Vec3::new(0.0, -1.0, 0.0));
        }
    }
    best
}

/// A convex polyhedron as its face planes `n · x <= h`.
#[inline]
pub(super) fn convex(
    o: Vec3,
    d: Vec3,
    planes: &[(Vec3, f32)],
    t_min: f32,
    t_max: f32,
) -> Option<(f32, Vec3)> {
    let mut t0 = f32::NEG_INFINITY;
    let mut t1 = f32::INFINITY;
    let mut n0 = Vec3::ZERO;
    let mut n1 = Vec3::ZERO;
    for &(n, h) in planes.iter() {
        let denom = n.dot(d);
        let dist = h - n.dot(o);
        if denom.abs() < 1e-12 {
            if dist < 0.0 {
                return None;
            }
            continue;
        }
        let t = dist / denom;
        if denom < 0.0 {
            if t > t0 {
                t0 = t;
                n0 = n;
            }
        } else if t < t1 {
            t1 = t;
            n1 = n;
        }
        if t0 > t1 {
            return None;
        }
    }
    finish(t0, n0, t1, n1, t_min, t_max)
}

/// The hit of the interval [t0, t1] (outward normals n0 at entry, n1 at exit) after `t_min`.
#[inline]
fn finish(t0: f32, n0: Vec3, t1: f32, n1: Vec3, t_min: f32, t_max: f32) -> Option<(f32, Vec3)> {
    if t0 > t1 {
        return None;
    }
    if t0 > t_min {
        (t0 < t_max).then_some((t0, n0))
    } else if t1 > t_min {
        (t1 < t_max).then_some((t1, n1))
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FAR: f32 = f32::INFINITY;

    fn close(hit: Option<(f32, Vec3)>, t: f32, normal: Vec3) {
        let (got_t, got_n) = hit.expect("the ray hits");
        assert!((got_t - t).abs() < 1e-5, "t {got_t}, expected {t}");
        assert!(
            (got_n - normal).length() < 1e-5,
            "normal {got_n:?}, expected {normal:?}"
        );
    }

    #[test]
    fn a_sphere_is_hit_where_the_ray_meets_x_squared_plus_z_squared_equal_r_squared() {
        // Along +z at height 0.3 from z = -5: the surface at z = -sqrt(r² - 0.3²).
        let r = 0.5_f32;
        let z = -(r * r - 0.09).sqrt();
        let hit = sphere(Vec3::new(0.0, 0.3, -5.0), Vec3::Z, r, 0.0, FAR);
        close(hit, 5.0 + z, Vec3::new(0.0, 0.3, z) / r);
        assert!(sphere(Vec3::new(0.0, 0.6, -5.0), Vec3::Z, r, 0.0, FAR).is_none());
        // From inside, the exit.
        close(sphere(Vec3::ZERO, Vec3::X, r, 0.0, FAR), r, Vec3::X);
    }

    #[test]
    fn a_box_is_hit_on_the_face_the_ray_enters() {
        let half = Vec3::new(0.1, 0.2, 0.3);
        let hit = cuboid(Vec3::new(-2.0, 0.05, 0.1), Vec3::X, half, 0.0, FAR);
        close(hit, 2.0 - 0.1, -Vec3::X);
        let down = cuboid(Vec3::new(0.05, 1.0, -0.2), -Vec3::Y, half, 0.0, FAR);
        close(down, 1.0 - 0.2, Vec3::Y);
        assert!(cuboid(Vec3::new(-2.0, 0.25, 0.0), Vec3::X, half, 0.0, FAR).is_none());
        assert!(cuboid(Vec3::new(-2.0, 0.0, 0.0), Vec3::X, half, 0.0, 1.0).is_none());
    }

    #[test]
    fn a_cylinder_is_hit_on_its_cap_and_on_its_side() {
        let (h, r) = (0.2_f32, 0.1_f32);
        let top = cylinder(Vec3::new(0.05, 1.0, 0.0), -Vec3::Y, h, r, 0.0, FAR);
        close(top, 1.0 - h, Vec3::Y);
        // Along +x at z = 0.06: the side at x = -sqrt(r² - z²).
        let x = -(r * r - 0.0036_f32).sqrt();
        let side = cylinder(Vec3::new(-3.0, 0.1, 0.06), Vec3::X, h, r, 0.0, FAR);
        close(side, 3.0 + x, Vec3::new(x, 0.0, 0.06) / r);
        assert!(cylinder(Vec3::new(-3.0, 0.3, 0.0), Vec3::X, h, r, 0.0, FAR).is_none());
    }

    #[test]
    fn a_frustum_is_hit_on_its_side_at_the_radius_of_that_height_and_on_its_caps() {
        // Radius 0.1 at the bottom (y = -0.2) and 0.05 at the top (y = 0.2).
        let (h, a, b) = (0.2_f32, 0.075_f32, -0.125_f32);
        let y = 0.1_f32;
        let radius = a + b * y;
        let side = cone(Vec3::new(-3.0, y, 0.0), Vec3::X, (h, a, b), 0.0, FAR);
        let normal = Vec3::new(-1.0, -radius * b / radius, 0.0).normalize();
        close(side, 3.0 - radius, normal);
        let top = cone(Vec3::new(0.0, 1.0, 0.04), -Vec3::Y, (h, a, b), 0.0, FAR);
        close(top, 1.0 - h, Vec3::Y);
        let bottom = cone(Vec3::new(0.0, -1.0, 0.09), Vec3::Y, (h, a, b), 0.0, FAR);
        close(bottom, 1.0 - h, -Vec3::Y);
        assert!(cone(Vec3::new(0.0, 1.0, 0.12), -Vec3::Y, (h, a, b), 0.0, FAR).is_none());
    }

    #[test]
    fn a_cut_sphere_is_hit_on_its_flat_face_below_and_on_its_dome_above() {
        let (r, cut) = (0.1_f32, 0.04_f32);
        let flat = cut_sphere(Vec3::new(0.02, -1.0, 0.0), Vec3::Y, r, cut, 0.0, FAR);
        close(flat, 1.0 - cut, -Vec3::Y);
        let dome = cut_sphere(Vec3::new(0.0, 1.0, 0.0), -Vec3::Y, r, cut, 0.0, FAR);
        close(dome, 1.0 - r, Vec3::Y);
        // Outside the flat face's disc, a ray from below meets the dome above the cut, at
        // y = -sqrt(r² - x²).
        let x = (r * r - cut * cut).sqrt() + 0.005;
        let y = -(r * r - x * x).sqrt();
        let side = cut_sphere(Vec3::new(x, -1.0, 0.0), Vec3::Y, r, cut, 0.0, FAR);
        close(side, 1.0 + y, Vec3::new(x, y, 0.0) / r);
    }

    #[test]
    fn a_convex_hull_of_a_box_s_planes_is_hit_as_the_box() {
        let half = Vec3::new(0.1, 0.2, 0.3);
        let planes: Vec<(Vec3, f32)> = [Vec3::X, Vec3::Y, Vec3::Z]
            .iter()
            .zip([half.x, half.y, half.z])
            .flat_map(|(&n, h)| [(n, h), (-n, h)])
            .collect();
        let o = Vec3::new(-2.0, 0.05, 0.1);
        close(convex(o, Vec3::X, &planes, 0.0, FAR), 2.0 - 0.1, -Vec3::X);
        let slanted = (Vec3::new(0.05, 0.15, -0.25) - o).normalize();
        let (t, n) = convex(o, slanted, &planes, 0.0, FAR).expect("aimed at an inner point");
        close(cuboid(o, slanted, half, 0.0, FAR), t, n);
        assert!(convex(Vec3::new(-2.0, 0.25, 0.0), Vec3::X, &planes, 0.0, FAR).is_none());
    }
}
