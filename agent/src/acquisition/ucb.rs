//! `ucb`: the upper confidence bound mean + κ·std.

use afford_learner::Posterior;
use rand::Rng;

use super::{Acquisition, argmax};
use crate::error::Result;

/// Mean plus κ posterior standard deviations: optimism in the face of uncertainty, with κ
/// setting how much one unit of uncertainty is worth against one unit of expected success.
#[derive(Debug, Clone, Copy)]
pub struct Ucb {
    /// Weight of the standard deviation (κ ≥ 0; default 2).
    pub kappa: f64,
}

impl Acquisition for Ucb {
    fn name(&self) -> &'static str {
        "ucb"
    }

    fn choose(&self, posteriors: &[Posterior], _trial: usize, rng: &mut dyn Rng) -> Result<usize> {
        argmax(
            posteriors.iter().map(|p| p.mean() + self.kappa * p.std()),
            rng,
        )
    }
}
