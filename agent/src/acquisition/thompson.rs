//! `thompson`: Thompson sampling, one Beta draw per candidate (with the logistic model, one draw
//! of its weights per decision instead: see [`crate::explorer::decide`]).

use afford_learner::Posterior;
use rand::Rng;

use super::{Acquisition, argmax};
use crate::error::Result;

/// One sample of each candidate's posterior, take the largest: explores in proportion to the
/// probability that a candidate is the best, so uncertainty is tried exactly as often as it
/// might pay.
#[derive(Debug, Clone, Copy, Default)]
pub struct Thompson;

impl Acquisition for Thompson {
    fn name(&self) -> &'static str {
        "thompson"
    }

    fn choose(&self, posteriors: &[Posterior], _trial: usize, rng: &mut dyn Rng) -> Result<usize> {
        let samples: Vec<f64> = posteriors.iter().map(|p| p.sample(rng)).collect();
        argmax(samples, rng)
    }

    fn is_thompson(&self) -> bool {
        true
    }

    fn chooses_independently(&self) -> bool {
        true
    }
}
