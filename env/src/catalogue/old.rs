//! TEMPORARY: the catalogue as it was built in code, to compare with the TOML file bit for bit.
#![allow(clippy::all, missing_docs, dead_code)]

use super::shapes::{Geometry, Part, Pattern};
use super::{ObjectSet, ObjectSpec, Rest, bounding_size};

fn part(geometry: Geometry, offset: [f64; 3], colour: [u8; 3]) -> Part {
    Part {
        geometry,
        offset,
        rotation: [0.0; 3],
        colour,
        pattern: Pattern::Plain,
    }
}
trait Builder {
    fn rotated(self, r: [f64; 3]) -> Self;
    fn patterned(self, p: Pattern) -> Self;
}
impl Builder for Part {
    fn rotated(mut self, r: [f64; 3]) -> Self {
        self.rotation = r;
        self
    }
    fn patterned(mut self, p: Pattern) -> Self {
        self.pattern = p;
        self
    }
}
fn upright() -> Rest {
    Rest {
        name: "upright".into(),
        rotation: [0.0; 3],
        weight: 1.0,
    }
}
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
    material: &str,
    mass: f64,
    friction: f64,
    restitution: f64,
    parts: Vec<Part>,
    rests: Vec<Rest>,
) -> ObjectSpec {
    ObjectSpec {
        name: name.to_string(),
        set,
        material: material.to_string(),
        size: bounding_size(&parts),
        mass,
        friction,
        restitution,
        parts,
        rests,
    }
}

