//! The leave-one-out loss of the smoothed Beta model and its analytic gradient in the weights.
//!
//! For every point i with trials, the posterior at x_i from all other indices gives
//! `α_i = α0 + Σ_{j≠i} K_ij S_j`, `β_i = β0 + Σ_{j≠i} K_ij U_j`, `t_i = α_i + β_i`,
//! `r_i = α_i/t_i − S_i/N_i`, and `L = Σ r_i²`. The gradient is
//! `∂L/∂w_k = −½ Σ_{i≠j} M_ij (x_ik − x_jk)²` with `M_ij = (2 r_i/t_i²) K_ij (β_i S_j − α_i U_j)`,
//! expanded as `−½ [Σ_i R_i x_ik² + Σ_j C_j x_jk² − 2 Σ_i x_ik (M X)_ik]` (R, C the row and
//! column sums of M) so that all d components cost one n×n by n×d matrix product.
//!
//! Work is split in fixed blocks of rows, each reduced in a fixed order, so the result is the
//! same bytes whatever the number of threads.

use rayon::prelude::*;

use crate::dataset::{Dataset, Prior};
use crate::error::{LearnerError, MAX_MAGNITUDE, Result, check_finite, check_len};
use crate::loo_kernel::{
    DOT_ROWS, kernel_row, matmul, rows_dot_columns, weight_row, weighted_sums,
};
use crate::loo_sample::LooSample;
use crate::query::gaussian::{coordinate_scale, kernels_in_place};

/// Rows per work block: fixed, so the reduction order never depends on the thread count.
const BLOCK_ROWS: usize = 128;

/// From this many active features on, squared distances come from a matrix product,
/// `‖z_i‖² + ‖z_j‖² − 2 z_i·z_j` with z the centred features in scaled coordinates, which is several times faster than
/// the direct sum at that width; below it the direct sum is both fast and exact (an exact
/// duplicate gets K = 1 to the bit). The fit passes through the wide regime only in its
/// first steps, before the projection pins the useless weights.
const PRODUCT_DISTANCE_MIN_ACTIVE: usize = 24;

/// Up to this many gradient features, `(M X)` comes from dot products of each kernel row
/// (in cache) with the feature columns; beyond it from one matrix product per block.
const DIRECT_PRODUCT_MAX_FEATURES: usize = 16;

/// The leave-one-out loss `L(w)` and its gradient (length d) on `data` with `prior`, with the
/// conventions of the crate documentation: only index i is left out of its own prediction
/// (duplicates at other indices count with K = 1) and points without trials are ignored.
pub fn loo_loss_grad(data: &Dataset, weights: &[f64], prior: Prior) -> Result<(f64, Vec<f64>)> {
    loo_loss_grad_sampled(data, weights, prior, LooSample::All, 0)
}

/// The objective of a fit with `sample` and `seed` ([`crate::FitParams::loo_sample`]) and its
/// gradient: the leave-one-out loss summed over the held-out points that fit draws (every
/// point still in every kernel sum), scaled up to all points with trials, so an unbiased
/// estimate of [`loo_loss_grad`], which it equals when the sample holds every point.
pub fn loo_loss_grad_sampled(
    data: &Dataset,
    weights: &[f64],
    prior: Prior,
    sample: LooSample,
    seed: u64,
) -> Result<(f64, Vec<f64>)> {
    data.check()?;
    prior.check()?;
    check_weights(weights, data.d)?;
    sample.check()?;
    let mut problem = LooProblem::new(data, prior);
    if let Some((positions, _)) = sample.draw(problem.points_with_trials(), seed) {
        problem = problem.subsampled(&positions);
    }
    let all: Vec<usize> = (0..data.d).collect();
    let (loss, gradient) = problem.evaluate(weights, Some(&all));
    check_finite("loss", &[loss])?;
    check_finite("gradient", &gradient)?;
    Ok((loss, gradient))
}

/// [`loo_loss_grad`] left out by groups ([`crate::FitParams::fit_in_groups`]): each point with
/// trials is predicted from the points whose label in `groups` (one per point) differs from
/// its own.
pub fn loo_loss_grad_in_groups(
    data: &Dataset,
    weights: &[f64],
    prior: Prior,
    groups: &[usize],
) -> Result<(f64, Vec<f64>)> {
    data.check()?;
    prior.check()?;
    check_weights(weights, data.d)?;
    check_groups(groups, data.n())?;
    let problem = LooProblem::new(data, prior).with_groups(groups, None);
    let all: Vec<usize> = (0..data.d).collect();
    let (loss, gradient) = problem.evaluate(weights, Some(&all));
    check_finite("loss", &[loss])?;
    check_finite("gradient", &gradient)?;
    Ok((loss, gradient))
}

