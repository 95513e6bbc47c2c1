//! The scalable fit: the leave-one-out loss summed over a seeded sample of held-out points.
//!
//! The exact loss costs n² kernel evaluations per step. Summing it over M held-out points
//! drawn uniformly without replacement, each still predicted from all the other n − 1 points,
//! costs M·n: every term is the exact residual of its point, so the sum scaled by
//! n_trials/M is an unbiased estimate of the full loss, and its gradient of the full gradient.
//! The sample is drawn once per fit, so the optimiser minimises one smooth deterministic
//! function (L-BFGS and its stopping rules work unchanged), and it comes from the fit's seed
//! through the seed tree, so the same seed gives the same weights whatever the thread count.
//!
//! The fit runs in two stages ([`crate::FitParams`]): a *pilot*, the ordinary exact fit with
//! all its starts on the M sampled points alone (M² work, where the 151-feature first steps
//! are cheap), then one *refinement* from the pilot's best weights on the sampled loss over
//! all n points, which only moves the few weights the pilot left active (and checks the
//! pinned ones with full gradients at its end). Measured on the synthetic three-feature data
//! at n = 8000, d = 151, M = 2048: the refined weights' full leave-one-out loss is within
//! 0.1% of the exact fit's optimum, at a seventh of its time.
//!
//! [`LooSample::Auto`] (the default, which the explorer's refits use) is exact up to
//! [`LOO_SAMPLE_ABOVE`] points with trials, so the studies' fits keep their bits, and holds out
//! [`DEFAULT_LOO_SAMPLE`] points above it (memory O(n·d), no n×n matrix).

use afford_seeds::Seed;
use rand::seq::index;
use serde::{Deserialize, Serialize};

use crate::error::{LearnerError, Result};

/// Above this many points with trials, [`LooSample::Auto`] subsamples the held-out points.
pub const LOO_SAMPLE_ABOVE: usize = 4096;

/// The held-out points of [`LooSample::Auto`] above [`LOO_SAMPLE_ABOVE`].
pub const DEFAULT_LOO_SAMPLE: usize = 2048;

/// The branch of the fit's seed that draws the held-out sample ("LOOSAMPL"); the random
/// starts keep drawing from the fit's seed itself.
const SAMPLE_BRANCH: u64 = 0x4c4f_4f53_414d_504c;

/// Which held-out points the leave-one-out loss of a fit sums over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LooSample {
    /// All of them up to [`LOO_SAMPLE_ABOVE`] points with trials, [`DEFAULT_LOO_SAMPLE`] above.
    #[default]
    Auto,
    /// All of them: the exact loss.
    All,
    /// A seeded sample of this many (at least 1; all when there are no more).
    Points(usize),
}

/// The sample a fit held out, as `model.json` records it (only when one was used).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LooSampleUsed {
    /// Held-out points the loss summed over.
    pub points: usize,
    /// Points with trials in the data (the terms of the full loss).
    pub of: usize,
    /// The fit's seed, the root of the sample's branch.
    pub seed: u64,
}

impl LooSample {
    /// A sample needs at least one point.
    pub(crate) fn check(self) -> Result<()> {
        match self {
            LooSample::Points(0) => Err(LearnerError::BadParameter {
                name: "loo_sample",
                problem: "a sample needs at least one point (use all for the exact loss)".into(),
            }),
            _ => Ok(()),
        }
    }

    /// The held-out sample size for `with_trials` points, or `None` for all of them.
    fn size(self, with_trials: usize) -> Option<usize> {
        let m = match self {
            LooSample::All => return None,
            LooSample::Auto if with_trials <= LOO_SAMPLE_ABOVE => return None,
            LooSample::Auto => DEFAULT_LOO_SAMPLE,
            LooSample::Points(m) => m,
        };
        (m < with_trials).then_some(m)
    }

    /// The held-out positions among `with_trials` points (increasing), drawn from `seed`'s
    /// branch, with what the model records; `None` when the loss is exact.
    pub(crate) fn draw(self, with_trials: usize, seed: u64) -> Option<(Vec<usize>, LooSampleUsed)> {
        let m = self.size(with_trials)?;
        let mut rng = Seed::new(seed).branch(SAMPLE_BRANCH).rng();
        let mut positions = index::sample(&mut rng, with_trials, m).into_vec();
        positions.sort_unstable();
        let used = LooSampleUsed {
            points: m,
            of: with_trials,
            seed,
        };
        Some((positions, used))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_is_exact_up_to_the_threshold_and_samples_above() {
        assert!(LooSample::Auto.draw(LOO_SAMPLE_ABOVE, 3).is_none());
        let (positions, used) = LooSample::Auto
            .draw(LOO_SAMPLE_ABOVE + 1, 3)
            .expect("sampled");
        assert_eq!(positions.len(), DEFAULT_LOO_SAMPLE);
        assert_eq!(used.of, LOO_SAMPLE_ABOVE + 1);
        assert!(positions.windows(2).all(|w| w[0] < w[1]));
        assert!(LooSample::Points(10).draw(10, 3).is_none());
        assert!(LooSample::All.draw(1_000_000, 3).is_none());
        assert!(LooSample::Points(0).check().is_err());
    }

    #[test]
    fn the_sample_depends_on_the_seed_only() {
        let a = LooSample::Points(50).draw(1000, 7).expect("sampled").0;
        assert_eq!(a, LooSample::Points(50).draw(1000, 7).expect("sampled").0);
        assert_ne!(a, LooSample::Points(50).draw(1000, 8).expect("sampled").0);
    }
}
