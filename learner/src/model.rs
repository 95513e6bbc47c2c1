//! The smoothed Beta model: training trials, kernel weights, prior, and fast posterior queries.

use std::ops::Range;
use std::sync::OnceLock;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::dataset::{Dataset, Prior, Standardizer};
use crate::error::{LearnerError, Result};
use crate::loo::check_weights;
use crate::loo_sample::LooSampleUsed;
use crate::posterior::Posterior;
use crate::query::gaussian::coordinate_scale;
use crate::query::pruned::{PRUNE_ABOVE, PrunedPoints};
use crate::query::sums::{ScaledPoints, kernel_sums};

/// Queries per parallel work item of [`SmoothedBeta::posteriors`], all served by each block of
/// training points while it is in cache.
const QUERY_BLOCK: usize = 16;

/// Queries per parallel work item above [`PRUNE_ABOVE`] points: the points no longer fit the
/// L2 cache, so each pass over them serves more queries.
const PRUNED_QUERY_BLOCK: usize = 128;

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
    /// The coordinate scale `√(8 log2(e) w)` of each active feature, w in raw units
    /// (`w_j / std_j²` when standardised): see [`coordinate_scale`].
    roots: Vec<f64>,
    /// The raw values of the active features of the first training point (zeros without
    /// points): distances do not depend on the centre, which keeps the scaled coordinates
    /// (and their rounding) small when raw features sit far from zero, and the one point
    /// always present keeps [`SmoothedBeta::add`] equal to a rebuild.
    centre: Vec<f64>,
    /// The training points centred and scaled by the roots, over the active features.
    points: ScaledPoints,
    /// The same points ordered for pruning, built at the first query of a model of more than
    /// [`PRUNE_ABOVE`] points (and again after [`SmoothedBeta::add`]).
    pruned: OnceLock<PrunedPoints>,
    /// The names of the descriptor channels the features come from, in order; empty when not
    /// recorded (the saturation channel alone). A label the learner keeps and does not read.
    channels: Vec<String>,
    /// The held-out sample of the fit that chose the weights, when it was not exact; a
    /// record the learner keeps and does not read.
    loo_sample: Option<LooSampleUsed>,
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
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    channels: Vec<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    loo_sample: Option<LooSampleUsed>,
}

