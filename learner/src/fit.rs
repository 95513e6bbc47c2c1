//! Bandwidth selection: minimise the leave-one-out loss over `w ≥ 0` from seeded starts.
//!
//! The optimiser of each start, a projected L-BFGS with an active set, is the `lbfgsb` module.
//!
//! The loss sums over every point with trials, or above a documented n over a seeded sample of
//! held-out points ([`crate::loo_sample`], [`FitParams::loo_sample`]).
//!
//! Features with zero variance are fixed at `w = 0`. Starts run in parallel; each start is
//! deterministic, and the best loss wins (the earliest start on ties).

use rand::rngs::ChaCha12Rng;
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use serde::Serialize;

use crate::dataset::{Dataset, Prior, Standardizer};
use crate::error::{LearnerError, Result};
use crate::loo::{LooProblem, check_groups, check_weights};
use crate::loo_sample::{LooSample, LooSampleUsed};
use crate::model::SmoothedBeta;

/// The most random starts of a fit (each holds a weight vector and its L-BFGS memory).
pub const MAX_RESTARTS: usize = 1_000;
/// The most L-BFGS iterations of one start.
pub const MAX_ITER: usize = 1_000_000;
/// The most L-BFGS memory pairs.
pub const MAX_MEMORY: usize = 1_000;

/// A feature is active when `w_j · var(x_j)` exceeds this.
pub const ACTIVE_THRESHOLD: f64 = 1e-6;

/// Parameters of the bandwidth fit, with documented defaults (see [`FitParams::default`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FitParams {
    /// The prior Beta(α0, β0). Default 1, 1.
    pub prior: Prior,
    /// Random starts (≥ 1 for [`FitParams::fit`]). Default 5.
    pub restarts: usize,
    /// Seed of the random starts. Default 0.
    pub seed: u64,
    /// Z-score the features first and store the standardizer in the model. Default false.
    pub standardize: bool,
    /// Iteration limit per start. Default 500.
    pub max_iter: usize,
    /// Projected-gradient infinity-norm tolerance (scaled variables). Default 1e-5.
    pub pgtol: f64,
    /// Relative loss-decrease tolerance. Default 2.22e-9 (SciPy L-BFGS-B's `factr = 1e7`).
    pub ftol: f64,
    /// L-BFGS memory pairs. Default 10.
    pub memory: usize,
    /// The held-out points of the loss. Default [`LooSample::Auto`] (exact up to
    /// [`crate::loo_sample::LOO_SAMPLE_ABOVE`] points with trials); not serialised when Auto.
    #[serde(skip_serializing_if = "is_auto")]
    pub loo_sample: LooSample,
}

/// Whether the sample is left to the fit (so serialised parameters keep their old form).
fn is_auto(sample: &LooSample) -> bool {
    *sample == LooSample::Auto
}

impl Default for FitParams {
    fn default() -> Self {
        Self {
            prior: Prior::default(),
            restarts: 5,
            seed: 0,
            standardize: false,
            max_iter: 500,
            pgtol: 1e-5,
            ftol: 1e7 * f64::EPSILON,
            memory: 10,
            loo_sample: LooSample::Auto,
        }
    }
}

/// Why one start stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Stop {
    /// The projected gradient fell below `pgtol`.
    ProjectedGradient,
    /// The relative loss decrease fell below `ftol`.
    RelativeLoss,
    /// No decrease along steepest descent.
    LineSearch,
    /// `max_iter` reached.
    MaxIterations,
}

/// The outcome of one start.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StartReport {
    /// Final leave-one-out loss.
    pub loss: f64,
    /// Iterations taken.
    pub iterations: usize,
    /// Active features at the end.
    pub active: Vec<usize>,
    /// Why it stopped.
    pub stop: Stop,
    /// Final weights (in the units the fit ran in).
    pub weights: Vec<f64>,
}