pub(super) fn build_catalogue() -> Vec<ObjectSpec> {
    use ObjectSet::{Test, Train};
    let lying_x = |weight| Rest {
        name: "lying".into(),
        rotation: [0.0, 0.0, QUARTER],
        weight,
    };
    let on_side = |weight| Rest {
        name: "on_side".into(),
        rotation: [QUARTER, 0.0, 0.0],
        weight,
    };
    let upside_down = |weight| Rest {
        name: "upside_down".into(),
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
            vec![part(Geometry::Sphere { radius: 0.05 }, [0.0; 3], blue)],
            vec![upright()],
        ),
        // A 10 x 5 x 6.5 cm cardboard box: graspable across, not along its diagonal.
        object(
            "pink_box",
            Train,
            "printed cardboard",
            0.15,
            0.55,
            0.1,
            vec![part(cuboid(0.05, 0.025, 0.0325), [0.0; 3], pink)],
            vec![
                Rest {
                    name: "flat".into(),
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
                part(cylinder(0.07, 0.032), [0.0, 0.07, 0.0], [40, 180, 90]),
                part(frustum(0.02, 0.032, 0.013), [0.0, 0.16, 0.0], [40, 180, 90]),
                part(cylinder(0.015, 0.013), [0.0, 0.195, 0.0], [40, 180, 90]),
                part(cylinder(0.008, 0.015), [0.0, 0.218, 0.0], [230, 60, 20]),
            ],
            vec![
                Rest {
                    weight: 0.5,
                    ..upright()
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
                part(cylinder(0.0475, 0.041), [0.0, 0.0475, 0.0], [200, 30, 40]),
                part(
                    cuboid(0.016, 0.005, 0.006),
                    [0.054, 0.078, 0.0],
                    [200, 30, 40],
                ),
                part(
                    cuboid(0.016, 0.005, 0.006),
                    [0.054, 0.020, 0.0],
                    [200, 30, 40],
                ),
                part(
                    cuboid(0.005, 0.034, 0.006),
                    [0.070, 0.049, 0.0],
                    [200, 30, 40],
                ),
            ],
            vec![upright()],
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
                part(
                    Geometry::Hull {
                        points: iron_outline(0.0, 0.012, 1.0),
                    },
                    [0.0; 3],
                    [40, 150, 170],
                ),
                part(
                    Geometry::Hull {
                        points: iron_outline(0.012, 0.06, 0.8),
                    },
                    [0.0; 3],
                    iron,
                ),
                part(cuboid(0.065, 0.0125, 0.014), [0.0, 0.115, 0.0], iron),
                part(cuboid(0.012, 0.025, 0.012), [-0.055, 0.085, 0.0], iron),
                part(cuboid(0.012, 0.025, 0.012), [0.055, 0.085, 0.0], iron),
            ],
            vec![upright()],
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
                part(
                    Geometry::CutSphere {
                        radius: 0.045,
                        cut: 0.035,
                    },
                    [0.0, 0.035, 0.0],
                    yellow,
                ),
                part(
                    Geometry::Sphere { radius: 0.026 },
                    [0.025, 0.098, 0.0],
                    yellow,
                ),
                part(
                    cuboid(0.014, 0.005, 0.012),
                    [0.058, 0.093, 0.0],
                    [250, 120, 10],
                ),
            ],
            vec![upright()],
        ),
        // A tennis ball, 6.6 cm.
        object(
            "ball",
            Test,
            "felt",
            0.058,
            0.8,
            0.5,
            vec![part(
                Geometry::Sphere { radius: 0.033 },
                [0.0; 3],
                [240, 120, 20],
            )],
            vec![upright()],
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
                part(cuboid(0.08, 0.015, 0.03), [0.0; 3], [70, 60, 200]).patterned(
                    Pattern::Stripes {
                        axis: 0,
                        period: 0.025,
                        colour: [120, 200, 250],
                    },
                ),
            ],
            vec![
                Rest {
                    name: "flat".into(),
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
            vec![part(frustum(0.05, 0.028, 0.04), [0.0; 3], [20, 180, 220])],
            vec![
                Rest {
                    weight: 0.7,
                    ..upright()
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
                part(cuboid(0.0275, 0.065, 0.0275), [0.0; 3], [30, 160, 60]).patterned(
                    Pattern::Stripes {
                        axis: 1,
                        period: 0.02,
                        colour: [240, 220, 30],
                    },
                ),
            ],
            vec![upright()],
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
                part(cuboid(0.0375, 0.05, 0.0225), [0.0; 3], [210, 40, 40]).patterned(
                    Pattern::Checks {
                        period: 0.015,
                        colour: [250, 170, 30],
                    },
                ),
            ],
            vec![upright()],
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
                part(cylinder(0.07, 0.022), [0.07, 0.0, 0.0], [200, 110, 30])
                    .rotated([0.0, 0.0, QUARTER]),
                part(
                    frustum(0.03, 0.012, 0.022),
                    [-0.03, 0.0, 0.0],
                    [200, 110, 30],
                )
                .rotated([0.0, 0.0, -QUARTER]),
                part(cylinder(0.05, 0.012), [-0.11, 0.0, 0.0], [200, 110, 30])
                    .rotated([0.0, 0.0, QUARTER]),
                part(cylinder(0.005, 0.018), [-0.165, 0.0, 0.0], [40, 40, 160])
                    .rotated([0.0, 0.0, QUARTER]),
            ],
            vec![Rest {
                name: "lying".into(),
                ..upright()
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
                part(
                    frustum(0.035, 0.03, 0.016),
                    [0.0, 0.035, 0.0],
                    [150, 40, 180],
                ),
                part(cylinder(0.008, 0.016), [0.0, 0.078, 0.0], [200, 170, 30]),
            ],
            vec![upright()],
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
                part(cylinder(0.06, 0.06), [0.0, 0.06, 0.0], [220, 50, 30]).patterned(
                    Pattern::Stripes {
                        axis: 1,
                        period: 0.03,
                        colour: [250, 210, 0],
                    },
                ),
            ],
            vec![upright()],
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
                part(cuboid(0.09, 0.004, 0.07), [0.0, 0.004, 0.0], [180, 120, 40]),
                part(
                    cuboid(0.09, 0.041, 0.004),
                    [0.0, 0.049, 0.066],
                    [180, 120, 40],
                ),
                part(
                    cuboid(0.09, 0.041, 0.004),
                    [0.0, 0.049, -0.066],
                    [180, 120, 40],
                ),
                part(
                    cuboid(0.004, 0.041, 0.062),
                    [0.086, 0.049, 0.0],
                    [160, 100, 30],
                ),
                part(
                    cuboid(0.004, 0.041, 0.062),
                    [-0.086, 0.049, 0.0],
                    [160, 100, 30],
                ),
            ],
            vec![upright()],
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