/// One group label per point.
pub(crate) fn check_groups(groups: &[usize], n: usize) -> Result<()> {
    if groups.len() == n {
        Ok(())
    } else {
        Err(LearnerError::BadParameter {
            name: "groups",
            problem: format!("{} labels for {n} points", groups.len()),
        })
    }
}

/// The leave-one-out loss alone (cheaper than [`loo_loss_grad`]: no matrix product).
pub fn loo_loss(data: &Dataset, weights: &[f64], prior: Prior) -> Result<f64> {
    data.check()?;
    prior.check()?;
    check_weights(weights, data.d)?;
    let loss = LooProblem::new(data, prior).evaluate(weights, None).0;
    check_finite("loss", &[loss])?;
    Ok(loss)
}

/// Weights must have length d and be finite and non-negative.
pub(crate) fn check_weights(weights: &[f64], d: usize) -> Result<()> {
    check_len("weights", weights, d)?;
    match weights
        .iter()
        .position(|w| !(w.is_finite() && (0.0..=MAX_MAGNITUDE).contains(w)))
    {
        Some(index) => Err(LearnerError::BadWeight {
            index,
            value: weights[index],
        }),
        None => Ok(()),
    }
}

/// A dataset prepared for repeated loss and gradient evaluations: features centred (distances
/// do not change, the gradient's expansion loses less to cancellation) and stored both
/// row-major and per feature.
pub(crate) struct LooProblem {
    n: usize,
    d: usize,
    prior: Prior,
    centered: Vec<f64>,
    columns: Vec<Vec<f64>>,
    successes: Vec<f64>,
    failures: Vec<f64>,
    /// The held-out points the loss sums over: every point with trials, or a seeded
    /// subsample of them ([`LooProblem::subsampled`]).
    held_out: Vec<usize>,
    /// `(points with trials) / held_out.len()`: makes the subsampled loss and gradient
    /// unbiased estimates of the full ones (exactly 1 without subsampling, so no bit moves).
    loss_scale: f64,
    variance: Vec<f64>,
    /// For each point, the other points of its group, left out of its prediction with it
    /// (leave one group out); empty lists without groups.
    group_mates: Vec<Vec<usize>>,
}

impl LooProblem {
    /// Prepares a checked dataset.
    pub(crate) fn new(data: &Dataset, prior: Prior) -> Self {
        let (n, d) = (data.n(), data.d);
        let (mean, variance) = data.feature_moments();
        let centered: Vec<f64> = data
            .x
            .chunks_exact(d)
            .flat_map(|row| row.iter().zip(&mean).map(|(v, m)| v - m))
            .collect();
        let columns = (0..d)
            .map(|k| (0..n).map(|i| centered[i * d + k]).collect())
            .collect();
        let held_out = (0..n).filter(|&i| data.trials(i) > 0.0).collect();
        Self {
            n,
            d,
            prior,
            centered,
            columns,
            successes: data.successes.clone(),
            failures: data.failures.clone(),
            held_out,
            loss_scale: 1.0,
            variance,
            group_mates: vec![Vec::new(); n],
        }
    }

    /// The same problem left out by groups: point i is predicted from the points whose
    /// `groups` label differs from its own, so a bandwidth is judged by how it carries what was
    /// learned to another group (another object, another scene) rather than to the points next
    /// to it. `groups` has one label per row of the data (checked by the caller); when this
    /// problem holds a subset of the data, `rows` maps its point i to row `rows[i]`.
    pub(crate) fn with_groups(mut self, groups: &[usize], rows: Option<&[usize]>) -> Self {
        let group = |i: usize| groups[rows.map_or(i, |rows| rows[i])];
        let mut members: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
        for i in 0..self.n {
            members.entry(group(i)).or_default().push(i);
        }
        self.group_mates = (0..self.n)
            .map(|i| {
                members[&group(i)]
                    .iter()
                    .copied()
                    .filter(|&j| j != i)
                    .collect()
            })
            .collect();
        self
    }

    /// The points the loss sums over, increasing.
    pub(crate) fn held_out(&self) -> &[usize] {
        &self.held_out
    }

    /// Number of points with trials (the terms of the full loss).
    pub(crate) fn points_with_trials(&self) -> usize {
        self.held_out.len()
    }

    /// The same problem with the loss summed over the points with trials at `positions`
    /// (increasing positions in the list of points with trials) and scaled up to the full count: every point still sits in every
    /// kernel sum, so each term is the exact leave-one-out residual of its point, and a
    /// uniform sample makes the sum an unbiased estimate of the full loss (and gradient).
    pub(crate) fn subsampled(mut self, positions: &[usize]) -> Self {
        self.loss_scale = self.held_out.len() as f64 / positions.len().max(1) as f64;
        self.held_out = positions.iter().map(|&p| self.held_out[p]).collect();
        self
    }

    /// Population variance of every feature.
    pub(crate) fn variance(&self) -> &[f64] {
        &self.variance
    }

