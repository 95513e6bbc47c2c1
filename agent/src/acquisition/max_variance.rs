//! `max-variance`: the candidate of largest posterior variance.

use afford_learner::Posterior;
use rand::Rng;

use super::{Acquisition, argmax};
use crate::error::Result;

/// The posterior variance as intrinsic reward: pure exploration, learning the map as fast as
/// possible without caring whether the grasps succeed.
#[derive(Debug, Clone, Copy, Default)]
pub struct MaxVariance;

impl Acquisition for MaxVariance {
    fn name(&self) -> &'static str {
        "max-variance"
    }

    fn choose(&self, posteriors: &[Posterior], _trial: usize, rng: &mut dyn Rng) -> Result<usize> {
        argmax(posteriors.iter().map(Posterior::variance), rng)
    }
}