/// The result of a fit: the best start's model and every start's report.
#[derive(Debug, Clone)]
pub struct Fit {
    /// The model with the best start's weights.
    pub model: SmoothedBeta,
    /// Its leave-one-out loss.
    pub loss: f64,
    /// Its iterations.
    pub iterations: usize,
    /// Its active features (`w_j · var(x_j) > 1e-6`, variance of the data the fit ran on).
    pub active: Vec<usize>,
    /// Index of the best start in `starts`.
    pub best: usize,
    /// Every start, in order (the warm start first for [`FitParams::fit_from`]); with a
    /// held-out sample, the starts of the pilot fit on the sample's points alone, then the
    /// refinement from the pilot's best on all points, which is the result (`best`).
    pub starts: Vec<StartReport>,
    /// The held-out sample the loss summed over, when it was not exact (then `loss` and the
    /// starts' losses are its unbiased estimates of the full loss).
    pub loo_sample: Option<LooSampleUsed>,
}

impl FitParams {
    /// Sets the prior.
    pub fn prior(mut self, prior: Prior) -> Self {
        self.prior = prior;
        self
    }
    /// Sets the number of random starts.
    pub fn restarts(mut self, restarts: usize) -> Self {
        self.restarts = restarts;
        self
    }
    /// Sets the seed of the random starts.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
    /// Sets whether features are z-scored first.
    pub fn standardize(mut self, standardize: bool) -> Self {
        self.standardize = standardize;
        self
    }
    /// Sets the iteration limit per start.
    pub fn max_iter(mut self, max_iter: usize) -> Self {
        self.max_iter = max_iter;
        self
    }
    /// Sets the projected-gradient tolerance.
    pub fn pgtol(mut self, pgtol: f64) -> Self {
        self.pgtol = pgtol;
        self
    }
    /// Sets the relative loss tolerance.
    pub fn ftol(mut self, ftol: f64) -> Self {
        self.ftol = ftol;
        self
    }

    /// Sets the held-out points of the loss.
    pub fn loo_sample(mut self, loo_sample: LooSample) -> Self {
        self.loo_sample = loo_sample;
        self
    }

