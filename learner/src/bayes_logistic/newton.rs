//! The posterior mode of Bayesian logistic regression by Newton's method, and the prior
//! precision chosen by the evidence.
//!
//! The design holds one row `φ_i = (1, z_i)` per training point (z the standardised active
//! features), with `S_i` successes out of `t_i = S_i + U_i` trials. At weights `w` the negative
//! log posterior is `E(w) = Σ_i [t_i log(1 + e^{a_i}) − S_i a_i] + ½ wᵀΛw` with `a_i = φ_i·w`
//! and `Λ = diag(λ0, λ, …, λ)` (λ0 the intercept's fixed precision); its Hessian
//! `H = Σ_i t_i σ_i (1 − σ_i) φ_i φ_iᵀ + Λ` is positive definite for every λ > 0, so Newton's
//! method with a backtracking line search reaches the unique mode.
//!
//! The data term of the Hessian is a sum over fixed blocks of rows, each a GEMM, reduced in
//! block order: the same bits at any thread count.

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

use super::quadrature::sigmoid;
use crate::error::{LearnerError, Result};
use crate::loo_kernel::matmul;

/// Rows per block of the Hessian's data term.
const HESSIAN_BLOCK: usize = 256;
/// Newton's method stops when half the Newton decrement `gᵀH⁻¹g / 2` is below this share of
/// `1 + |E|`.
const DECREMENT_TOLERANCE: f64 = 1e-13;
/// The evidence iteration stops when `log λ` moves by less than this.
const PRECISION_TOLERANCE: f64 = 1e-4;
/// Iteration limit of the evidence's fixed point.
const MAX_EVIDENCE_ITER: usize = 100;

/// The design of a fit: rows `φ_i`, successes and trials.
pub(super) struct Design<'a> {
    /// Row-major, `dim` columns, the first of them 1.
    pub phi: &'a [f64],
    pub dim: usize,
    pub successes: &'a [f64],
    pub trials: &'a [f64],
}

/// A posterior mode with the Cholesky factor of the Hessian there.
pub(super) struct Mode {
    pub weights: Vec<f64>,
    pub cholesky: nalgebra::Cholesky<f64, nalgebra::Dyn>,
    /// `E` at the mode.
    pub objective: f64,
    pub iterations: usize,
}

