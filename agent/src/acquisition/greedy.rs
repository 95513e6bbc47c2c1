//! `greedy`: the candidate of highest posterior mean.

use afford_learner::Posterior;
use rand::Rng;

use super::{Acquisition, argmax};
use crate::error::Result;

/// The maximum posterior mean: pure exploitation, collecting successes now at the risk of never
/// learning about parts it has not tried.
#[derive(Debug, Clone, Copy, Default)]
pub struct Greedy;

impl Acquisition for Greedy {
    fn name(&self) -> &'static str {
        "greedy"
    }

    fn choose(&self, posteriors: &[Posterior], _trial: usize, rng: &mut dyn Rng) -> Result<usize> {
        argmax(posteriors.iter().map(Posterior::mean), rng)
    }
}