    /// Checks the prior, tolerances (finite, ≥ 0), memory (≥ 1), sample (≥ 1 point), and the
    /// sizes: at most [`MAX_RESTARTS`] starts of at most [`MAX_ITER`] iterations, at most
    /// [`MAX_MEMORY`] pairs.
    pub fn check(&self) -> Result<()> {
        self.prior.check()?;
        self.loo_sample.check()?;
        for (name, value, max) in [
            ("restarts", self.restarts, MAX_RESTARTS),
            ("max_iter", self.max_iter, MAX_ITER),
            ("memory", self.memory, MAX_MEMORY),
        ] {
            if value > max {
                return Err(LearnerError::BadParameter {
                    name,
                    problem: format!("{value} is more than the most, {max}"),
                });
            }
        }
        for (name, value) in [("pgtol", self.pgtol), ("ftol", self.ftol)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(LearnerError::BadParameter {
                    name,
                    problem: format!("{value} is not a finite number >= 0"),
                });
            }
        }
        if self.memory == 0 {
            return Err(LearnerError::BadParameter {
                name: "memory",
                problem: "must be at least 1".into(),
            });
        }
        Ok(())
    }

    /// Fits the weights from `restarts` seeded random starts
    /// (`w_j = exp(U(ln 0.1, ln 10)) / (d · var x_j)`).
    pub fn fit(&self, data: &Dataset) -> Result<Fit> {
        self.check_starts()?;
        self.run(data, None, None)
    }

    /// A fit without a warm start needs a random one.
    fn check_starts(&self) -> Result<()> {
        if self.restarts == 0 {
            return Err(LearnerError::BadParameter {
                name: "restarts",
                problem: "a fit needs at least one start".into(),
            });
        }
        Ok(())
    }

    /// Fits from the warm start `start` (weights in the units of the fit: z-score units when
    /// `standardize`), run first, followed by the same `restarts` random starts as
    /// [`FitParams::fit`] (set `restarts(0)` for the warm start alone); the best loss wins, the
    /// warm start on ties.
    pub fn fit_from(&self, data: &Dataset, start: &[f64]) -> Result<Fit> {
        check_weights(start, data.d)?;
        self.run(data, Some(start), None)
    }

    /// [`FitParams::fit`] (no `start`) or [`FitParams::fit_from`] with the loss left out by
    /// groups: each point is predicted from the points of the other groups only (`groups`: one
    /// label per point, for example the object each trial grasped), so the bandwidths are
    /// chosen for what carries over to an unseen group instead of for a point's own neighbours.
    pub fn fit_in_groups(
        &self,
        data: &Dataset,
        start: Option<&[f64]>,
        groups: &[usize],
    ) -> Result<Fit> {
        match start {
            Some(start) => check_weights(start, data.d)?,
            None => self.check_starts()?,
        }
        self.run(data, start, Some(groups))
    }

    fn run(&self, data: &Dataset, warm: Option<&[f64]>, groups: Option<&[usize]>) -> Result<Fit> {
        self.check()?;
        data.check()?;
        if let Some(groups) = groups {
            check_groups(groups, data.n())?;
        }
        let grouped = |problem: LooProblem, rows| match groups {
            Some(groups) => problem.with_groups(groups, rows),
            None => problem,
        };
        let standardizer = self.standardize.then(|| Standardizer::fit(data));
        let fit_data = match &standardizer {
            Some(z) => z.apply_dataset(data),
            None => data.clone(),
        };
        let exact = grouped(LooProblem::new(&fit_data, self.prior), None);
        let (best, reports, loo_sample) =
            match self.loo_sample.draw(exact.points_with_trials(), self.seed) {
                None => {
                    let reports = self.starts(&exact, warm);
                    (best_of(&reports), reports, None)
                }
                Some((positions, used)) => {
                    let problem = exact.subsampled(&positions);
                    let held_out = problem.held_out();
                    let pilot = grouped(
                        LooProblem::new(&fit_data.subset(held_out), self.prior),
                        Some(held_out),
                    );
                    let mut reports = self.starts(&pilot, warm);
                    let pilot_weights = &reports[best_of(&reports)].weights;
                    let v0 = pilot_weights
                        .iter()
                        .zip(problem.variance())
                        .map(|(w, v)| w * v)
                        .collect();
                    reports.push(self.minimise(&problem, v0));
                    (reports.len() - 1, reports, Some(used))
                }
            };
        let chosen = &reports[best];
        let model = SmoothedBeta::new(
            data.clone(),
            chosen.weights.clone(),
            self.prior,
            standardizer,
        )?
        .with_loo_sample(loo_sample);
        Ok(Fit {
            model,
            loss: chosen.loss,
            iterations: chosen.iterations,
            active: chosen.active.clone(),
            best,
            starts: reports,
            loo_sample,
        })
    }

    /// Every start on `problem`: the warm start `warm` (weights), then the seeded random ones.
    fn starts(&self, problem: &LooProblem, warm: Option<&[f64]>) -> Vec<StartReport> {
        let variance = problem.variance();
        let mut starts: Vec<Vec<f64>> = Vec::with_capacity(self.restarts + 1);
        if let Some(w) = warm {
            starts.push(w.iter().zip(variance).map(|(&w, &v)| w * v).collect());
        }
        starts.extend(random_starts(variance, self.restarts, self.seed));
        starts
            .into_par_iter()
            .map(|v0| self.minimise(problem, v0))
            .collect()
    }
}

/// The start of least loss (the earliest on ties).
fn best_of(reports: &[StartReport]) -> usize {
    (0..reports.len())
        .min_by(|&a, &b| reports[a].loss.total_cmp(&reports[b].loss))
        .unwrap_or(0)
}

/// `count` scaled starts `v_j = exp(U(ln 0.1, ln 10)) / d` (so `w_j = v_j / var_j`), 0 for
/// features without variance; d uniforms are drawn per start whatever the variances.
fn random_starts(variance: &[f64], count: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha12Rng::seed_from_u64(seed);
    let d = variance.len();
    let (lo, hi) = (0.1_f64.ln(), 10.0_f64.ln());
    (0..count)
        .map(|_| {
            variance
                .iter()
                .map(|&var| {
                    let u: f64 = rng.random_range(lo..hi);
                    if var > 0.0 { u.exp() / d as f64 } else { 0.0 }
                })
                .collect()
        })
        .collect()
}
