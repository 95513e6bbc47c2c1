//! What the agent does: a grasp at a pixel, with the hand turned by a yaw about the vertical.
//!
//! A two-finger hand is symmetric under a half turn, so the yaw lives in [0, π); yaw 0 is the
//! hand of the paper, closing along world x. The yaw is a right-handed rotation about world +y
//! (up): the fingers close along `(cos yaw, 0, -sin yaw)`, so yaw π/2 closes along world z.

use serde::Serialize;

use crate::error::EnvError;

/// A grasp attempt at a pixel of the current observation, the hand turned by `yaw`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Action {
    /// `[u, v]` = `[column, row]`, from the top left.
    pub pixel: [u32; 2],
    /// The hand's turn about the vertical, radians in [0, π); 0 closes along world x.
    pub yaw: f64,
}

impl Action {
    /// A grasp at `pixel` with the hand unturned (yaw 0).
    pub fn at(pixel: [u32; 2]) -> Self {
        Self { pixel, yaw: 0.0 }
    }

    /// A grasp at `pixel` with the hand turned by `yaw` radians (checked by `step`).
    pub fn turned(pixel: [u32; 2], yaw: f64) -> Self {
        Self { pixel, yaw }
    }

    /// `Ok` if the yaw is finite and in [0, π), else an error naming it.
    pub fn check_yaw(&self) -> Result<(), EnvError> {
        if self.yaw.is_finite() && (0.0..std::f64::consts::PI).contains(&self.yaw) {
            Ok(())
        } else {
            Err(EnvError::InvalidArgument(format!(
                "yaw {} is not in [0, π) radians",
                self.yaw
            )))
        }
    }
}

/// Whether `yaw` is the unturned hand's, for leaving it out of JSON
/// (`#[serde(skip_serializing_if = "afford_env::is_unturned")]`), so unturned outputs keep
/// the bytes they had before the hand turned.
pub fn is_unturned(yaw: &f64) -> bool {
    *yaw == 0.0
}
