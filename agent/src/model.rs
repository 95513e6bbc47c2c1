//! The explorer's model: a smoothed Beta model that grows by one trial at a time and has its
//! bandwidths refitted on a schedule.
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

use afford_learner::{Dataset, FitParams, SmoothedBeta, Standardizer};
use serde::Serialize;

use crate::config::{LearnerParams, RefitSchedule};
use crate::error::Result;

/// What one bandwidth fit found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitSummary {
    /// Points in the model when it was fitted.
    pub points: usize,
    /// Leave-one-out loss of the chosen weights.
    pub loss: f64,
    /// Optimiser iterations of the chosen start.
    pub iterations: usize,
    /// Features active after the fit (`w_j · var x_j > 1e-6`, the learner's definition).
    pub active: Vec<usize>,
}

/// A smoothed Beta model, its refit schedule and its fit history.
#[derive(Debug, Clone)]
pub struct ExplorerModel {
    model: SmoothedBeta,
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
        let spread = scale.std.iter().filter(|&&s| s > 0.0).count().max(1);
        let weights = scale
            .std
            .iter()
            .map(|&s| if s > 0.0 { 1.0 / spread as f64 } else { 0.0 })
            .collect();
        let model = SmoothedBeta::new(Dataset::new(d), weights, params.prior(), Some(scale))?;
        Ok(Self {
            model,
            schedule,
            params,
            fits: Vec::new(),
        })
    }

    /// The current smoothed Beta model (raw descriptors in, posteriors out).
    pub fn model(&self) -> &SmoothedBeta {
        &self.model
    }

    /// Every fit so far, in order.
    pub fn fits(&self) -> &[FitSummary] {
        &self.fits
    }

    /// Whether the bandwidths have been fitted at least once.
    pub fn is_fitted(&self) -> bool {
        !self.fits.is_empty()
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
        self.model.add(descriptor, s, u)?;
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

    /// Refits the bandwidths on every point so far, warm-started from the current weights,
    /// plus the configured random restarts seeded by `fit_seed`.
    pub fn refit(&mut self, fit_seed: u64) -> Result<&FitSummary> {
        let data = self.model.data();
        let scale = Standardizer::fit(data);
        let warm: Vec<f64> = match self.model.standardizer() {
            Some(old) => self
                .model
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
            None => self.model.weights().to_vec(),
        };
        let fit = FitParams::default()
            .prior(self.params.prior())
            .restarts(self.params.restarts)
            .seed(fit_seed)
            .standardize(true)
            .max_iter(self.params.max_iter)
            .fit_from(data, &warm)?;
        let index = self.fits.len();
        self.fits.push(FitSummary {
            points: fit.model.n(),
            loss: fit.loss,
            iterations: fit.iterations,
            active: fit.active,
        });
        self.model = fit.model;
        Ok(&self.fits[index])
    }
}
