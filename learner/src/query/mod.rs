//! The posterior-query path of the smoothed Beta: the Gaussian kernel as a power of two
//! ([`gaussian`], with the runtime CPU check), its sums over aligned blocks of training
//! points ([`sums`]), and above [`PRUNE_ABOVE`] points the pruned queries ([`pruned`]) that
//! sum the blocks left within reach as dot products about each block's centre
//! ([`centred_sums`]).

pub(crate) mod centred_sums;
pub(crate) mod gaussian;
pub(crate) mod pruned;
pub(crate) mod sums;

pub use gaussian::vector_path;
pub use pruned::PRUNE_ABOVE;
