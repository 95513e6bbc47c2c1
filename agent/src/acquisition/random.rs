//! `random`: a uniformly random candidate.

use afford_learner::Posterior;
use rand::Rng;

use super::{Acquisition, uniform};
use crate::error::Result;

/// Uniform over the candidates: all exploration and no exploitation, the baseline every other
/// strategy must beat.
#[derive(Debug, Clone, Copy, Default)]
pub struct Random;

impl Acquisition for Random {
    fn name(&self) -> &'static str {
        "random"
    }

    fn choose(&self, posteriors: &[Posterior], _trial: usize, rng: &mut dyn Rng) -> Result<usize> {
        uniform(posteriors.len(), rng)
    }

    fn chooses_independently(&self) -> bool {
        true
    }
}
