//! The knowledge of afford: local visual descriptors and the smoothed Beta model.
//!
//! Invariant: this crate knows nothing about physics or rapier; it works on images as plain
//! arrays and on feature vectors as plain numbers.
//!
//! # The smoothed Beta learner (paper section III)
//! Every training point i carries S_i successes and U_i failures; a query x sees them through
//! the diagonal Gaussian kernel `K(x, x_i) = exp(−½ Σ_j w_j (x_j − x_ij)²)` and gets the
//! posterior `Beta(α0 + Σ K S_i, β0 + Σ K U_i)` ([`SmoothedBeta`]). A weight `w_j = 0` skips
//! feature j exactly, which is what makes a model with a dozen active features out of 151
//! cheap to query: only the active columns are stored per query path and touched.
//!
//! The weights are chosen by minimising the leave-one-out squared error of the posterior mean
//! ([`loo_loss_grad`]) over `w ≥ 0` ([`FitParams`]). The gradient of all d weights is one
//! n×n by n×d matrix product (a tuned GEMM), while the kernel itself is computed only over
//! the non-zero weights; the optimiser is a projected L-BFGS with an active set: its
//! projection pins useless features at exactly zero, their gradients are only recomputed to
//! check that they want to stay there, and so the cost of every later step falls with them.
//!
//! At scale: above [`LOO_SAMPLE_ABOVE`] points with trials a fit sums the loss over a seeded
//! sample of held-out points ([`LooSample`]), and above [`PRUNE_ABOVE`] points posterior
//! queries skip blocks of points out of the kernel's reach with a bounded neglected mass
//! (`query::pruned`) and sum the rest as dot products about each block's centre through
//! a power of two without a table (`query::centred_sums`); below both, every result has the bits it
//! had before.
//!
//! Determinism: all parallel work is split into fixed blocks reduced in a fixed order, and
//! every random start comes from a given seed, so results do not depend on the thread count.
//! Coordinates are scaled by `√(8 log2(e) w)`, so that the kernel is a power of two,
//! `2^(−‖q − z‖²/16)`, computed branch-free by a 16-entry table and a degree-6 polynomial
//! (`query::gaussian`: on AVX-512 when the CPU has it, otherwise in portable code of the same bits; libm's
//! `exp` does not vectorise), accurate to a few ulps; this differs from the textbook sum only
//! by rounding. Queries sum squared differences over training points centred at the first one
//! (a subtraction and a multiply-add per feature, accurate wherever the points lie), serve
//! blocks of 16 queries from each cached, aligned block of training points, and never store
//! kernel values. Sums over points run in fixed lanes (a single running sum would cost one
//! dependent addition per point).

//!
//! # Example
//! Fit the bandwidths on 200 synthetic points of which three features matter, then ask for the
//! posterior at a new point:
//! ```
//! use afford_learner::FitParams;
//! use afford_learner::synthetic::three_feature;
//!
//! let data = three_feature(200, 6, 1);
//! let fit = FitParams::default().restarts(2).fit(&data)?;
//! let posterior = fit.model.posterior(&[0.5, -0.2, 0.1, 0.0, 1.0, -1.0]);
//! assert!(posterior.mean() > 0.0 && posterior.mean() < 1.0);
//! assert!(posterior.quantile(0.05) <= posterior.mean());
//! # Ok::<(), afford_learner::LearnerError>(())
//! ```

#![warn(missing_docs)]

mod bayes_logistic;
mod dataset;
mod error;
pub mod features;
mod fit;
mod lbfgsb;
mod learned;
mod loo;
mod loo_kernel;
mod loo_sample;
mod model;
mod posterior;
mod query;
pub mod synthetic;

pub use bayes_logistic::{BayesLogistic, BayesLogisticParams, PriorPrecision};
pub use dataset::{Dataset, Prior, Standardizer};
pub use error::{LearnerError, MAX_MAGNITUDE, Result};
pub use fit::{
    ACTIVE_THRESHOLD, Fit, FitParams, MAX_ITER, MAX_MEMORY, MAX_RESTARTS, StartReport, Stop,
};
pub use learned::{Model, ModelKind};
pub use loo::{loo_loss, loo_loss_grad, loo_loss_grad_in_groups, loo_loss_grad_sampled};
pub use loo_sample::{DEFAULT_LOO_SAMPLE, LOO_SAMPLE_ABOVE, LooSample, LooSampleUsed};
pub use model::SmoothedBeta;
pub use posterior::Posterior;
pub use query::{PRUNE_ABOVE, vector_path};
