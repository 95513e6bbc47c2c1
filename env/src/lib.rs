//! The simulated grasp world of afford: a table, one object, a top-down hand and a camera, in
//! rapier3d, behind a gym-style `reset`/`step` API.
//!
//! Invariant: this crate knows nothing about learning, features or strategies.
//!
//! # Design
//! - **Physics decides.** A grasp trial only moves a kinematic palm and drives two fingers on
//!   prismatic joints with force-limited velocity motors; the object is a free dynamic body
//!   throughout (never welded, attached or made kinematic). Whether it comes up is decided by
//!   rapier's contacts, friction (the smaller coefficient of the two surfaces), motors and
//!   gravity. The descent is not simulated: a shape cast of the open hand finds where it first
//!   touches the object or reaches the fingertip clearance above the table.
//! - **Scenes are values.** `reset` draws a scene (object, stable pose, jittered
//!   camera and light, and what `[randomize]` varies) from a scene seed; every trial builds a fresh rapier world from it, so no
//!   simulator state (warm starts, contact caches) leaks between trials, the ground truth's
//!   Monte-Carlo samples are independent of each other and of thread scheduling, and the same
//!   seed gives the same bytes.
//! - **Rendering is analytic.** The table is a plane and every part a closed-form shape (the
//!   convex hulls are the physics' own hulls); the object is ray cast only inside its projected
//!   bounding box and shadow rays only inside its projected shadow (module `render`).
//! - Units are metres, kilograms, seconds; world y is up and the table top is y = 0; the
//!   unturned hand (yaw 0) closes along world x, a hand turned by the action's yaw along
//!   `(cos yaw, 0, -sin yaw)`; the camera looks from +z.
//!
//! # Example
//! A scene reset from a seed is rendered (RGB, depth and the object mask from the same rays);
//! one grasp at a pixel of the object ends the episode.
//! ```
//! use afford_env::{Action, EnvConfig, GraspEnv};
//!
//! let mut env = GraspEnv::new(EnvConfig::default())?;
//! let (observation, _) = env.reset(Some(7));
//! let (width, height) = (observation.width, observation.height);
//! assert_eq!(observation.rgb.len(), 3 * (width * height) as usize);
//! assert_eq!(observation.depth.len(), (width * height) as usize);
//! let first = observation.mask.iter().position(|&label| label > 0);
//! let first = first.expect("the object is in view") as u32;
//! let step = env.step(&Action::at([first % width, first / width]))?;
//! assert!(step.terminated);
//! assert!(step.reward == 0.0 || step.reward == 1.0);
//! # Ok::<(), afford_env::EnvError>(())
//! ```

mod action;
mod camera;
mod catalogue;
mod check;
mod config;
mod env;
mod error;
pub mod exact;
mod files;
mod frames;
mod grasp;
mod math;
mod mesh;
mod observation;
mod randomize;
mod render;
mod rests;
mod spaces;
mod vec_env;
mod world;

pub use action::{Action, is_unturned};
pub use camera::Camera;
pub use catalogue::{
    Catalogue, Geometry, MAX_OBJECTS, ObjectSpec, Part, Pattern, Rest, TEST_OBJECTS, TRAIN_OBJECTS,
    catalogue, find_object, input_files, object_index,
};
pub use check::check_env;
pub use config::{CameraConfig, EnvConfig, HandConfig, LightConfig, ValidEnvConfig, resolve_path};
pub use env::{GraspEnv, Info, Step, Truth};
pub use error::{EnvError, readable};
pub use files::{Shipped, ship};
pub use grasp::Reason;
pub use mesh::{
    Decomposition, DerivedStore, MeshGeometry, MeshSummary, Normals, box_obj,
    fingerprint as mesh_fingerprint, mug_obj, set_derived_store, summary as mesh_summary,
};
pub use observation::{Frame, Observation};
pub use randomize::{Randomization, RandomizeConfig, Range};
pub use spaces::{ActionSpace, ObservationSpace};
pub use vec_env::VecEnv;
