//! Bayesian logistic regression on standardised descriptors, with a Laplace posterior: the
//! stronger learner beside the smoothed Beta.
//!
//! The success probability of a grasp with raw descriptor `x` is `σ(w·φ(x))`, `φ = (1, z)`
//! with `z` the z-scores of the features that vary in the model's own data (the
//! standardisation is learned at every fit and recorded in the model file). The prior is
//! Gaussian: precision [`INTERCEPT_PRECISION`] on the intercept and `λ` on every other weight,
//! λ chosen by the **evidence** (MacKay's fixed point on the Laplace marginal likelihood), or
//! given. The evidence needs no held-out split and no extra fits, and on these batteries the
//! right λ spans decades (about 1 for many points to hundreds for few), which a fixed value
//! cannot follow.
//!
//! The posterior is the Laplace approximation `N(w*, H⁻¹)` at the mode w* (Newton's method;
//! `H` the Hessian there), kept as the mode and a square root `S` of the covariance
//! (`S Sᵀ = H⁻¹`; at a fit `S = L⁻ᵀ` with `L` the Hessian's Cholesky factor). The predictive
//! distribution of p at a query is that of `σ(a)`, `a ~ N(w*·φ, ‖Sᵀφ‖²)`; its mean and
//! variance are computed by quadrature and handed on as the Beta with the same two moments,
//! so every strategy that reads Beta posteriors works unchanged. Exact Thompson sampling
//! draws one weight vector `w* + S ε` per decision ([`BayesLogistic::sampled_probabilities`]).
//!
//! After each trial ([`BayesLogistic::add`]) the new point's curvature enters `H` as a
//! rank-one update of `S` (O(d²)) and the mode takes two Newton steps with the exact gradient
//! of all points and that updated curvature (O(nd)); the other points' curvatures are those of
//! the last fit until the next full refit, which re-standardises, re-chooses λ and recomputes
//! everything from the data alone (a fit depends only on its data).

mod file;
mod newton;
mod quadrature;

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;

use crate::dataset::{Dataset, Standardizer};
use crate::error::{LearnerError, Result};
use crate::loo_kernel::matmul;
use crate::posterior::Posterior;
use newton::{Design, dot, lower_inverse};
pub use quadrature::{logistic_normal_moments, sigmoid};

/// The intercept's prior precision (a standard deviation of about 3.2 on the logit: success
/// rates from 0.2% to 99.8% within two of them).
pub const INTERCEPT_PRECISION: f64 = 0.1;

/// The range the evidence may choose the weights' precision in.
pub const PRECISION_RANGE: (f64, f64) = (1e-4, 1e6);

/// Newton steps of each mode search at most.
pub const MAX_NEWTON_ITER: usize = 100;

/// Newton steps after each added trial.
const UPDATE_STEPS: usize = 2;

/// Queries per parallel work item of [`BayesLogistic::posteriors_active`].
const QUERY_BLOCK: usize = 64;

/// The name and version written into every model file.
const MODEL_FORMAT: &str = "afford-bayes-logistic/1";
/// The model family's name, as configs and files spell it.
pub const MODEL_NAME: &str = "bayes-logistic";

/// How the weights' prior precision λ is set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PriorPrecision {
    /// Chosen by the evidence at every fit.
    Evidence,
    /// Fixed at this value (finite, positive).
    Fixed(f64),
}

impl PriorPrecision {
    /// Checks that a fixed precision is finite, positive and at most 1e100.
    pub fn check(&self) -> Result<()> {
        match *self {
            Self::Fixed(v) if !(v.is_finite() && v > 0.0 && v <= crate::MAX_MAGNITUDE) => {
                Err(LearnerError::BadParameter {
                    name: "prior_precision",
                    problem: format!("{v:e} must be finite and positive (at most 1e100)"),
                })
            }
            _ => Ok(()),
        }
    }

    /// The precision of a model with no data over `features` varying features: fixed, or
    /// `max(features, 1)`, which makes the prior logit's variance from the weights about 1.
    pub fn unfitted(&self, features: usize) -> f64 {
        match *self {
            Self::Fixed(v) => v,
            Self::Evidence => features.max(1) as f64,
        }
    }
}

/// The checked parameters of a fit: the prior precision and Newton's iteration limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BayesLogisticParams {
    /// How λ is set (default: by the evidence).
    pub prior_precision: PriorPrecision,
    /// Newton steps of each mode search at most (default [`MAX_NEWTON_ITER`]).
    pub max_iter: usize,
}

impl Default for BayesLogisticParams {
    fn default() -> Self {
        Self {
            prior_precision: PriorPrecision::Evidence,
            max_iter: MAX_NEWTON_ITER,
        }
    }
}

