//! The grasp trial: descend by a shape cast, close the motorised fingers, lift, hold, judge.
//!
//! The hand is turned by the action's yaw about the vertical before it descends: the palm, the
//! fingers (and with them their joints' axes, which live in the palm's frame) and the shape
//! cast of the descent all take the turn; closing, lifting and judging then measure along the
//! turned closing direction. Yaw 0 is the identity turn, whose arithmetic is exact, so the
//! unturned hand gives the same bits as before the yaw existed.
//!
//! The controller only moves the palm (a kinematic body) and drives the fingers' motors; the
//! object is a free dynamic body from start to end, so whether it comes up with the hand is
//! decided by rapier's contacts, friction, joint motors and gravity. The controller stops as
//! soon as the outcome can no longer change: fingers closed on nothing, or the object fallen
//! further behind the palm than the success criterion allows.

use rapier3d::parry::query::{self, ShapeCastOptions};
use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};

use crate::config::{HandConfig, ValidEnvConfig};
use crate::math::{Pose, Rotation, Vec3};
use crate::world::{PreparedObject, build_world};

/// Why a trial ended as it did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Reason {
    /// The object rose at least `success_rise` and is still between the fingers.
    Success,
    /// The fingers closed on nothing.
    Missed,
    /// The object was held, then lost during the lift or the hold.
    Slipped,
    /// The hand could not descend or close as planned (a finger landed on the object).
    Blocked,
    /// The physics went bad (non-finite state, a body left the workspace) or the action had no
    /// target point.
    Invalid,
}

/// Half height of the palm, metres.
const PALM_HALF_HEIGHT: f32 = 0.01;
/// Gap between the inner faces below which the fingers hold nothing, metres.
const CLOSED_GAP: f32 = 0.002;
/// Finger speed below which a closing finger counts as stalled on something, m/s.
const STALL_SPEED: f32 = 0.01;
/// Longest closing phase, seconds.
const MAX_CLOSE_TIME: f32 = 1.0;
/// Bounds of the workspace: a body beyond them makes the trial invalid.
const WORKSPACE_HALF: f32 = 1.5;

/// The hand's rigid parts, in the palm's frame.
#[derive(Debug, Clone, Copy)]
pub(crate) struct HandGeometry {
    pub(crate) palm_half: Vec3,
    pub(crate) finger_half: Vec3,
    /// Centre of the right finger (+x) when open; the left one mirrors it.
    pub(crate) finger_offset: Vec3,
}

impl HandGeometry {
    pub(crate) fn new(hand: &HandConfig) -> Self {
        let thickness = hand.finger_thickness as f32;
        let opening = hand.opening as f32;
        let length = hand.finger_length as f32;
        let width = hand.finger_width as f32;
        Self {
            palm_half: Vec3::new(
                0.5 * opening + thickness,
                PALM_HALF_HEIGHT,
                0.5 * width.max(0.04),
            ),
            finger_half: Vec3::new(0.5 * thickness, 0.5 * length, 0.5 * width),
            finger_offset: Vec3::new(
                0.5 * opening + 0.5 * thickness,
                -PALM_HALF_HEIGHT - 0.5 * length,
                0.0,
            ),
        }
    }

    /// Palm centre for fingertips at height `tip` under the aim point (x, z).
    pub(crate) fn palm_at(&self, aim: [f32; 2], tip: f32) -> Vec3 {
        Vec3::new(
            aim[0],
            tip + 2.0 * self.finger_half.y + PALM_HALF_HEIGHT,
            aim[1],
        )
    }

    /// Offset of a finger's centre from the palm's in the palm's frame: `side` 1 for the right
    /// (+x) finger, -1 for the left.
    fn finger_offset_on(&self, side: f32) -> Vec3 {
        Vec3::new(side * self.finger_offset.x, self.finger_offset.y, 0.0)
    }

    /// The open hand's parts (palm, right finger, left finger) as poses and half extents, the
    /// palm at `palm` turned by `turn`.
    pub(crate) fn open_parts(&self, palm: Vec3, turn: Rotation) -> [(Pose, Vec3); 3] {
        let part = |offset: Vec3, half| (Pose::from_parts(palm + turn * offset, turn), half);
        [
            part(Vec3::ZERO, self.palm_half),
            part(self.finger_offset_on(1.0), self.finger_half),
            part(self.finger_offset_on(-1.0), self.finger_half),
        ]
    }
}

/// What a trial did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TrialOutcome {
    pub(crate) reason: Reason,
    /// Rise of the object's centre of mass, metres.
    pub(crate) lift: f64,
    /// Simulated physics steps.
    pub(crate) steps: u64,
}

