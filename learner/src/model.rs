//! The smoothed Beta model: training trials, kernel weights, prior, and fast posterior queries.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::dataset::{Dataset, Prior, Standardizer};
use crate::error::{LearnerError, Result};
use crate::kernel::kernel_row;
use crate::loo::check_weights;
use crate::posterior::Posterior;

/// Queries per parallel work item of [`SmoothedBeta::posteriors`].
const QUERY_BLOCK: usize = 64;

/// The name and version written into every model file.
const MODEL_FORMAT: &str = "afford-smoothed-beta/1";

/// A fitted smoothed Beta model: `Beta(α0 + Σ K S_i, β0 + Σ K U_i)` at every query, with the
/// diagonal Gaussian kernel `K(x, y) = exp(−½ Σ w_j (x_j − y_j)²)`.
///
/// The training data are kept raw. With a [`Standardizer`] the weights apply to z-scores, so
/// the kernel in raw units uses `w_j / std_j²` (features of zero spread are skipped); callers
/// always pass raw features. Serialises to the `model.json` format (prior, weights,
/// standardizer, data); loading checks everything and rebuilds the query caches.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "ModelFile", into = "ModelFile")]
pub struct SmoothedBeta {
    data: Dataset,
    weights: Vec<f64>,
    prior: Prior,
    standardizer: Option<Standardizer>,
    /// Features with `w_j > 0` (and nonzero spread when standardised), increasing.
    active: Vec<usize>,
    /// `√w` in raw units of each active feature (`w_j / std_j²` when standardised).
    roots: Vec<f64>,
    /// The raw training values of each active feature times its root, one column each.
    columns: Vec<Vec<f64>>,
}

/// The serialised form of [`SmoothedBeta`].
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    format: String,
    prior: Prior,
    weights: Vec<f64>,
    standardizer: Option<Standardizer>,
    data: Dataset,
}

impl From<SmoothedBeta> for ModelFile {
    fn from(model: SmoothedBeta) -> Self {
        Self {
            format: MODEL_FORMAT.to_string(),
            prior: model.prior,
            weights: model.weights,
            standardizer: model.standardizer,
            data: model.data,
        }
    }
}

impl TryFrom<ModelFile> for SmoothedBeta {
    type Error = LearnerError;

    fn try_from(file: ModelFile) -> Result<Self> {
        if file.format != MODEL_FORMAT {
            return Err(LearnerError::BadParameter {
                name: "format",
                problem: format!("expected \"{MODEL_FORMAT}\", found \"{}\"", file.format),
            });
        }
        Self::new(file.data, file.weights, file.prior, file.standardizer)
    }
}

impl SmoothedBeta {
    /// A model over raw `data` with kernel `weights` (in z-score units when `standardizer` is
    /// given, raw units otherwise) and `prior`; everything is checked.
    pub fn new(
        data: Dataset,
        weights: Vec<f64>,
        prior: Prior,
        standardizer: Option<Standardizer>,
    ) -> Result<Self> {
        data.check()?;
        prior.check()?;
        check_weights(&weights, data.d)?;
        if let Some(z) = &standardizer {
            z.check(data.d)?;
        }
        let (active, roots): (Vec<usize>, Vec<f64>) = weights
            .iter()
            .enumerate()
            .filter_map(|(j, &w)| {
                let raw = match &standardizer {
                    Some(z) if z.std[j] > 0.0 => w / (z.std[j] * z.std[j]),
                    Some(_) => 0.0,
                    None => w,
                };
                (raw > 0.0).then_some((j, raw.sqrt()))
            })
            .unzip();
        let columns = active
            .iter()
            .zip(&roots)
            .map(|(&j, &root)| {
                data.x
                    .chunks_exact(data.d)
                    .map(|row| root * row[j])
                    .collect()
            })
            .collect();
        Ok(Self {
            data,
            weights,
            prior,
            standardizer,
            active,
            roots,
            columns,
        })
    }

    /// The posterior at one raw query of d features.
    ///
    /// # Panics
    /// If `x_raw.len() != d` (a caller bug, like indexing out of bounds).
    pub fn posterior(&self, x_raw: &[f64]) -> Posterior {
        assert_eq!(x_raw.len(), self.d(), "query length must equal d");
        let active: Vec<f64> = self.active.iter().map(|&j| x_raw[j]).collect();
        self.posterior_active(&active)
    }