    /// The loss at `weights` and, if `gradient_features` is given, the gradient components of
    /// those features (the others are left at 0).
    pub(crate) fn evaluate(
        &self,
        weights: &[f64],
        gradient_features: Option<&[usize]>,
    ) -> (f64, Vec<f64>) {
        let active: Vec<usize> = (0..self.d).filter(|&k| weights[k] > 0.0).collect();
        let roots: Vec<f64> = active
            .iter()
            .map(|&k| coordinate_scale(weights[k]))
            .collect();
        let selected = gradient_features.unwrap_or(&[]);
        let q = selected.len();
        let gathered: Vec<f64> = if gradient_features.is_some() {
            (0..self.n)
                .flat_map(|i| selected.iter().map(move |&k| self.centered[i * self.d + k]))
                .collect()
        } else {
            Vec::new()
        };
        let wide = active.len() >= PRODUCT_DISTANCE_MIN_ACTIVE;
        // Direct distances read the active columns in scaled coordinates.
        let columns: Vec<Vec<f64>> = if wide {
            Vec::new()
        } else {
            active
                .iter()
                .zip(&roots)
                .map(|(&k, &r)| self.columns[k].iter().map(|x| r * x).collect())
                .collect()
        };
        let scaled = wide.then(|| {
            let rows: Vec<f64> = (0..self.n)
                .flat_map(|i| {
                    let roots = &roots;
                    active
                        .iter()
                        .zip(roots)
                        .map(move |(&k, r)| r * self.centered[i * self.d + k])
                })
                .collect();
            ScaledFeatures::new(rows, active.len(), self.n)
        });
        let context = BlockContext {
            problem: self,
            columns: &columns,
            scaled: scaled.as_ref(),
            gradient: gradient_features.map(|selected| GradientFeatures {
                selected,
                gathered: &gathered,
            }),
        };
        let blocks: Vec<BlockResult> = self
            .held_out
            .par_chunks(BLOCK_ROWS)
            .map(|rows| context.block(rows))
            .collect();
        let mut loss = 0.0;
        let mut gsum = vec![0.0; q];
        let mut colsum = vec![
            0.0;
            if gradient_features.is_some() {
                self.n
            } else {
                0
            }
        ];
        for block in &blocks {
            loss += block.loss;
            for (g, v) in gsum.iter_mut().zip(&block.grad) {
                *g += v;
            }
            for (c, v) in colsum.iter_mut().zip(&block.colsum) {
                *c += v;
            }
        }
        let mut grad = vec![0.0; self.d];
        if gradient_features.is_some() {
            let mut colterm = vec![0.0; q];
            for (row, &c) in gathered.chunks_exact(q.max(1)).zip(&colsum) {
                for (t, &x) in colterm.iter_mut().zip(row) {
                    *t += c * x * x;
                }
            }
            for ((&k, g), t) in selected.iter().zip(&gsum).zip(&colterm) {
                grad[k] = -0.5 * (g + t) * self.loss_scale;
            }
        }
        (loss * self.loss_scale, grad)
    }
}

/// The active features in scaled coordinates (`query::gaussian::coordinate_scale`), for distances
/// through a matrix product.
struct ScaledFeatures {
    /// Row-major n×a.
    rows: Vec<f64>,
    /// Row-major a×n (the transpose).
    columns: Vec<f64>,
    /// `‖z_i‖²` per point.
    norms: Vec<f64>,
    a: usize,
}

impl ScaledFeatures {
    fn new(rows: Vec<f64>, a: usize, n: usize) -> Self {
        let mut columns = vec![0.0; a * n];
        for (i, row) in rows.chunks_exact(a).enumerate() {
            for (k, &z) in row.iter().enumerate() {
                columns[k * n + i] = z;
            }
        }
        let norms = rows
            .chunks_exact(a)
            .map(|row| row.iter().map(|z| z * z).sum())
            .collect();
        Self {
            rows,
            columns,
            norms,
            a,
        }
    }

    /// Fills the rows of `kernel` (one per index in `rows`, n wide) with kernel values.
    fn kernel_block(&self, rows: &[usize], kernel: &mut [f64]) {
        let (a, n) = (self.a, self.norms.len());
        let block: Vec<f64> = rows
            .iter()
            .flat_map(|&i| self.rows[i * a..(i + 1) * a].iter().copied())
            .collect();
        matmul(rows.len(), a, n, &block, &self.columns, kernel);
        for (&i, krow) in rows.iter().zip(kernel.chunks_exact_mut(n)) {
            let qi = self.norms[i];
            for (k, &qj) in krow.iter_mut().zip(&self.norms) {
                *k = -(qi + qj - 2.0 * *k).max(0.0);
            }
            kernels_in_place(krow);
        }
    }
}

