//! The explorer's configuration: strategy, budget, seed, candidates, refit schedule, learner.
//!
//! Every field has a documented default except the strategy; unknown keys are refused when
//! deserialising (the config of a run is written to its folder as TOML and compared on resume).

use afford_env::{EnvConfig, ValidEnvConfig};
use afford_learner::{ModelKind, Prior, PriorPrecision};
use serde::{Deserialize, Serialize};

use crate::acquisition::StrategySpec;
use crate::candidates::CandidateParams;
use crate::error::{AgentError, Result};
use crate::perception::FeatureParams;

/// Everything that shapes one exploration run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExplorerConfig {
    /// Trials in the run (default 100).
    #[serde(default = "default_trials")]
    pub trials: usize,
    /// Run seed (default 0): fixes the scene of every trial (common random numbers across
    /// strategies) and every draw of the strategy and the fits.
    #[serde(default)]
    pub seed: u64,
    /// Score candidates by the posterior averaged over the control noise (default false; see
    /// [`crate::noise_aware`]).
    #[serde(default)]
    pub noise_aware: bool,
    /// Grasps per round (default 1, then not written out): each round chooses this many
    /// candidates, one in the scene of each of its worlds, grasps them in parallel and then
    /// records the outcomes in order (see [`crate::batch`]); at most [`MAX_BATCH`].
    #[serde(default = "default_batch", skip_serializing_if = "is_one")]
    pub batch: usize,
    /// The acquisition strategy.
    pub strategy: StrategySpec,
    /// How candidate pixels are picked.
    #[serde(default)]
    pub candidates: CandidateParams,
    /// When the bandwidths are refitted.
    #[serde(default)]
    pub refit: RefitSchedule,
    /// The learner's prior and fit effort.
    #[serde(default)]
    pub learner: LearnerParams,
    /// The descriptor channels (default saturation alone, which is not written out, so a
    /// default run's config reads as before channels existed).
    #[serde(default, skip_serializing_if = "FeatureParams::is_default")]
    pub features: FeatureParams,
    /// The physics world (objects, control noise, hand, camera, …), used by
    /// [`crate::Explorer::builder`]; an explorer built on another world ignores it.
    #[serde(default)]
    pub env: EnvConfig,
}

fn default_trials() -> usize {
    100
}

fn default_batch() -> usize {
    1
}

fn is_one(batch: &usize) -> bool {
    *batch == 1
}

impl ExplorerConfig {
    /// The default configuration for `strategy`.
    pub fn new(strategy: StrategySpec) -> Self {
        Self {
            trials: default_trials(),
            seed: 0,
            noise_aware: false,
            batch: default_batch(),
            strategy,
            candidates: CandidateParams::default(),
            refit: RefitSchedule::default(),
            learner: LearnerParams::default(),
            features: FeatureParams::default(),
            env: EnvConfig::default(),
        }
    }

    /// Checks every part, the env's config included, once: the explorer takes only the
    /// [`ValidExplorerConfig`] this returns, so nothing inside a run checks again.
    pub fn validate(self) -> Result<ValidExplorerConfig> {
        if self.trials > MAX_TRIALS {
            return Err(AgentError::BadParameter {
                name: "trials",
                problem: format!("{} is more than the most, {MAX_TRIALS}", self.trials),
            });
        }
        if !(1..=MAX_BATCH).contains(&self.batch) {
            return Err(AgentError::BadParameter {
                name: "batch",
                problem: format!("{} is not in 1..={MAX_BATCH}", self.batch),
            });
        }
        self.strategy.check()?;
        self.candidates.check()?;
        self.refit.check()?;
        self.learner.check()?;
        self.features.check()?;
        let env = self.env.clone().validate()?;
        let side = env.camera.width.min(env.camera.height);
        if self.candidates.stride > side {
            return Err(AgentError::BadParameter {
                name: "candidates.stride",
                problem: format!(
                    "{} is more than the image's smaller side ({side} pixels), so no pixel is a candidate",
                    self.candidates.stride
                ),
            });
        }
        Ok(ValidExplorerConfig { config: self, env })
    }
}

/// The most trials of one run (its log holds a record, with a descriptor, per trial).
pub const MAX_TRIALS: usize = 1_000_000;

/// The most grasps of one round: the worlds a round holds (each a copy of the world, its
/// image and its physics).
pub const MAX_BATCH: usize = 64;

/// An [`ExplorerConfig`] that passed [`ExplorerConfig::validate`], with its world's
/// configuration checked too; it reads as the config it holds.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidExplorerConfig {
    config: ExplorerConfig,
    env: ValidEnvConfig,
}

impl ValidExplorerConfig {
    /// The same configuration with another run seed (every seed is valid).
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.config.seed = seed;
        self
    }

    /// The physics world's configuration, checked.
    pub fn env(&self) -> &ValidEnvConfig {
        &self.env
    }

    /// The configuration.
    pub fn into_inner(self) -> ExplorerConfig {
        self.config
    }
}

impl std::ops::Deref for ValidExplorerConfig {
    type Target = ExplorerConfig;

    fn deref(&self) -> &ExplorerConfig {
        &self.config
    }
}

/// The refit schedule: bandwidths are refitted when the model holds `first · factor^k` points
/// (default 25, 50, 100, 200, 400, …), each fit warm-started from the current weights.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RefitSchedule {
    /// Points at the first fit, ≥ 2 (default 25).
    pub first: usize,
    /// Growth between fits, ≥ 2 (default 2).
    pub factor: usize,
    /// Refit once more at the end of a run when the last fit was on fewer points, so the
    /// saved model is fitted to all the data (default true).
    pub final_fit: bool,
}