impl From<SmoothedBeta> for ModelFile {
    fn from(model: SmoothedBeta) -> Self {
        Self {
            format: MODEL_FORMAT.to_string(),
            prior: model.prior,
            weights: model.weights,
            standardizer: model.standardizer,
            data: model.data,
            channels: model.channels,
            loo_sample: model.loo_sample,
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
        Ok(
            Self::new(file.data, file.weights, file.prior, file.standardizer)?
                .with_channels(file.channels)
                .with_loo_sample(file.loo_sample),
        )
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
                (raw > 0.0).then_some((j, coordinate_scale(raw)))
            })
            .unzip();
        let centre = match data.x.chunks_exact(data.d).next() {
            Some(first) => active.iter().map(|&j| first[j]).collect(),
            None => vec![0.0; active.len()],
        };
        let mut model = Self {
            data,
            weights,
            prior,
            standardizer,
            points: ScaledPoints::empty(active.len()),
            pruned: OnceLock::new(),
            active,
            roots,
            centre,
            channels: Vec::new(),
            loo_sample: None,
        };
        let mut z = vec![0.0; model.active.len()];
        for i in 0..model.n() {
            model.scale_raw(model.data.row(i), &mut z);
            model
                .points
                .push(&z, model.data.successes[i], model.data.failures[i]);
        }
        Ok(model)
    }

    /// The posterior at one raw query of d features.
    ///
    /// # Panics
    /// If `x_raw.len() != d` (a caller bug, like indexing out of bounds).
    pub fn posterior(&self, x_raw: &[f64]) -> Posterior {
        assert_eq!(x_raw.len(), self.d(), "query length must equal d");
        self.block_posteriors(0..1, &|_, z| self.scale_raw(x_raw, z))[0]
    }

    /// The posteriors of m raw queries (row-major m×d); only the active features are read.
    ///
    /// # Panics
    /// If `xs_raw.len()` is not a multiple of d.
    pub fn posteriors(&self, xs_raw: &[f64]) -> Vec<Posterior> {
        let d = self.d();
        assert_eq!(xs_raw.len() % d, 0, "queries must be m rows of d values");
        self.posteriors_of(xs_raw.len() / d, |q, z| {
            self.scale_raw(&xs_raw[q * d..(q + 1) * d], z)
        })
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
        self.block_posteriors(0..1, &|_, z| self.scale_active(x_active_raw, z))[0]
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
        self.posteriors_of(m, |q, z| self.scale_active(&xs[q * a..(q + 1) * a], z))
    }

    /// The posteriors of queries 0..m, in parallel over fixed blocks; `scale_row(q, z)` writes
    /// query q in scaled active coordinates to z (each block reads only its own rows).
    fn posteriors_of(
        &self,
        m: usize,
        scale_row: impl Fn(usize, &mut [f64]) + Sync,
    ) -> Vec<Posterior> {
        let size = if self.prunes() {
            PRUNED_QUERY_BLOCK
        } else {
            QUERY_BLOCK
        };
        (0..m.div_ceil(size))
            .into_par_iter()
            .flat_map_iter(|b| self.block_posteriors(b * size..((b + 1) * size).min(m), &scale_row))
            .collect()
    }

    /// The posteriors of the queries `rows`, scaled by `scale_row` as in
    /// [`SmoothedBeta::posteriors_of`].
    fn block_posteriors(
        &self,
        rows: Range<usize>,
        scale_row: &impl Fn(usize, &mut [f64]),
    ) -> Vec<Posterior> {
        let a = self.active.len();
        let mut scaled = vec![0.0; rows.len() * a];
        if a > 0 {
            for (z, q) in scaled.chunks_exact_mut(a).zip(rows.clone()) {
                scale_row(q, z);
            }
        }
        let mut sums = vec![(0.0, 0.0); rows.len()];
        match self.pruned_points() {
            Some(pruned) => pruned.kernel_sums(&scaled, &mut sums),
            None => kernel_sums(&self.points, &scaled, &mut sums),
        }
        sums.iter()
            .map(|&(ks, ku)| Posterior::new(self.prior.alpha + ks, self.prior.beta + ku))
            .collect()
    }

    /// Whether posterior queries prune: the model has more than [`PRUNE_ABOVE`] points.
    fn prunes(&self) -> bool {
        self.n() > PRUNE_ABOVE
    }

    /// The pruning order of the points, for a model of more than [`PRUNE_ABOVE`] points.
    fn pruned_points(&self) -> Option<&PrunedPoints> {
        self.prunes().then(|| {
            self.pruned.get_or_init(|| {
                let a = self.active.len();
                let mut rows = vec![0.0; self.n() * a];
                if a > 0 {
                    for (i, z) in rows.chunks_exact_mut(a).enumerate() {
                        self.scale_raw(self.data.row(i), z);
                    }
                }
                let data = &self.data;
                PrunedPoints::new(&rows, a, &data.successes, &data.failures, self.prior)
            })
        })
    }

    /// The fraction of (query, training point) pairs that the posteriors of `xs` (queries
    /// given as active-feature values, as for [`SmoothedBeta::posteriors_active`]) skip as out
    /// of the kernel's reach: 0 up to [`PRUNE_ABOVE`] points (the `pruned` module bounds what
    /// they neglect: at most 0.9e-9 of each query's α and β, 1e-9 with the kernels' rounding).
    ///
    /// # Panics
    /// If the length is not a multiple of the number of active features.
    pub fn pruned_fraction(&self, xs: &[f64]) -> f64 {
        let a = self.active.len();
        let m = xs.len().checked_div(a).unwrap_or(0);
        assert_eq!(m * a, xs.len(), "queries must be m rows of |active| values");
        let Some(pruned) = self.pruned_points() else {
            return 0.0;
        };
        let mut scaled = vec![0.0; m * a];
        for (z, x) in scaled
            .chunks_exact_mut(a.max(1))
            .zip(xs.chunks_exact(a.max(1)))
        {
            self.scale_active(x, z);
        }
        pruned.skipped_pairs(&scaled) as f64 / (m * self.n()).max(1) as f64
    }

    /// `out_k = root_k (x_k − centre_k)` for the active-feature values `x_active_raw`.
    fn scale_active(&self, x_active_raw: &[f64], out: &mut [f64]) {
        for (((o, &x), &c), &root) in out
            .iter_mut()
            .zip(x_active_raw)
            .zip(&self.centre)
            .zip(&self.roots)
        {
            *o = root * (x - c);
        }
    }

    /// [`SmoothedBeta::scale_active`] of the active features of a raw row of d values.
    fn scale_raw(&self, x_raw: &[f64], out: &mut [f64]) {
        for (((o, &j), &c), &root) in out
            .iter_mut()
            .zip(&self.active)
            .zip(&self.centre)
            .zip(&self.roots)
        {
            *o = root * (x_raw[j] - c);
        }
    }

    /// Adds one trial outcome at raw features `x_raw` (O(d) amortised; the weights stay).
    pub fn add(&mut self, x_raw: &[f64], successes: f64, failures: f64) -> Result<()> {
        self.data.push(x_raw, successes, failures)?;
        if self.points.len() == 0 {
            self.centre = self.active.iter().map(|&j| x_raw[j]).collect();
        }
        let mut z = vec![0.0; self.active.len()];
        self.scale_raw(x_raw, &mut z);
        self.points.push(&z, successes, failures);
        self.pruned = OnceLock::new();
        Ok(())
    }

    /// The kernel weights (z-score units when standardised).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The same model labelled with the descriptor channels its features come from
    /// (`model.json` records them; empty: the saturation channel alone).
    pub fn with_channels(mut self, channels: Vec<String>) -> Self {
        self.channels = channels;
        self
    }

    /// The same model recording the held-out sample of the fit that chose its weights.
    pub fn with_loo_sample(mut self, loo_sample: Option<LooSampleUsed>) -> Self {
        self.loo_sample = loo_sample;
        self
    }

    /// The held-out sample of the fit that chose the weights, if it was not exact.
    pub fn loo_sample(&self) -> Option<LooSampleUsed> {
        self.loo_sample
    }

    /// The descriptor channels recorded with the model (empty when none were).
    pub fn channels(&self) -> &[String] {
        &self.channels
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