impl Design<'_> {
    pub fn n(&self) -> usize {
        self.trials.len()
    }

    fn row(&self, i: usize) -> &[f64] {
        &self.phi[i * self.dim..(i + 1) * self.dim]
    }

    /// The logits `a_i = φ_i·w`.
    pub fn logits(&self, w: &[f64]) -> Vec<f64> {
        (0..self.n()).map(|i| dot(self.row(i), w)).collect()
    }

    /// `E(w)` for prior precisions `precision` (per weight).
    pub fn objective(&self, w: &[f64], precision: &[f64]) -> f64 {
        let data: f64 = self
            .logits(w)
            .iter()
            .zip(self.successes.iter().zip(self.trials))
            .map(|(&a, (&s, &t))| t * softplus(a) - s * a)
            .sum();
        data + 0.5
            * w.iter()
                .zip(precision)
                .map(|(&v, &l)| l * v * v)
                .sum::<f64>()
    }

    /// The gradient of `E` at `w`.
    pub fn gradient(&self, w: &[f64], precision: &[f64]) -> Vec<f64> {
        let mut g: Vec<f64> = w.iter().zip(precision).map(|(&v, &l)| l * v).collect();
        for (i, a) in self.logits(w).into_iter().enumerate() {
            let r = self.trials[i] * sigmoid(a) - self.successes[i];
            if r != 0.0 {
                for (gj, &p) in g.iter_mut().zip(self.row(i)) {
                    *gj += r * p;
                }
            }
        }
        g
    }

    /// The Hessian of `E` at `w`, column-major (it is symmetric).
    pub fn hessian(&self, w: &[f64], precision: &[f64]) -> DMatrix<f64> {
        let dim = self.dim;
        let blocks: Vec<Vec<f64>> = (0..self.n().div_ceil(HESSIAN_BLOCK))
            .into_par_iter()
            .map(|b| {
                let rows = b * HESSIAN_BLOCK..((b + 1) * HESSIAN_BLOCK).min(self.n());
                let m = rows.len();
                let mut scaled = Vec::with_capacity(m * dim);
                for i in rows {
                    let p = sigmoid(dot(self.row(i), w));
                    let root = (self.trials[i] * p * (1.0 - p)).sqrt();
                    scaled.extend(self.row(i).iter().map(|&v| root * v));
                }
                let mut out = vec![0.0; dim * dim];
                // out = scaledᵀ · scaled: (dim × m) · (m × dim).
                gram(&scaled, m, dim, &mut out);
                out
            })
            .collect();
        let mut h = vec![0.0; dim * dim];
        for block in &blocks {
            for (hj, &bj) in h.iter_mut().zip(block) {
                *hj += bj;
            }
        }
        for (j, &l) in precision.iter().enumerate() {
            h[j * dim + j] += l;
        }
        DMatrix::from_vec(dim, dim, h)
    }

    /// The posterior mode at prior precisions `precision`, by Newton's method from `start`.
    pub fn mode(&self, start: &[f64], precision: &[f64], max_iter: usize) -> Result<Mode> {
        let mut w = start.to_vec();
        let mut objective = self.objective(&w, precision);
        for iteration in 0..=max_iter {
            let g = self.gradient(&w, precision);
            let cholesky = self.hessian(&w, precision).cholesky().ok_or_else(|| {
                LearnerError::NotEnoughData(
                    "the logistic posterior's Hessian is not positive definite".to_string(),
                )
            })?;
            let step = cholesky.solve(&DVector::from_column_slice(&g));
            let decrement = dot(step.as_slice(), &g);
            if 0.5 * decrement <= DECREMENT_TOLERANCE * (1.0 + objective.abs())
                || iteration == max_iter
            {
                return Ok(Mode {
                    weights: w,
                    cholesky,
                    objective,
                    iterations: iteration,
                });
            }
            // Backtracking (Armijo) along the Newton direction −step.
            let mut t = 1.0;
            loop {
                let trial: Vec<f64> = w
                    .iter()
                    .zip(step.iter())
                    .map(|(&v, &s)| v - t * s)
                    .collect();
                let value = self.objective(&trial, precision);
                if value <= objective - 1e-4 * t * decrement || t < 1e-12 {
                    if value <= objective {
                        w = trial;
                        objective = value;
                    }
                    break;
                }
                t *= 0.5;
            }
            if t < 1e-12 {
                // No descent left at machine precision: this is the mode.
                continue;
            }
        }
        unreachable_mode()
    }

    /// The mode with the weights' precision chosen by the evidence (MacKay's fixed point
    /// `λ ← γ / ‖w‖²`, γ the number of well-determined weights `Σ_j (1 − λ Σ_jj)`), starting at
    /// `start_precision` and kept in `range`; returns the mode and the chosen λ.
    pub fn evidence_mode(
        &self,
        intercept_precision: f64,
        start_precision: f64,
        range: (f64, f64),
        max_iter: usize,
    ) -> Result<(Mode, f64)> {
        let precisions = |lambda: f64| {
            let mut p = vec![lambda; self.dim];
            p[0] = intercept_precision;
            p
        };
        let mut lambda = start_precision.clamp(range.0, range.1);
        let mut mode = self.mode(&vec![0.0; self.dim], &precisions(lambda), max_iter)?;
        let mut iterations = mode.iterations;
        for _ in 0..MAX_EVIDENCE_ITER {
            if self.dim == 1 {
                break;
            }
            let covariance_diagonal = inverse_diagonal(&mode.cholesky);
            let gamma: f64 = covariance_diagonal[1..]
                .iter()
                .map(|&v| (1.0 - lambda * v).max(0.0))
                .sum();
            let norm: f64 = mode.weights[1..].iter().map(|v| v * v).sum();
            let next = if norm > 0.0 {
                (gamma / norm).clamp(range.0, range.1)
            } else {
                range.1
            };
            let moved = (next.ln() - lambda.ln()).abs();
            lambda = next;
            mode = self.mode(&mode.weights, &precisions(lambda), max_iter)?;
            iterations += mode.iterations;
            if moved < PRECISION_TOLERANCE {
                break;
            }
        }
        mode.iterations = iterations;
        Ok((mode, lambda))
    }
}

fn unreachable_mode() -> Result<Mode> {
    Err(LearnerError::NotEnoughData(
        "Newton's method ended without a mode".to_string(),
    ))
}

/// The diagonal of `H⁻¹` from the Cholesky factor `L` of `H` (`H⁻¹ = L⁻ᵀL⁻¹`): the squared
/// column norms of `L⁻¹`.
fn inverse_diagonal(cholesky: &nalgebra::Cholesky<f64, nalgebra::Dyn>) -> Vec<f64> {
    let inverse = lower_inverse(cholesky);
    (0..inverse.ncols())
        .map(|j| inverse.column(j).iter().map(|v| v * v).sum())
        .collect()
}

/// `L⁻¹` of the Cholesky factor `L`.
pub(super) fn lower_inverse(cholesky: &nalgebra::Cholesky<f64, nalgebra::Dyn>) -> DMatrix<f64> {
    let l = cholesky.l_dirty();
    let n = l.nrows();
    let mut inverse = DMatrix::<f64>::identity(n, n);
    l.solve_lower_triangular_mut(&mut inverse);
    inverse.fill_upper_triangle(0.0, 1);
    inverse
}

/// `out = aᵀa` for row-major `a` of `m` rows and `dim` columns; `out` is `dim × dim`.
fn gram(a: &[f64], m: usize, dim: usize, out: &mut [f64]) {
    let mut transposed = vec![0.0; m * dim];
    for (i, row) in a.chunks_exact(dim).enumerate() {
        for (j, &v) in row.iter().enumerate() {
            transposed[j * m + i] = v;
        }
    }
    matmul(dim, m, dim, &transposed, a, out);
}

pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `log(1 + e^a)` without overflow.
pub(super) fn softplus(a: f64) -> f64 {
    a.max(0.0) + (-a.abs()).exp().ln_1p()
}
