//! `epsilon-greedy`: greedy, except a uniformly random candidate with probability ε.

use afford_learner::Posterior;
use rand::{Rng, RngExt};

use super::{Acquisition, Greedy, uniform};
use crate::error::Result;

/// Greedy with probability 1 − ε and uniform with probability ε: a fixed share of blind
/// exploration bought at a fixed cost in successes, however much is already known.
#[derive(Debug, Clone, Copy)]
pub struct EpsilonGreedy {
    /// Probability of a random choice, in [0, 1] (default 0.1).
    pub epsilon: f64,
}

impl Acquisition for EpsilonGreedy {
    fn name(&self) -> &'static str {
        "epsilon-greedy"
    }

    fn choose(&self, posteriors: &[Posterior], trial: usize, rng: &mut dyn Rng) -> Result<usize> {
        let explore = rng.random::<f64>() < self.epsilon;
        if explore {
            uniform(posteriors.len(), rng)
        } else {
            Greedy.choose(posteriors, trial, rng)
        }
    }
}
