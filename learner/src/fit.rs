//! Bandwidth selection: minimise the leave-one-out loss over `w ≥ 0` from seeded starts.
//!
//! The optimiser is a projected L-BFGS with an active set, run in the scaled variables
//! `v_j = w_j · var(x_j)` (dimensionless, so one tolerance fits every feature):
//! 1. the *free* set holds the variables with `v_j > 0` or with a negative gradient (a pinned
//!    weight that wants to grow); the others stay at exactly 0 for this step;
//! 2. the direction is the L-BFGS two-loop product (memory `memory` pairs) on the free set,
//!    or steepest descent when there is no memory or the product is not a descent direction;
//! 3. a projected backtracking line search `v(t) = max(0, v + t·dir)` halves t from 1 until
//!    the Armijo condition `L(v(t)) ≤ L(v) + 1e-4 ∇L·(v(t) − v)` holds: the projection is what
//!    lands weights exactly on 0;
//! 4. gradients are computed for the free set only (a pinned weight's gradient is not needed
//!    while it stays pinned, and skipping it is what makes late steps cheap); when the reduced
//!    problem converges, one full gradient checks the pinned weights, and any whose gradient
//!    is below `-pgtol` (it wants to grow) is released and the iterations go on;
//! 5. it stops, after that full check releases nothing, on the first of: the projected-
//!    gradient infinity norm ≤ `pgtol`; the relative loss decrease
//!    `(L_old − L_new)/max(|L_old|, |L_new|, 1) ≤ ftol`; a line search that finds no decrease
//!    even along steepest descent; or at `max_iter` iterations. Never on a time budget.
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