    /// The posteriors of m raw queries (row-major m×d); only the active features are read.
    ///
    /// # Panics
    /// If `xs_raw.len()` is not a multiple of d.
    pub fn posteriors(&self, xs_raw: &[f64]) -> Vec<Posterior> {
        let d = self.d();
        assert_eq!(xs_raw.len() % d, 0, "queries must be m rows of d values");
        let active: Vec<f64> = xs_raw
            .chunks_exact(d)
            .flat_map(|row| self.active.iter().map(move |&j| row[j]))
            .collect();
        self.posteriors_of(&active, xs_raw.len() / d)
    }

    /// The active features: `w_j > 0` (and nonzero spread when standardised), increasing.
    pub fn active_features(&self) -> Vec<usize> {
        self.active.clone()
    }

    /// The posterior at a query given only the raw values of the active features, in
    /// [`SmoothedBeta::active_features`] order (so a caller computes just those descriptors).
    ///
    /// # Panics
    /// If the length differs from the number of active features.
    pub fn posterior_active(&self, x_active_raw: &[f64]) -> Posterior {
        assert_eq!(
            x_active_raw.len(),
            self.active.len(),
            "query length must equal the number of active features"
        );
        let mut row = vec![0.0; self.n()];
        let mut scaled = vec![0.0; self.active.len()];
        self.posterior_into(x_active_raw, &mut scaled, &mut row)
    }

    /// The posteriors of m queries given as active-feature values (row-major m×|active|).
    ///
    /// When no feature is active the slice is empty whatever m is, so this returns no
    /// posteriors; use [`SmoothedBeta::posteriors`] or [`SmoothedBeta::posterior_active`] then.
    ///
    /// # Panics
    /// If the length is not a multiple of the number of active features.
    pub fn posteriors_active(&self, xs: &[f64]) -> Vec<Posterior> {
        let a = self.active.len();
        let m = xs.len().checked_div(a).unwrap_or(0);
        assert_eq!(m * a, xs.len(), "queries must be m rows of |active| values");
        self.posteriors_of(xs, m)
    }

    /// The posteriors of `m` active-feature queries, in parallel over fixed blocks.
    fn posteriors_of(&self, xs: &[f64], m: usize) -> Vec<Posterior> {
        let a = self.active.len();
        (0..m.div_ceil(QUERY_BLOCK))
            .into_par_iter()
            .flat_map_iter(|b| {
                let mut row = vec![0.0; self.n()];
                let mut scaled = vec![0.0; a];
                let end = ((b + 1) * QUERY_BLOCK).min(m);
                (b * QUERY_BLOCK..end)
                    .map(|q| self.posterior_into(&xs[q * a..(q + 1) * a], &mut scaled, &mut row))
                    .collect::<Vec<_>>()
            })
            .collect()
    }

    /// The posterior at one active-feature query, using `scaled` (length |active|) and `row`
    /// (length n) as scratch.
    fn posterior_into(&self, query: &[f64], scaled: &mut [f64], row: &mut [f64]) -> Posterior {
        for ((s, &q), &root) in scaled.iter_mut().zip(query).zip(&self.roots) {
            *s = root * q;
        }
        kernel_row(&self.columns, scaled, row);
        let (mut ks, mut ku) = (0.0, 0.0);
        for ((&k, &s), &u) in row
            .iter()
            .zip(&self.data.successes)
            .zip(&self.data.failures)
        {
            ks += k * s;
            ku += k * u;
        }
        Posterior::new(self.prior.alpha + ks, self.prior.beta + ku)
    }

    /// Adds one trial outcome at raw features `x_raw` (O(d) amortised; the weights stay).
    pub fn add(&mut self, x_raw: &[f64], successes: f64, failures: f64) -> Result<()> {
        self.data.push(x_raw, successes, failures)?;
        for ((column, &j), &root) in self.columns.iter_mut().zip(&self.active).zip(&self.roots) {
            column.push(root * x_raw[j]);
        }
        Ok(())
    }

    /// The kernel weights (z-score units when standardised).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The prior.
    pub fn prior(&self) -> Prior {
        self.prior
    }

    /// The raw training data.
    pub fn data(&self) -> &Dataset {
        &self.data
    }

    /// The z-scoring applied before the kernel, if any.
    pub fn standardizer(&self) -> Option<&Standardizer> {
        self.standardizer.as_ref()
    }

    /// Number of training points.
    pub fn n(&self) -> usize {
        self.data.n()
    }

    /// Number of features.
    pub fn d(&self) -> usize {
        self.data.d
    }
}
