//! The model families behind one interface: the paper's smoothed Beta and the Bayesian
//! logistic model. Both answer with Beta posteriors, so strategies read either.

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::bayes_logistic::BayesLogistic;
use crate::model::SmoothedBeta;
use crate::posterior::Posterior;

/// Which model family a run learns with, as configs and files name it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    /// The paper's kernel-smoothed Beta-Binomial with fitted bandwidths.
    #[default]
    SmoothedBeta,
    /// Bayesian logistic regression with a Laplace posterior.
    BayesLogistic,
}

impl ModelKind {
    /// The name as written in configs and model files.
    pub fn name(self) -> &'static str {
        match self {
            Self::SmoothedBeta => "smoothed-beta",
            Self::BayesLogistic => "bayes-logistic",
        }
    }

    /// Whether this is the default family (not written out, so configs keep their bytes).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// The family a model file's `format` names.
    pub fn of_format(format: &str) -> Option<Self> {
        match format {
            "afford-smoothed-beta/1" => Some(Self::SmoothedBeta),
            "afford-bayes-logistic/1" => Some(Self::BayesLogistic),
            _ => None,
        }
    }
}

/// A model of either family; serialises as that family's model file.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum Model {
    /// The smoothed Beta.
    SmoothedBeta(SmoothedBeta),
    /// The Bayesian logistic model.
    BayesLogistic(BayesLogistic),
}

impl From<SmoothedBeta> for Model {
    fn from(model: SmoothedBeta) -> Self {
        Self::SmoothedBeta(model)
    }
}

impl From<BayesLogistic> for Model {
    fn from(model: BayesLogistic) -> Self {
        Self::BayesLogistic(model)
    }
}

impl Model {
    /// The smoothed Beta, if this is one.
    pub fn as_smoothed_beta(&self) -> Option<&SmoothedBeta> {
        match self {
            Self::SmoothedBeta(m) => Some(m),
            Self::BayesLogistic(_) => None,
        }
    }

    /// The logistic model, if this is one.
    pub fn as_bayes_logistic(&self) -> Option<&BayesLogistic> {
        match self {
            Self::SmoothedBeta(_) => None,
            Self::BayesLogistic(m) => Some(m),
        }
    }

    /// The model's family.
    pub fn kind(&self) -> ModelKind {
        match self {
            Self::SmoothedBeta(_) => ModelKind::SmoothedBeta,
            Self::BayesLogistic(_) => ModelKind::BayesLogistic,
        }
    }

    /// The features a query must describe, increasing.
    pub fn active_features(&self) -> Vec<usize> {
        match self {
            Self::SmoothedBeta(m) => m.active_features(),
            Self::BayesLogistic(m) => m.active_features(),
        }
    }

    /// The posteriors at row-major rows of the active features' raw values; with no active
    /// feature, `xs` is empty and the one posterior every query shares is returned.
    pub fn posteriors_active(&self, xs: &[f64]) -> Vec<Posterior> {
        match self {
            Self::SmoothedBeta(m) if m.active_features().is_empty() => {
                vec![m.posterior_active(&[])]
            }
            Self::SmoothedBeta(m) => m.posteriors_active(xs),
            Self::BayesLogistic(m) => m.posteriors_active(xs),
        }
    }

    /// The posteriors at row-major raw descriptors of all features.
    pub fn posteriors(&self, xs_raw: &[f64]) -> Vec<Posterior> {
        match self {
            Self::SmoothedBeta(m) => m.posteriors(xs_raw),
            Self::BayesLogistic(m) => m.posteriors(xs_raw),
        }
    }

    /// Whether the family has a joint posterior over its parameters to draw from (see
    /// [`Model::sampled_probabilities`]).
    pub fn has_joint_posterior(&self) -> bool {
        matches!(self, Self::BayesLogistic(_))
    }

    /// Exact Thompson sampling's scores where the family has a joint posterior to draw from
    /// (the logistic model: one weight vector per call); `None` for the smoothed Beta, whose
    /// posteriors are drawn one candidate at a time. `xs` holds `rows` rows of the active
    /// features (none when there are none).
    pub fn sampled_probabilities(
        &self,
        xs: &[f64],
        rows: usize,
        rng: &mut dyn Rng,
    ) -> Option<Vec<f64>> {
        match self {
            Self::SmoothedBeta(_) => None,
            Self::BayesLogistic(m) => Some(m.sampled_probabilities(xs, rows, rng)),
        }
    }

    /// The training data, raw.
    pub fn data(&self) -> &crate::Dataset {
        match self {
            Self::SmoothedBeta(m) => m.data(),
            Self::BayesLogistic(m) => m.data(),
        }
    }

    /// Number of training points.
    pub fn n(&self) -> usize {
        match self {
            Self::SmoothedBeta(m) => m.n(),
            Self::BayesLogistic(m) => m.n(),
        }
    }

    /// Number of raw features.
    pub fn d(&self) -> usize {
        match self {
            Self::SmoothedBeta(m) => m.d(),
            Self::BayesLogistic(m) => m.d(),
        }
    }

    /// The recorded descriptor channels (empty: saturation alone, or not recorded).
    pub fn channels(&self) -> &[String] {
        match self {
            Self::SmoothedBeta(m) => m.channels(),
            Self::BayesLogistic(m) => m.channels(),
        }
    }

    /// The same model with its channels recorded.
    pub fn with_channels(self, channels: Vec<String>) -> Self {
        match self {
            Self::SmoothedBeta(m) => m.with_channels(channels).into(),
            Self::BayesLogistic(m) => m.with_channels(channels).into(),
        }
    }
}
