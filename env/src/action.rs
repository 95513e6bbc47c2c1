//! What the agent does: a grasp at a pixel.

use serde::Serialize;

/// A grasp attempt at a pixel of the current observation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Action {
    /// `[u, v]` = `[column, row]`, from the top left.
    pub pixel: [u32; 2],
}
