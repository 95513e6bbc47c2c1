//! The simulated grasp world of afford: a table, one object, a top-down hand and a camera, in
//! rapier3d, behind a gym-style `reset`/`step` API.
//!
//! Invariant: this crate knows nothing about learning, features or strategies.