/// What one block of rows contributes.
struct BlockResult {
    loss: f64,
    grad: Vec<f64>,
    colsum: Vec<f64>,
}

/// The read-only state shared by the blocks of one evaluation.
struct BlockContext<'a> {
    problem: &'a LooProblem,
    /// The active features' centred columns in scaled coordinates (direct distances only).
    columns: &'a [Vec<f64>],
    /// The scaled features when distances come from a matrix product.
    scaled: Option<&'a ScaledFeatures>,
    /// The gradient's features, when a gradient is wanted.
    gradient: Option<GradientFeatures<'a>>,
}

/// The features whose gradient components one evaluation computes.
#[derive(Clone, Copy)]
struct GradientFeatures<'a> {
    /// Their indices.
    selected: &'a [usize],
    /// Their centred values, row-major n×q.
    gathered: &'a [f64],
}

impl GradientFeatures<'_> {
    /// Few enough features that `(M X)` is cheaper as dot products of each kernel row, while
    /// it is in cache, than as a matrix product over the whole block.
    fn direct(&self) -> bool {
        self.selected.len() <= DIRECT_PRODUCT_MAX_FEATURES
    }
}

impl BlockContext<'_> {
    fn block(&self, rows: &[usize]) -> BlockResult {
        let p = self.problem;
        let n = p.n;
        let q = self.gradient.map_or(0, |g| g.selected.len());
        // The rows of the block are all kept only when a matrix product reads them.
        // All the rows of the block are kept when a matrix product reads them, groups of
        // `DOT_ROWS` for the direct products (a short last group padded with zero rows).
        let direct = self
            .gradient
            .filter(|g| g.direct() && self.scaled.is_none());
        let keep_rows = self.scaled.is_some() || (self.gradient.is_some() && direct.is_none());
        let direct_columns: Vec<&[f64]> = direct.map_or(Vec::new(), |g| {
            g.selected.iter().map(|&k| &p.columns[k][..]).collect()
        });
        let mut m = vec![
            0.0;
            if keep_rows {
                rows.len() * n
            } else {
                DOT_ROWS * n
            }
        ];
        let mut group_product = vec![0.0; DOT_ROWS * q];
        let mut rowsum = vec![0.0; rows.len()];
        let mut colsum = vec![0.0; if self.gradient.is_some() { n } else { 0 }];
        let mut product = vec![0.0; rows.len() * q];
        let mut query = vec![0.0; self.columns.len()];
        let mut loss = 0.0;
        if let Some(scaled) = self.scaled {
            scaled.kernel_block(rows, &mut m);
        }
        for (r, &i) in rows.iter().enumerate() {
            let slot = if keep_rows { r } else { r % DOT_ROWS };
            let mrow = &mut m[slot * n..(slot + 1) * n];
            if self.scaled.is_none() {
                for (qk, column) in query.iter_mut().zip(self.columns) {
                    *qk = column[i];
                }
                kernel_row(self.columns, &query, mrow);
            }
            mrow[i] = 0.0;
            for &j in &p.group_mates[i] {
                mrow[j] = 0.0;
            }
            let (ks, ku) = weighted_sums(mrow, &p.successes, &p.failures);
            let alpha = p.prior.alpha + ks;
            let beta = p.prior.beta + ku;
            let t = alpha + beta;
            let (s_i, u_i) = (p.successes[i], p.failures[i]);
            let res = alpha / t - s_i / (s_i + u_i);
            loss += res * res;
            if self.gradient.is_some() {
                let c = 2.0 * res / (t * t);
                rowsum[r] = weight_row(mrow, &p.successes, &p.failures, c, alpha, beta);
                for (c, &v) in colsum.iter_mut().zip(mrow.iter()) {
                    *c += v;
                }
                let group_end = slot + 1 == DOT_ROWS || r + 1 == rows.len();
                if direct.is_some() && group_end {
                    m[(slot + 1) * n..].fill(0.0);
                    rows_dot_columns(&m, n, &direct_columns, &mut group_product);
                    let first = r - slot;
                    product[first * q..(r + 1) * q]
                        .copy_from_slice(&group_product[..(slot + 1) * q]);
                }
            }
        }
        let Some(features) = self.gradient else {
            return BlockResult {
                loss,
                grad: Vec::new(),
                colsum,
            };
        };
        let gathered = features.gathered;
        if direct.is_none() {
            matmul(rows.len(), n, q, &m, gathered, &mut product);
        }
        let mut grad = vec![0.0; q];
        for ((&i, prow), &r) in rows.iter().zip(product.chunks_exact(q.max(1))).zip(&rowsum) {
            let xrow = &gathered[i * q..(i + 1) * q];
            for ((g, &x), &pk) in grad.iter_mut().zip(xrow).zip(prow) {
                *g += r * x * x - 2.0 * x * pk;
            }
        }
        BlockResult { loss, grad, colsum }
    }
}
