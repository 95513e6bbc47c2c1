//! The knowledge of afford: local visual descriptors and the smoothed Beta model.
//!
//! Invariant: this crate knows nothing about physics or rapier; it works on images as plain
//! arrays and on feature vectors as plain numbers.

#![warn(missing_docs)]

pub mod features;
pub mod posterior;

pub use posterior::Posterior;