impl Default for RefitSchedule {
    fn default() -> Self {
        Self {
            first: 25,
            factor: 2,
            final_fit: true,
        }
    }
}

impl RefitSchedule {
    /// Checks `first ≥ 2` and `factor ≥ 2`.
    pub fn check(&self) -> Result<()> {
        if self.first < 2 {
            return Err(AgentError::BadParameter {
                name: "refit.first",
                problem: format!(
                    "{} is below 2 (a leave-one-out fit needs two points)",
                    self.first
                ),
            });
        }
        if self.factor < 2 {
            return Err(AgentError::BadParameter {
                name: "refit.factor",
                problem: format!("{} is below 2", self.factor),
            });
        }
        Ok(())
    }

    /// Whether a model holding `points` points is due for a refit.
    pub fn is_due(&self, points: usize) -> bool {
        let mut at = self.first;
        while at < points {
            match at.checked_mul(self.factor) {
                Some(next) => at = next,
                None => return false,
            }
        }
        at == points
    }
}

/// The learner's side of an exploration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LearnerParams {
    /// The model family: `smoothed-beta` (the paper's, the default, then not written out) or
    /// `bayes-logistic`.
    #[serde(skip_serializing_if = "ModelKind::is_default")]
    pub model: ModelKind,
    /// Prior pseudo-successes α0 of the smoothed Beta (default 1).
    pub prior_alpha: f64,
    /// Prior pseudo-failures β0 of the smoothed Beta (default 1).
    pub prior_beta: f64,
    /// Random starts of each smoothed-Beta refit besides the warm start (default 2).
    pub restarts: usize,
    /// Iteration limit of each smoothed-Beta start (default 200).
    pub max_iter: usize,
    /// The logistic model's prior precision on its standardised weights: a finite positive
    /// number, or absent (the default) for the one the evidence chooses at every fit.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub prior_precision: Option<f64>,
}

impl Default for LearnerParams {
    fn default() -> Self {
        Self {
            model: ModelKind::default(),
            prior_alpha: 1.0,
            prior_beta: 1.0,
            restarts: 2,
            max_iter: 200,
            prior_precision: None,
        }
    }
}

impl LearnerParams {
    /// The prior Beta(α0, β0).
    pub fn prior(&self) -> Prior {
        Prior {
            alpha: self.prior_alpha,
            beta: self.prior_beta,
        }
    }

    /// The logistic model's rule for its prior precision.
    pub fn prior_precision(&self) -> PriorPrecision {
        self.prior_precision
            .map_or(PriorPrecision::Evidence, PriorPrecision::Fixed)
    }

    /// Checks the prior, a positive iteration limit and a finite positive prior precision
    /// (which only the logistic model reads).
    pub fn check(&self) -> Result<()> {
        self.prior().check()?;
        if let Some(v) = self.prior_precision {
            if self.model != ModelKind::BayesLogistic {
                return Err(AgentError::BadParameter {
                    name: "learner.prior_precision",
                    problem: format!(
                        "{v} is a setting of model = \"bayes-logistic\", not of \"{}\"",
                        self.model.name()
                    ),
                });
            }
            if !(v.is_finite() && v > 0.0 && v <= afford_learner::MAX_MAGNITUDE) {
                return Err(AgentError::BadParameter {
                    name: "learner.prior_precision",
                    problem: format!("{v:e} must be finite and positive (at most 1e100)"),
                });
            }
        }
        if self.max_iter == 0 {
            return Err(AgentError::BadParameter {
                name: "learner.max_iter",
                problem: "must be at least 1".to_string(),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedule_doubles_from_first() {
        let s = RefitSchedule::default();
        let due: Vec<usize> = (0..=500).filter(|&n| s.is_due(n)).collect();
        assert_eq!(due, vec![25, 50, 100, 200, 400]);
        let t = RefitSchedule {
            first: 10,
            factor: 3,
            final_fit: false,
        };
        assert!(t.is_due(90) && !t.is_due(60));
    }

    #[test]
    fn config_round_trips_through_toml_and_refuses_unknown_keys() {
        let config = ExplorerConfig::new(StrategySpec::Ucb { kappa: 1.5 });
        let text = toml::to_string_pretty(&config).unwrap();
        let back: ExplorerConfig = toml::from_str(&text).unwrap();
        assert_eq!(back, config);
        let minimal: ExplorerConfig = toml::from_str("[strategy]\nname = \"greedy\"\n").unwrap();
        assert_eq!(minimal, ExplorerConfig::new(StrategySpec::Greedy));
        assert!(
            toml::from_str::<ExplorerConfig>("trails = 3\n[strategy]\nname = \"greedy\"\n")
                .is_err()
        );
        assert!(toml::from_str::<ExplorerConfig>("[strategy]\nname = \"nope\"\n").is_err());
    }

    #[test]
    fn bad_values_are_refused() {
        let mut config = ExplorerConfig::new(StrategySpec::Greedy);
        config.refit.factor = 1;
        assert!(config.validate().is_err());
        let mut config = ExplorerConfig::new(StrategySpec::Greedy);
        config.learner.prior_beta = 0.0;
        assert!(config.validate().is_err());
        let valid = ExplorerConfig::new(StrategySpec::Greedy)
            .validate()
            .unwrap();
        assert_eq!(valid.with_seed(9).seed, 9);
    }
}