impl BayesLogisticParams {
    /// Sets how λ is chosen.
    pub fn prior_precision(mut self, prior_precision: PriorPrecision) -> Self {
        self.prior_precision = prior_precision;
        self
    }

    /// Fits a model to `data` (raw descriptors with successes and failures): standardisation
    /// from the data, λ by the evidence or as given, mode and factor.
    pub fn fit(&self, data: &Dataset) -> Result<BayesLogistic> {
        self.prior_precision.check()?;
        data.check()?;
        if data.n() == 0 {
            return Err(LearnerError::NotEnoughData(
                "a logistic fit needs at least one training point".to_string(),
            ));
        }
        let standardizer = Standardizer::fit(data);
        let mut model = BayesLogistic::prior_only(standardizer, 1.0)?;
        for i in 0..data.n() {
            model.push(data.row(i), data.successes[i], data.failures[i]);
        }
        let active = model.active.len();
        let design = model.design();
        let (mode, precision) = match self.prior_precision {
            PriorPrecision::Evidence => design.evidence_mode(
                INTERCEPT_PRECISION,
                self.prior_precision.unfitted(active),
                PRECISION_RANGE,
                self.max_iter,
            )?,
            PriorPrecision::Fixed(lambda) => {
                let precisions = precisions(model.dim(), lambda);
                (
                    design.mode(&vec![0.0; model.dim()], &precisions, self.max_iter)?,
                    lambda,
                )
            }
        };
        let inverse = lower_inverse(&mode.cholesky);
        let dim = model.dim();
        // S = L⁻ᵀ, row-major: S[i][j] = (L⁻¹)[j][i], and nalgebra's storage is column-major.
        model.factor = inverse.as_slice().to_vec();
        debug_assert_eq!(model.factor.len(), dim * dim);
        model.mode = mode.weights;
        model.precision = precision;
        model.fit = Some(FitReport {
            objective: mode.objective,
            iterations: mode.iterations,
        });
        Ok(model)
    }
}

/// What the last full fit found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitReport {
    /// The negative log posterior at the mode.
    pub objective: f64,
    /// Newton steps in all.
    pub iterations: usize,
}

/// A Bayesian logistic model with its Laplace posterior (see the module documentation).
#[derive(Debug, Clone)]
pub struct BayesLogistic {
    data: Dataset,
    standardizer: Standardizer,
    /// Features of nonzero spread, increasing: the model's inputs after the intercept.
    active: Vec<usize>,
    precision: f64,
    mode: Vec<f64>,
    /// `S`, row-major `dim × dim`, with `S Sᵀ` the posterior covariance.
    factor: Vec<f64>,
    channels: Vec<String>,
    /// The design rows `(1, z)` of the data, row-major, and each row's trials (rebuilt from
    /// the data, not stored).
    phi: Vec<f64>,
    trials: Vec<f64>,
    fit: Option<FitReport>,
}

impl BayesLogistic {
    /// A model with no data: the prior `N(0, Λ⁻¹)` over the features that vary under
    /// `standardizer`, λ = `precision`.
    pub fn prior_only(standardizer: Standardizer, precision: f64) -> Result<Self> {
        PriorPrecision::Fixed(precision).check()?;
        let d = standardizer.d();
        if d == 0 {
            return Err(LearnerError::NoFeatures);
        }
        standardizer.check(d)?;
        let active: Vec<usize> = (0..d).filter(|&j| standardizer.std[j] > 0.0).collect();
        let dim = active.len() + 1;
        let mut factor = vec![0.0; dim * dim];
        for (j, l) in precisions(dim, precision).into_iter().enumerate() {
            factor[j * dim + j] = 1.0 / l.sqrt();
        }
        Ok(Self {
            data: Dataset::new(d),
            standardizer,
            active,
            precision,
            mode: vec![0.0; dim],
            factor,
            channels: Vec::new(),
            phi: Vec::new(),
            trials: Vec::new(),
            fit: None,
        })
    }

    fn dim(&self) -> usize {
        self.active.len() + 1
    }