/// The Armijo constant of the line search.
const ARMIJO: f64 = 1e-4;
/// Halvings of the step before a line search gives up.
const MAX_HALVINGS: usize = 40;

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
        let grouped = |problem: LooProblem, rows: Option<&[usize]>| match groups {
            Some(groups) => match rows {
                Some(rows) => {
                    problem.with_groups(&rows.iter().map(|&i| groups[i]).collect::<Vec<_>>())
                }
                None => problem.with_groups(groups),
            },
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

    /// One projected L-BFGS run from scaled start `v` (see the module documentation).
    fn minimise(&self, problem: &LooProblem, mut v: Vec<f64>) -> StartReport {
        let variance = problem.variance();
        let d = v.len();
        let movable: Vec<usize> = (0..d).filter(|&j| variance[j] > 0.0).collect();
        for j in 0..d {
            if variance[j] <= 0.0 || !v[j].is_finite() || v[j] < 0.0 {
                v[j] = 0.0;
            }
        }
        // The loss with the scaled gradient of `features` (other components left at 0).
        let evaluate = |v: &[f64], features: &[usize]| -> (f64, Vec<f64>) {
            let w: Vec<f64> = (0..d)
                .map(|j| {
                    if variance[j] > 0.0 {
                        v[j] / variance[j]
                    } else {
                        0.0
                    }
                })
                .collect();
            let (loss, mut g) = problem.evaluate(&w, Some(features));
            for &j in features {
                g[j] /= variance[j];
            }
            (loss, g)
        };
        let (mut loss, mut grad) = evaluate(&v, &movable);
        // Gradient components computed at the current point; the others are stale values of
        // weights pinned at 0 whose gradient pointed outward when last computed.
        let mut fresh = vec![true; d];
        let mut memory = Lbfgs::new(self.memory);
        let mut iterations = 0;
        let mut iterations_at_check = None;
        let stop = loop {
            let free: Vec<usize> = movable
                .iter()
                .copied()
                .filter(|&j| v[j] > 0.0 || (fresh[j] && grad[j] < 0.0))
                .collect();
            let pg = free.iter().fold(0.0_f64, |m, &j| m.max(grad[j].abs()));
            let inner_stop = if pg <= self.pgtol {
                Some(Stop::ProjectedGradient)
            } else if iterations >= self.max_iter {
                break Stop::MaxIterations;
            } else {
                None
            };
            let step = match inner_stop {
                Some(_) => None,
                None => self.step(&mut memory, &v, loss, &grad, &free, &evaluate),
            };
            let inner_stop = match (inner_stop, step) {
                (Some(stop), _) => stop,
                (None, None) => Stop::LineSearch,
                (None, Some((v_new, loss_new, grad_new))) => {
                    iterations += 1;
                    let mut merged = grad.clone();
                    fresh.iter_mut().for_each(|f| *f = false);
                    for &j in &free {
                        merged[j] = grad_new[j];
                        fresh[j] = true;
                    }
                    memory.push(&v, &v_new, &grad, &merged);
                    let decrease = (loss - loss_new) / loss.abs().max(loss_new.abs()).max(1.0);
                    v = v_new;
                    loss = loss_new;
                    grad = merged;
                    if decrease > self.ftol {
                        continue;
                    }
                    Stop::RelativeLoss
                }
            };
            // The reduced problem has converged: check the pinned weights with a full
            // gradient, and go on if one of them wants to grow (unless nothing moved since the
            // last check, which would only repeat it).
            if fresh.iter().zip(variance).all(|(&f, &var)| f || var <= 0.0)
                || iterations_at_check == Some(iterations)
            {
                break inner_stop;
            }
            iterations_at_check = Some(iterations);
            (loss, grad) = evaluate(&v, &movable);
            fresh.iter_mut().for_each(|f| *f = true);
            let released = movable
                .iter()
                .any(|&j| v[j] == 0.0 && -grad[j] > self.pgtol);
            if !released {
                break inner_stop;
            }
            memory.clear();
        };
        let active = (0..d).filter(|&j| v[j] > ACTIVE_THRESHOLD).collect();
        let weights = (0..d)
            .map(|j| {
                if variance[j] > 0.0 {
                    v[j] / variance[j]
                } else {
                    0.0
                }
            })
            .collect();
        StartReport {
            loss,
            iterations,
            active,
            stop,
            weights,
        }
    }

    /// One projected L-BFGS step on the free set, falling back to steepest descent once;
    /// the new point, its loss and its gradient on the free set.
    fn step(
        &self,
        memory: &mut Lbfgs,
        v: &[f64],
        loss: f64,
        grad: &[f64],
        free: &[usize],
        evaluate: &impl Fn(&[f64], &[usize]) -> (f64, Vec<f64>),
    ) -> Option<(Vec<f64>, f64, Vec<f64>)> {
        loop {
            let dir = memory.direction(grad, free, v);
            if let Some(found) = line_search(v, loss, grad, &dir, free, evaluate) {
                return Some(found);
            }
            if memory.is_empty() {
                return None;
            }
            memory.clear();
        }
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

/// The projected backtracking line search: the first `t = 2^-k` meeting the Armijo condition,
/// with the new point's loss and gradient; `None` if none decreases the loss.
fn line_search(
    v: &[f64],
    loss: f64,
    grad: &[f64],
    dir: &[f64],
    free: &[usize],
    evaluate: &impl Fn(&[f64], &[usize]) -> (f64, Vec<f64>),
) -> Option<(Vec<f64>, f64, Vec<f64>)> {
    let mut t = 1.0;
    for _ in 0..MAX_HALVINGS {
        let mut trial = v.to_vec();
        let mut predicted = 0.0;
        for &j in free {
            trial[j] = (v[j] + t * dir[j]).max(0.0);
            predicted += grad[j] * (trial[j] - v[j]);
        }
        if predicted < 0.0 {
            let (trial_loss, trial_grad) = evaluate(&trial, free);
            if trial_loss <= loss + ARMIJO * predicted {
                return Some((trial, trial_loss, trial_grad));
            }
        } else if trial == v {
            return None;
        }
        t *= 0.5;
    }
    None
}

/// The L-BFGS memory of (s, y) pairs.
struct Lbfgs {
    capacity: usize,
    pairs: std::collections::VecDeque<(Vec<f64>, Vec<f64>)>,
}

impl Lbfgs {
    fn new(capacity: usize) -> Self {
        Self {
            capacity,
            pairs: std::collections::VecDeque::new(),
        }
    }

    fn clear(&mut self) {
        self.pairs.clear();
    }

    fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// Stores the pair of a step if its curvature `s·y` is positive enough.
    fn push(&mut self, v: &[f64], v_new: &[f64], g: &[f64], g_new: &[f64]) {
        let s: Vec<f64> = v_new.iter().zip(v).map(|(a, b)| a - b).collect();
        let y: Vec<f64> = g_new.iter().zip(g).map(|(a, b)| a - b).collect();
        let sy = dot(&s, &y);
        if sy > 1e-10 * dot(&y, &y).sqrt() * dot(&s, &s).sqrt() && sy > 0.0 {
            if self.pairs.len() == self.capacity {
                self.pairs.pop_front();
            }
            self.pairs.push_back((s, y));
        }
    }

    /// The descent direction on the free set: `−H g` from the memory (two-loop recursion over
    /// the free coordinates), or scaled steepest descent without memory.
    fn direction(&self, grad: &[f64], free: &[usize], v: &[f64]) -> Vec<f64> {
        let mut dir = vec![0.0; grad.len()];
        let restricted = |a: &[f64], b: &[f64]| free.iter().map(|&j| a[j] * b[j]).sum::<f64>();
        if self.pairs.is_empty() {
            // No curvature yet: a steepest-descent step whose largest move is the size of the
            // largest weight (at least 1e-3), for the line search to refine.
            let gmax = free.iter().fold(0.0_f64, |m, &j| m.max(grad[j].abs()));
            let vmax = free.iter().fold(1e-3_f64, |m, &j| m.max(v[j]));
            let scale = if gmax > 0.0 { vmax / gmax } else { 0.0 };
            for &j in free {
                dir[j] = -scale * grad[j];
            }
            return dir;
        }
        let mut q: Vec<f64> = grad.to_vec();
        let mut alphas = Vec::with_capacity(self.pairs.len());
        for (s, y) in self.pairs.iter().rev() {
            let sy = restricted(s, y);
            if sy <= 0.0 {
                alphas.push(0.0);
                continue;
            }
            let a = restricted(s, &q) / sy;
            for &j in free {
                q[j] -= a * y[j];
            }
            alphas.push(a);
        }
        let gamma = match self.pairs.back() {
            Some((s, y)) => {
                let (sy, yy) = (restricted(s, y), restricted(y, y));
                if sy > 0.0 && yy > 0.0 { sy / yy } else { 1.0 }
            }
            None => 1.0,
        };
        for &j in free {
            q[j] *= gamma;
        }
        for ((s, y), a) in self.pairs.iter().zip(alphas.iter().rev()) {
            let sy = restricted(s, y);
            if sy <= 0.0 {
                continue;
            }
            let b = restricted(y, &q) / sy;
            for &j in free {
                q[j] += (a - b) * s[j];
            }
        }
        let descent = restricted(&q, grad);
        if descent > 0.0 {
            for &j in free {
                dir[j] = -q[j];
            }
        } else {
            // Not a descent direction on the free set: fall back to scaled steepest descent.
            return Self::new(self.capacity).direction(grad, free, v);
        }
        dir
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