/// The bodies of a trial, for drawing frames.
pub(crate) struct TrialView<'a> {
    pub(crate) world: &'a PhysicsWorld,
    pub(crate) object: RigidBodyHandle,
    pub(crate) palm: RigidBodyHandle,
    pub(crate) fingers: [RigidBodyHandle; 2],
    pub(crate) hand: &'a HandGeometry,
    pub(crate) time: f64,
}

/// The fingertip height the hand reaches when descending above `aim`: the tip clearance above
/// the table, or higher where a shape cast of the palm or a finger (the hand turned by `turn`)
/// meets the object. Also whether a finger (rather than the palm or the table) stopped the
/// descent.
fn descend(
    config: &ValidEnvConfig,
    hand: &HandGeometry,
    object: &PreparedObject,
    pose: &Pose,
    aim: [f32; 2],
    turn: Rotation,
) -> (f32, bool) {
    let clearance = config.hand.tip_clearance as f32;
    let part_poses: Vec<Pose> = object.part_poses(pose).collect();
    let top = object
        .shapes
        .iter()
        .zip(&part_poses)
        .map(|(s, p)| s.compute_aabb(p).maxs.y)
        .fold(0.0f32, f32::max);
    let start = top.max(clearance) + 0.01;
    let travel = start - clearance;
    let mut drop = travel;
    let mut finger_first = false;
    let options = ShapeCastOptions {
        max_time_of_impact: travel,
        target_distance: 0.0005,
        stop_at_penetration: true,
        compute_impact_geometry_on_penetration: false,
    };
    let parts = hand.open_parts(hand.palm_at(aim, start), turn);
    for (k, (hand_pose, half)) in parts.iter().enumerate() {
        let cuboid = Cuboid::new(*half);
        for (shape, part_pose) in object.shapes.iter().zip(&part_poses) {
            if let Ok(Some(hit)) = query::cast_shapes(
                hand_pose,
                Vec3::new(0.0, -1.0, 0.0),
                &cuboid,
                part_pose,
                Vec3::ZERO,
                shape.as_ref(),
                options,
            ) && hit.time_of_impact < drop
            {
                drop = hit.time_of_impact;
                finger_first = k > 0;
            }
        }
    }
    (start - drop, finger_first)
}

