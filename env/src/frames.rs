//! The frames of a trial with the hand drawn: every `every`-th physics step of a grasp, the
//! object and the hand's palm and fingers (as grey boxes) rendered by the camera of the scene.

use rapier3d::prelude::SharedShape;

use crate::camera::Camera;
use crate::catalogue::Pattern;
use crate::grasp::TrialView;
use crate::observation::{Frame, Observation};
use crate::render::{Light, LocalShape, Solid, render};
use crate::world::PreparedObject;

/// Colour of the palm and the fingers.
const HAND_GREY: [u8; 3] = [90, 90, 100];

/// Records frames from the views of a trial (see [`crate::GraspEnv::step_with_frames`]).
pub(crate) struct FrameRecorder {
    light: Light,
    object: PreparedObject,
    every: u64,
    /// Views seen so far.
    counter: u64,
    /// The render target, reused from frame to frame.
    image: Observation,
    frames: Vec<Frame>,
}

impl FrameRecorder {
    /// A recorder of every `every`-th view (at least 1) of a trial of `object`, seen by `camera`
    /// under `light`.
    pub(crate) fn new(camera: Camera, light: Light, object: PreparedObject, every: usize) -> Self {
        Self {
            light,
            object,
            every: every.max(1) as u64,
            counter: 0,
            image: Observation::empty(camera),
            frames: Vec::new(),
        }
    }

    /// Renders `view` if it is one of the recorded ones.
    pub(crate) fn record(&mut self, view: &TrialView) {
        self.counter += 1;
        if !self.counter.is_multiple_of(self.every) {
            return;
        }
        let pose = *view.world.bodies[view.object].position();
        let mut solids = self.object.solids(&pose);
        let palm = view.world.bodies[view.palm].position();
        let mut parts = vec![(*palm, view.hand.palm_half)];
        for f in view.fingers {
            parts.push((*view.world.bodies[f].position(), view.hand.finger_half));
        }
        for (pose, half) in parts {
            let shape = SharedShape::cuboid(half.x, half.y, half.z);
            solids.push(Solid::new(
                LocalShape::Cuboid { half },
                &shape,
                &pose,
                HAND_GREY,
                Pattern::Plain,
                0,
            ));
        }
        render(&self.light, &solids, &mut self.image);
        self.frames.push(Frame {
            time: view.time,
            width: self.image.width,
            height: self.image.height,
            rgb: self.image.rgb.clone(),
        });
    }

    /// The recorded frames, in time order.
    pub(crate) fn into_frames(self) -> Vec<Frame> {
        self.frames
    }
}
