//! The explorer's model: a smoothed Beta or a Bayesian logistic model that grows by one trial at
//! a time and is refitted on a schedule.
//!
//! Before the first fit the model needs weights and a scale for 151 raw features it has no
//! data on. Its default is **equal weights on standardised descriptors**: every feature is
//! z-scored with the mean and population standard deviation of the descriptors of all
//! candidate pixels of the run's first scene (trial 0's scene, observed once when the explorer
//! is built: it is deterministic, so a resumed run gets the same scale), and every feature of
//! nonzero spread gets weight `1/d'` (d' of them). Two random points then sit at an expected
//! weighted squared distance of about 2, a kernel value around `e⁻¹`: each trial informs its
//! neighbourhood without swamping the image. Features of zero spread get weight 0.
//!
//! At each fit the standardisation is re-estimated from the training data (the learner's
//! `standardize`), and the warm start carries the current bandwidths over in raw units: a
//! weight `w` on z-scores of spread `s` becomes `w · s'²/s²` under the new spread `s'`.

//!
//! The logistic model ([`afford_learner::BayesLogistic`]) starts from the same first-scene
//! standardisation and its prior alone (precision as configured, or the number of varying
//! features when the evidence chooses it later), updates its posterior after every trial,
//! and at each scheduled refit is fitted afresh to the data (standardisation from the data,
//! the precision by the evidence or as given).

use afford_learner::{
    BayesLogistic, BayesLogisticParams, Dataset, FitParams, Model, ModelKind, SmoothedBeta,
    Standardizer,
};
use serde::Serialize;

use crate::config::{LearnerParams, RefitSchedule};
use crate::error::Result;

/// What one bandwidth fit found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitSummary {
    /// Points in the model when it was fitted.
    pub points: usize,
    /// Leave-one-out loss of the chosen weights (smoothed Beta), or the negative log
    /// posterior at the mode (logistic).
    pub loss: f64,
    /// Optimiser iterations of the chosen start.
    pub iterations: usize,
    /// Features active after the fit (`w_j · var x_j > 1e-6`, the learner's definition; for the
    /// logistic model every feature of nonzero spread).
    pub active: Vec<usize>,
    /// The logistic model's prior precision at this fit.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub prior_precision: Option<f64>,
}

/// A model of either family, its refit schedule and its fit history.
#[derive(Debug, Clone)]
pub struct ExplorerModel {
    model: Model,
    schedule: RefitSchedule,
    params: LearnerParams,
    fits: Vec<FitSummary>,
}

impl ExplorerModel {
    /// An empty model over `d` features with the default weights, standardised by `scale`
    /// (see the module documentation).
    pub fn unfitted(
        scale: Standardizer,
        schedule: RefitSchedule,
        params: LearnerParams,
    ) -> Result<Self> {
        let d = scale.d();
        let spread = scale.std.iter().filter(|&&s| s > 0.0).count();
        let model = match params.model {
            ModelKind::SmoothedBeta => {
                let weights = scale
                    .std
                    .iter()
                    .map(|&s| {
                        if s > 0.0 {
                            1.0 / spread.max(1) as f64
                        } else {
                            0.0
                        }
                    })
                    .collect();
                SmoothedBeta::new(Dataset::new(d), weights, params.prior(), Some(scale))?.into()
            }
            ModelKind::BayesLogistic => {
                let precision = params.prior_precision().unfitted(spread);
                BayesLogistic::prior_only(scale, precision)?.into()
            }
        };
        Ok(Self {
            model,
            schedule,
            params,
            fits: Vec::new(),
        })
    }

    /// The current model (raw descriptors in, posteriors out).
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Every fit so far, in order.
    pub fn fits(&self) -> &[FitSummary] {
        &self.fits
    }

    /// Adds one trial (O(d)) and, when the schedule says so, refits with `fit_seed`; returns
    /// the fit if one happened.
    pub fn add(
        &mut self,
        descriptor: &[f64],
        success: bool,
        fit_seed: u64,
    ) -> Result<Option<&FitSummary>> {
        let (s, u) = if success { (1.0, 0.0) } else { (0.0, 1.0) };
        add_counts(&mut self.model, descriptor, s, u)?;
        if self.schedule.is_due(self.model.n()) {
            self.refit(fit_seed).map(Some)
        } else {
            Ok(None)
        }
    }

    /// Whether the last fit (if any) saw fewer points than the model holds now.
    pub fn is_stale(&self) -> bool {
        self.fits.last().map_or(0, |f| f.points) < self.model.n()
    }

    /// Refits on every point so far: the smoothed Beta's bandwidths warm-started from the
    /// current weights plus the configured random restarts seeded by `fit_seed`; the logistic
    /// model afresh (it draws no random numbers).
    pub fn refit(&mut self, fit_seed: u64) -> Result<&FitSummary> {
        let (model, summary) = match &self.model {
            Model::SmoothedBeta(m) => {
                let (model, summary) = self.refit_smoothed_beta(m, fit_seed)?;
                (model.into(), summary)
            }
            Model::BayesLogistic(m) => {
                let model = BayesLogisticParams::default()
                    .prior_precision(self.params.prior_precision())
                    .fit(m.data())?
                    .with_channels(m.channels().to_vec());
                let report = model.fit_report();
                let summary = FitSummary {
                    points: model.n(),
                    loss: report.map_or(f64::NAN, |r| r.objective),
                    iterations: report.map_or(0, |r| r.iterations),
                    active: model.active_features(),
                    prior_precision: Some(model.prior_precision()),
                };
                (model.into(), summary)
            }
        };
        self.model = model;
        let index = self.fits.len();
        self.fits.push(summary);
        Ok(&self.fits[index])
    }

    fn refit_smoothed_beta(
        &self,
        current: &SmoothedBeta,
        fit_seed: u64,
    ) -> Result<(SmoothedBeta, FitSummary)> {
        let data = current.data();
        let scale = Standardizer::fit(data);
        let warm: Vec<f64> = match current.standardizer() {
            Some(old) => current
                .weights()
                .iter()
                .zip(old.std.iter().zip(&scale.std))
                .map(|(&w, (&s_old, &s_new))| {
                    if s_old > 0.0 {
                        w * (s_new / s_old).powi(2)
                    } else {
                        0.0
                    }
                })
                .collect(),
            None => current.weights().to_vec(),
        };
        let fit = FitParams::default()
            .prior(self.params.prior())
            .restarts(self.params.restarts)
            .seed(fit_seed)
            .standardize(true)
            .max_iter(self.params.max_iter)
            .fit_from(data, &warm)?;
        let summary = FitSummary {
            points: fit.model.n(),
            loss: fit.loss,
            iterations: fit.iterations,
            active: fit.active,
            prior_precision: None,
        };
        Ok((fit.model, summary))
    }
}

/// Adds `successes` and `failures` (fractional for a fantasised outcome) at `descriptor` to
/// `model` of either family, without refitting.
pub(crate) fn add_counts(
    model: &mut Model,
    descriptor: &[f64],
    successes: f64,
    failures: f64,
) -> Result<()> {
    match model {
        Model::SmoothedBeta(m) => m.add(descriptor, successes, failures)?,
        Model::BayesLogistic(m) => m.add(descriptor, successes, failures)?,
    }
    Ok(())
}