    fn design(&self) -> Design<'_> {
        Design {
            phi: &self.phi,
            dim: self.dim(),
            successes: &self.data.successes,
            trials: &self.trials,
        }
    }

    /// The design row `(1, z)` of a raw row.
    fn phi_row(&self, x_raw: &[f64], out: &mut Vec<f64>) {
        out.push(1.0);
        out.extend(
            self.active
                .iter()
                .map(|&j| (x_raw[j] - self.standardizer.mean[j]) / self.standardizer.std[j]),
        );
    }

    /// The design row of a row of the active features only.
    fn phi_active(&self, x_active: &[f64], out: &mut Vec<f64>) {
        out.push(1.0);
        out.extend(
            self.active
                .iter()
                .zip(x_active)
                .map(|(&j, &v)| (v - self.standardizer.mean[j]) / self.standardizer.std[j]),
        );
    }

    fn push(&mut self, x: &[f64], successes: f64, failures: f64) {
        let mut row = Vec::with_capacity(self.dim());
        self.phi_row(x, &mut row);
        self.phi.extend(row);
        self.data.x.extend_from_slice(x);
        self.data.successes.push(successes);
        self.data.failures.push(failures);
        self.trials.push(successes + failures);
    }

    /// Adds one trial (raw descriptor, successes, failures) and updates the posterior: a
    /// rank-one update of the covariance with the point's curvature and two Newton steps with
    /// the exact gradient (see the module documentation).
    pub fn add(&mut self, x_raw: &[f64], successes: f64, failures: f64) -> Result<()> {
        let mut one = Dataset::new(self.data.d);
        one.push(x_raw, successes, failures)?;
        self.push(x_raw, successes, failures);
        let dim = self.dim();
        let phi = self.phi[self.phi.len() - dim..].to_vec();
        let trials = successes + failures;
        if trials <= 0.0 {
            return Ok(());
        }
        let p = sigmoid(dot(&phi, &self.mode));
        let curvature = trials * p * (1.0 - p);
        self.rank_one(&phi, curvature);
        let precisions = precisions(dim, self.precision);
        for _ in 0..UPDATE_STEPS {
            let design = self.design();
            let g = design.gradient(&self.mode, &precisions);
            // Newton direction −S Sᵀ g.
            let step = self.covariance_times(&g);
            let decrement = dot(&step, &g);
            if decrement <= 0.0 {
                break;
            }
            let objective = design.objective(&self.mode, &precisions);
            let mut t = 1.0;
            while t > 1e-12 {
                let trial: Vec<f64> = self
                    .mode
                    .iter()
                    .zip(&step)
                    .map(|(&w, &s)| w - t * s)
                    .collect();
                if design.objective(&trial, &precisions) <= objective - 1e-4 * t * decrement {
                    self.mode = trial;
                    break;
                }
                t *= 0.5;
            }
        }
        Ok(())
    }

    /// `S ← S (I − τ v vᵀ)` with `v = Sᵀφ`: the covariance square root after `H += c φφᵀ`
    /// (`(I − τvvᵀ)² = I − c vvᵀ/(1 + c vᵀv)`).
    fn rank_one(&mut self, phi: &[f64], curvature: f64) {
        let dim = self.dim();
        let v = self.factor_transpose_times(phi);
        let q = dot(&v, &v);
        if q <= 0.0 || curvature <= 0.0 {
            return;
        }
        let beta = curvature / (1.0 + curvature * q);
        let tau = (1.0 - (1.0 - beta * q).sqrt()) / q;
        let sv: Vec<f64> = self
            .factor
            .chunks_exact(dim)
            .map(|row| dot(row, &v))
            .collect();
        for (row, &s) in self.factor.chunks_exact_mut(dim).zip(&sv) {
            for (f, &vj) in row.iter_mut().zip(&v) {
                *f -= tau * s * vj;
            }
        }
    }

    fn factor_transpose_times(&self, phi: &[f64]) -> Vec<f64> {
        let dim = self.dim();
        let mut v = vec![0.0; dim];
        for (row, &p) in self.factor.chunks_exact(dim).zip(phi) {
            for (vj, &s) in v.iter_mut().zip(row) {
                *vj += p * s;
            }
        }
        v
    }

    /// `S Sᵀ g`.
    fn covariance_times(&self, g: &[f64]) -> Vec<f64> {
        let v = self.factor_transpose_times(g);
        self.factor
            .chunks_exact(self.dim())
            .map(|row| dot(row, &v))
            .collect()
    }

    /// The features the model reads (those of nonzero spread), increasing.
    pub fn active_features(&self) -> Vec<usize> {
        self.active.clone()
    }

    /// The posterior at one raw descriptor.
    pub fn posterior(&self, x_raw: &[f64]) -> Posterior {
        let x: Vec<f64> = self.active.iter().map(|&j| x_raw[j]).collect();
        self.posteriors_active(&x)[0]
    }

    /// The posteriors at row-major raw descriptors of all `d` features.
    pub fn posteriors(&self, xs_raw: &[f64]) -> Vec<Posterior> {
        let d = self.data.d;
        let xs: Vec<f64> = xs_raw
            .chunks_exact(d)
            .flat_map(|row| self.active.iter().map(move |&j| row[j]))
            .collect();
        self.posteriors_active(&xs)
    }

    /// The posteriors at row-major rows of the active features' raw values
    /// ([`BayesLogistic::active_features`] in order).
    pub fn posteriors_active(&self, xs: &[f64]) -> Vec<Posterior> {
        let width = self.active.len();
        // Without active features every query has the one posterior of the intercept.
        let rows = xs.len().checked_div(width).unwrap_or(1);
        let dim = self.dim();
        let blocks: Vec<usize> = (0..rows.div_ceil(QUERY_BLOCK)).collect();
        blocks
            .par_iter()
            .flat_map_iter(|&b| {
                let range = b * QUERY_BLOCK..((b + 1) * QUERY_BLOCK).min(rows);
                let m = range.len();
                let mut phi = Vec::with_capacity(m * dim);
                for i in range {
                    self.phi_active(&xs[i * width..(i + 1) * width], &mut phi);
                }
                let mut v = vec![0.0; m * dim];
                matmul(m, dim, dim, &phi, &self.factor, &mut v);
                (0..m)
                    .map(|i| {
                        let row = &phi[i * dim..(i + 1) * dim];
                        let mean = dot(row, &self.mode);
                        let spread = v[i * dim..(i + 1) * dim].iter().map(|x| x * x).sum::<f64>();
                        moment_matched(mean, spread.sqrt())
                    })
                    .collect::<Vec<_>>()
            })
            .collect()
    }

    /// One draw of the weights from the posterior, `w* + S ε`.
    pub fn draw_weights<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec<f64> {
        let eps: Vec<f64> = (0..self.dim())
            .map(|_| StandardNormal.sample(rng))
            .collect();
        self.factor
            .chunks_exact(self.dim())
            .zip(&self.mode)
            .map(|(row, &m)| m + dot(row, &eps))
            .collect()
    }

    /// The success probabilities `σ(w·φ)` of `rows` rows of the active features' raw values
    /// `xs` under one posterior draw of `w`: exact Thompson sampling's scores.
    pub fn sampled_probabilities<R: Rng + ?Sized>(
        &self,
        xs: &[f64],
        rows: usize,
        rng: &mut R,
    ) -> Vec<f64> {
        let w = self.draw_weights(rng);
        let width = self.active.len();
        let mut phi = Vec::with_capacity(self.dim());
        (0..rows)
            .map(|i| {
                phi.clear();
                self.phi_active(&xs[i * width..(i + 1) * width], &mut phi);
                sigmoid(dot(&phi, &w))
            })
            .collect()
    }

    /// Sets the names of the descriptor channels (recorded in the model file).
    pub fn with_channels(mut self, channels: Vec<String>) -> Self {
        self.channels = channels;
        self
    }

    /// The names of the descriptor channels, empty when not recorded.
    pub fn channels(&self) -> &[String] {
        &self.channels
    }

    /// The training data, raw.
    pub fn data(&self) -> &Dataset {
        &self.data
    }

    /// The standardisation of the model's inputs.
    pub fn standardizer(&self) -> &Standardizer {
        &self.standardizer
    }

    /// The weights' prior precision λ.
    pub fn prior_precision(&self) -> f64 {
        self.precision
    }

    /// The posterior mode: the intercept, then one weight per active feature (z-score units).
    pub fn mode(&self) -> &[f64] {
        &self.mode
    }

    /// The covariance square root `S` (row-major), `S Sᵀ = H⁻¹`.
    pub fn factor(&self) -> &[f64] {
        &self.factor
    }

    /// What the last full fit found, if the model was fitted.
    pub fn fit_report(&self) -> Option<FitReport> {
        self.fit
    }

    /// Number of training points.
    pub fn n(&self) -> usize {
        self.data.n()
    }

    /// Number of raw features.
    pub fn d(&self) -> usize {
        self.data.d
    }
}

/// The per-weight prior precisions: the intercept's, then λ.
fn precisions(dim: usize, lambda: f64) -> Vec<f64> {
    let mut p = vec![lambda; dim];
    p[0] = INTERCEPT_PRECISION;
    p
}

/// The Beta with the mean and variance of `σ(a)`, `a ~ N(mean, spread²)`. The mean is kept in
/// [1e-12, 1 − 1e-12] and the variance below the Bernoulli bound `m(1 − m)`, so both shapes are
/// finite and positive.
pub fn moment_matched(mean: f64, spread: f64) -> Posterior {
    let (m1, m2) = logistic_normal_moments(mean, spread);
    let m = m1.clamp(1e-12, 1.0 - 1e-12);
    let bound = m * (1.0 - m);
    let variance = (m2 - m1 * m1).clamp(bound * 1e-15, bound * (1.0 - 1e-9));
    let total = bound / variance - 1.0;
    Posterior::new(m * total, (1.0 - m) * total)
}

#[cfg(test)]
mod tests;