/// Runs one grasp trial with the hand centred above `aim` (x, z on the table plane) and turned
/// by `yaw` radians about the vertical, from the object resting at `pose`. `observe` is called
/// after every physics step.
pub(crate) fn run_trial(
    config: &ValidEnvConfig,
    object: &PreparedObject,
    pose: &Pose,
    aim: [f32; 2],
    yaw: f32,
    mut observe: Option<&mut dyn FnMut(&TrialView)>,
) -> TrialOutcome {
    let hand = HandGeometry::new(&config.hand);
    let turn = Rotation::from_rotation_y(yaw);
    // The fingers close along this world direction; gaps and speeds are measured along it.
    let closing = turn * Vec3::X;
    let (tip, finger_first) = descend(config, &hand, object, pose, aim, turn);
    let (mut world, handles) = build_world(config, object, pose);
    let palm_start = hand.palm_at(aim, tip);
    let palm = world
        .insert(
            RigidBodyBuilder::kinematic_position_based().pose(Pose::from_parts(palm_start, turn)),
            ColliderBuilder::cuboid(hand.palm_half.x, hand.palm_half.y, hand.palm_half.z)
                .friction(config.hand.friction as f32)
                .friction_combine_rule(CoefficientCombineRule::Min),
        )
        .0;
    let finger_volume = 8.0 * hand.finger_half.x * hand.finger_half.y * hand.finger_half.z;
    let travel = (0.5 * config.hand.opening as f32 - 0.5 * CLOSED_GAP).max(0.0);
    let mut fingers = [palm; 2];
    for (k, side) in [1.0f32, -1.0].into_iter().enumerate() {
        let offset = hand.finger_offset_on(side);
        let body = world
            .insert(
                RigidBodyBuilder::dynamic()
                    .pose(Pose::from_parts(palm_start + turn * offset, turn)),
                ColliderBuilder::cuboid(hand.finger_half.x, hand.finger_half.y, hand.finger_half.z)
                    .density(config.hand.finger_mass as f32 / finger_volume)
                    .friction(config.hand.friction as f32)
                    .friction_combine_rule(CoefficientCombineRule::Min)
                    .restitution(0.0)
                    .restitution_combine_rule(CoefficientCombineRule::Min),
            )
            .0;
        let joint = PrismaticJointBuilder::new(Vec3::new(-side, 0.0, 0.0))
            .local_anchor1(offset)
            .local_anchor2(Vec3::ZERO)
            .limits([0.0, travel])
            .motor_model(MotorModel::ForceBased)
            .motor_velocity(config.hand.closing_speed as f32, 1.0e4)
            .motor_max_force(config.hand.closing_force as f32)
            .contacts_enabled(false);
        world.insert_impulse_joint(palm, body, joint);
        fingers[k] = body;
    }
    let object_body = handles.object;
    let com_start = world.bodies[object_body].center_of_mass().y;
    let dt = config.dt as f32;
    let mut steps = 0u64;
    let mut step = |world: &mut PhysicsWorld, steps: &mut u64| -> bool {
        world.step();
        *steps += 1;
        if let Some(f) = observe.as_mut() {
            f(&TrialView {
                world,
                object: object_body,
                palm,
                fingers,
                hand: &hand,
                time: *steps as f64 * config.dt,
            });
        }
        world.quarantine().is_empty()
            && [object_body, fingers[0], fingers[1]].iter().all(|h| {
                let t = world.bodies[*h].translation();
                t.is_finite()
                    && t.x.abs() < WORKSPACE_HALF
                    && t.z.abs() < WORKSPACE_HALF
                    && t.y > -0.5
                    && t.y < 2.0
            })
    };
    let gap = |world: &PhysicsWorld| {
        let a = world.bodies[fingers[0]].translation();
        let b = world.bodies[fingers[1]].translation();
        (a - b).dot(closing) - 2.0 * hand.finger_half.x
    };
    let rise = |world: &PhysicsWorld| world.bodies[object_body].center_of_mass().y - com_start;
    let outcome = |reason, world: &PhysicsWorld, steps| TrialOutcome {
        reason,
        lift: if reason == Reason::Invalid {
            0.0
        } else {
            rise(world) as f64
        },
        steps,
    };
    // A finger that landed on the object means the hand could not descend as planned: any
    // failure that follows is put down to that.
    let failed = |reason| {
        if finger_first {
            Reason::Blocked
        } else {
            reason
        }
    };

    // Close until both fingers stall on something or meet.
    let max_close = (MAX_CLOSE_TIME / dt).ceil() as u64;
    for i in 0..max_close {
        if !step(&mut world, &mut steps) {
            return outcome(Reason::Invalid, &world, steps);
        }
        if gap(&world) <= CLOSED_GAP * 1.5 {
            return outcome(failed(Reason::Missed), &world, steps);
        }
        let stalled = fingers.iter().all(|f| {
            let v = (world.bodies[*f].linvel() - world.bodies[palm].linvel()).dot(closing);
            v.abs() < STALL_SPEED
        });
        if i >= 2 && stalled {
            break;
        }
    }

    // Lift at constant speed, then hold still.
    let lift_height = config.lift_height as f32;
    let lift_steps = (config.lift_height / (config.lift_speed * config.dt)).ceil() as u64;
    let hold_steps = (config.hold_time / config.dt).ceil() as u64;
    let allowed_lag = (config.lift_height - config.success_rise) as f32;
    for i in 1..=lift_steps + hold_steps {
        let palm_rise = (i as f32 * config.lift_speed as f32 * dt).min(lift_height);
        world.bodies[palm]
            .set_next_kinematic_translation(palm_start + Vec3::new(0.0, palm_rise, 0.0));
        if !step(&mut world, &mut steps) {
            return outcome(Reason::Invalid, &world, steps);
        }
        if gap(&world) <= CLOSED_GAP * 1.5 {
            return outcome(failed(Reason::Slipped), &world, steps);
        }
        if palm_rise - rise(&world) > allowed_lag + 1e-4 {
            return outcome(failed(Reason::Slipped), &world, steps);
        }
    }
    let held = between_fingers(&world, &hand, object_body, fingers, closing);
    let reason = if rise(&world) >= config.success_rise as f32 && held {
        Reason::Success
    } else {
        failed(Reason::Slipped)
    };
    outcome(reason, &world, steps)
}

/// Whether some part of the object lies in the space between the fingers' inner faces.
fn between_fingers(
    world: &PhysicsWorld,
    hand: &HandGeometry,
    object: RigidBodyHandle,
    fingers: [RigidBodyHandle; 2],
    closing: Vec3,
) -> bool {
    let a = world.bodies[fingers[0]].position();
    let b = world.bodies[fingers[1]].position();
    let centre = (a.translation + b.translation) * 0.5;
    let half_gap =
        0.5 * ((a.translation - b.translation).dot(closing).abs() - 2.0 * hand.finger_half.x);
    if half_gap <= 0.0 {
        return false;
    }
    // Slightly wider than the gap, so that surfaces touching the pads count.
    let region = Cuboid::new(Vec3::new(
        half_gap + 0.002,
        hand.finger_half.y,
        hand.finger_half.z + 0.002,
    ));
    let region_pose = Pose::from_parts(centre, a.rotation);
    world.bodies[object].colliders().iter().any(|c| {
        let collider = &world.colliders[*c];
        query::intersection_test(&region_pose, &region, collider.position(), collider.shape())
            .is_ok_and(|i| i.intersecting)
    })
}
