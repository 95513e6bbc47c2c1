//! `bayes-ucb`: the posterior quantile 1 − 1/(t + 2) after t trials.

use afford_learner::Posterior;
use rand::Rng;

use super::{Acquisition, argmax};
use crate::error::Result;

/// The quantile of level `1 − 1/(t + 2)` after `t` trials (Kaufmann et al., 2012): an optimistic
/// bound that tightens towards the upper tail as trials accumulate, trading exploration for
/// exploitation on a schedule instead of a tuned κ.
#[derive(Debug, Clone, Copy, Default)]
pub struct BayesUcb;

impl BayesUcb {
    /// The quantile level after `trial` trials: 1/2 at the start, then towards 1.
    pub fn level(trial: usize) -> f64 {
        1.0 - 1.0 / (trial as f64 + 2.0)
    }
}

impl Acquisition for BayesUcb {
    fn name(&self) -> &'static str {
        "bayes-ucb"
    }

    fn choose(&self, posteriors: &[Posterior], trial: usize, rng: &mut dyn Rng) -> Result<usize> {
        let q = Self::level(trial);
        argmax(posteriors.iter().map(|p| p.quantile(q)), rng)
    }
}
