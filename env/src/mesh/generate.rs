//! OBJ texts of simple closed solids, written by the project itself (no downloads) for the
//! tests, the benchmarks and the worked example: a box, and the built-in mug as one mesh, solid
//! or as a cup with a wall. Solids of revolution are lathed from a profile that starts and ends
//! on the axis, so every shell is closed; the mug's handle bars are shells of their own that
//! overlap the body exactly as the built-in mug's parts do.

use std::f64::consts::TAU;
use std::fmt::Write;

/// The built-in mug's body: radius and height, metres (its base at y = 0).
const MUG_RADIUS: f64 = 0.041;
const MUG_HEIGHT: f64 = 0.095;
/// The built-in mug's handle bars: centre and half extents, metres.
const MUG_HANDLE: [([f64; 3], [f64; 3]); 3] = [
    ([0.054, 0.078, 0.0], [0.016, 0.005, 0.006]),
    ([0.054, 0.020, 0.0], [0.016, 0.005, 0.006]),
    ([0.070, 0.049, 0.0], [0.005, 0.034, 0.006]),
];

/// Vertices and outward triangles (0-based) of one or more closed shells.
#[derive(Default)]
struct Shells {
    vertices: Vec<[f64; 3]>,
    triangles: Vec<[usize; 3]>,
}

impl Shells {
    fn add_box(&mut self, centre: [f64; 3], half: [f64; 3]) {
        let base = self.vertices.len();
        for i in 0..8 {
            let sign = |bit: usize| if i & bit == 0 { -1.0 } else { 1.0 };
            self.vertices.push([
                centre[0] + sign(1) * half[0],
                centre[1] + sign(2) * half[1],
                centre[2] + sign(4) * half[2],
            ]);
        }
        // Corner i has x from bit 1, y from bit 2, z from bit 4; each face as two outward
        // triangles.
        const FACES: [[usize; 4]; 6] = [
            [0, 4, 6, 2], // -x
            [1, 3, 7, 5], // +x
            [0, 1, 5, 4], // -y
            [2, 6, 7, 3], // +y
            [0, 2, 3, 1], // -z
            [4, 5, 7, 6], // +z
        ];
        for [a, b, c, d] in FACES {
            self.triangles.push([base + a, base + b, base + c]);
            self.triangles.push([base + a, base + c, base + d]);
        }
    }

    /// The surface of revolution about y of `profile` ((radius, y) points, first and last on
    /// the axis, going outward along the bottom), with `segments` around.
    fn add_lathe(&mut self, profile: &[(f64, f64)], segments: usize) {
        let base = self.vertices.len();
        let mut ring_start = Vec::with_capacity(profile.len());
        for &(r, y) in profile {
            ring_start.push(self.vertices.len());
            if r == 0.0 {
                self.vertices.push([0.0, y, 0.0]);
            } else {
                for j in 0..segments {
                    let a = TAU * j as f64 / segments as f64;
                    self.vertices.push([r * a.cos(), y, r * a.sin()]);
                }
            }
        }
        let at = |k: usize, j: usize| {
            if profile[k].0 == 0.0 {
                ring_start[k]
            } else {
                ring_start[k] + j % segments
            }
        };
        for k in 0..profile.len() - 1 {
            for j in 0..segments {
                let (a, b, c, d) = (at(k, j), at(k + 1, j), at(k + 1, j + 1), at(k, j + 1));
                if b != c {
                    self.triangles.push([a, b, c]);
                }
                if a != d {
                    self.triangles.push([a, c, d]);
                }
            }
        }
        debug_assert!(base < self.vertices.len());
    }

    fn obj(&self, comment: &str) -> String {
        let mut text = format!("# {comment}\n# Written by afford's mesh generator.\n");
        for v in &self.vertices {
            let _ = writeln!(text, "v {} {} {}", v[0], v[1], v[2]);
        }
        for t in &self.triangles {
            let _ = writeln!(text, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
        }
        text
    }
}

/// An OBJ box of half extents `half` centred on the origin, metres.
pub fn box_obj(half: [f64; 3]) -> String {
    let mut shells = Shells::default();
    shells.add_box([0.0; 3], half);
    shells.obj("A box.")
}

/// The built-in mug as one OBJ mesh, metres, base at y = 0: the body lathed with `segments`
/// sides, solid, or a cup with walls and floor `wall` thick, and the three handle bars.
/// `4 segments + 36` triangles when solid.
pub fn mug_obj(segments: usize, wall: Option<f64>) -> String {
    let mut shells = Shells::default();
    let (r, h) = (MUG_RADIUS, MUG_HEIGHT);
    match wall {
        None => shells.add_lathe(&[(0.0, 0.0), (r, 0.0), (r, h), (0.0, h)], segments),
        Some(t) => shells.add_lathe(
            &[
                (0.0, 0.0),
                (r, 0.0),
                (r, h),
                (r - t, h),
                (r - t, t),
                (0.0, t),
            ],
            segments,
        ),
    }
    for (centre, half) in MUG_HANDLE {
        shells.add_box(centre, half);
    }
    shells.obj("The afford mug: a body and a handle of three bars.")
}
