//! The model file of [`BayesLogistic`] (`afford-bayes-logistic/1`, docs/design.md): its
//! serialised form, and the checks that rebuild a model from one.

use serde::{Deserialize, Serialize};

use super::{BayesLogistic, INTERCEPT_PRECISION, MODEL_FORMAT, MODEL_NAME};
use crate::dataset::{Dataset, Standardizer};
use crate::error::{LearnerError, Result};

/// The serialised form of [`BayesLogistic`].
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    format: String,
    model: String,
    standardizer: Standardizer,
    active: Vec<usize>,
    intercept_precision: f64,
    prior_precision: f64,
    /// The intercept, then one weight per active feature.
    mode: Vec<f64>,
    /// `S` row-major, `S Sᵀ` the posterior covariance.
    factor: Vec<f64>,
    data: Dataset,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    channels: Vec<String>,
}

impl Serialize for BayesLogistic {
    fn serialize<S: serde::Serializer>(
        &self,
        serializer: S,
    ) -> std::result::Result<S::Ok, S::Error> {
        ModelFile {
            format: MODEL_FORMAT.to_string(),
            model: MODEL_NAME.to_string(),
            standardizer: self.standardizer.clone(),
            active: self.active.clone(),
            intercept_precision: INTERCEPT_PRECISION,
            prior_precision: self.precision,
            mode: self.mode.clone(),
            factor: self.factor.clone(),
            data: self.data.clone(),
            channels: self.channels.clone(),
        }
        .serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for BayesLogistic {
    fn deserialize<D: serde::Deserializer<'de>>(
        deserializer: D,
    ) -> std::result::Result<Self, D::Error> {
        let file = ModelFile::deserialize(deserializer)?;
        BayesLogistic::try_from(file).map_err(serde::de::Error::custom)
    }
}

impl TryFrom<ModelFile> for BayesLogistic {
    type Error = LearnerError;

    fn try_from(file: ModelFile) -> Result<Self> {
        let bad =
            |name: &'static str, problem: String| Err(LearnerError::BadParameter { name, problem });
        if file.format != MODEL_FORMAT {
            return bad(
                "format",
                format!("expected \"{MODEL_FORMAT}\", found \"{}\"", file.format),
            );
        }
        if file.model != MODEL_NAME {
            return bad(
                "model",
                format!("expected \"{MODEL_NAME}\", found \"{}\"", file.model),
            );
        }
        if file.intercept_precision != INTERCEPT_PRECISION {
            return bad(
                "intercept_precision",
                format!(
                    "{} is not this version's {INTERCEPT_PRECISION}",
                    file.intercept_precision
                ),
            );
        }
        file.data.check()?;
        let mut model = Self::prior_only(file.standardizer, file.prior_precision)?;
        if model.data.d != file.data.d {
            return bad(
                "data",
                format!(
                    "{} features, the standardizer {}",
                    file.data.d, model.data.d
                ),
            );
        }
        if model.active != file.active {
            return bad(
                "active",
                "not the features of nonzero spread of the standardizer".to_string(),
            );
        }
        let dim = model.dim();
        if file.mode.len() != dim {
            return Err(LearnerError::WrongLength {
                what: "mode",
                expected: dim,
                found: file.mode.len(),
            });
        }
        if file.factor.len() != dim * dim {
            return Err(LearnerError::WrongLength {
                what: "factor",
                expected: dim * dim,
                found: file.factor.len(),
            });
        }
        for (what, values) in [("mode", &file.mode), ("factor", &file.factor)] {
            if let Some((index, &value)) = values
                .iter()
                .enumerate()
                .find(|(_, v)| !(v.is_finite() && v.abs() <= crate::MAX_MAGNITUDE))
            {
                return Err(LearnerError::NotFinite { what, index, value });
            }
        }
        for i in 0..file.data.n() {
            model.push(
                file.data.row(i),
                file.data.successes[i],
                file.data.failures[i],
            );
        }
        model.mode = file.mode;
        model.factor = file.factor;
        model.channels = file.channels;
        Ok(model)
    }
}
