//! The errors of the learner: bad data, bad parameters, bad model files.

use thiserror::Error;

/// Everything that can go wrong when building, querying or fitting a smoothed Beta model.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum LearnerError {
    /// A vector has the wrong number of entries.
    #[error("{what}: expected {expected} values, found {found}")]
    WrongLength {
        /// What was being checked (for example "feature row").
        what: &'static str,
        /// The expected length.
        expected: usize,
        /// The length found.
        found: usize,
    },
    /// A value is NaN, infinite, or beyond ±[`MAX_MAGNITUDE`].
    #[error("{what} {index}: value {value:e} is not finite or beyond ±1e100")]
    NotFinite {
        /// What was being checked.
        what: &'static str,
        /// Position of the bad value.
        index: usize,
        /// The bad value.
        value: f64,
    },
    /// A success or failure count is negative.
    #[error("{what} {value} at row {row} is negative")]
    NegativeCount {
        /// "successes" or "failures".
        what: &'static str,
        /// The row of the dataset.
        row: usize,
        /// The bad count.
        value: f64,
    },
    /// A kernel weight is negative, not finite, or above [`MAX_MAGNITUDE`].
    #[error("weight {index} is {value:e}; weights must be in [0, 1e100]")]
    BadWeight {
        /// The feature index.
        index: usize,
        /// The bad weight.
        value: f64,
    },
    /// The prior's shapes are not both positive and finite.
    #[error("prior Beta({alpha}, {beta}) is invalid; both shapes must be positive and finite")]
    BadPrior {
        /// First shape.
        alpha: f64,
        /// Second shape.
        beta: f64,
    },
    /// A dataset has no features.
    #[error("a dataset needs at least one feature")]
    NoFeatures,
    /// The data cannot support the requested operation.
    #[error("{0}")]
    NotEnoughData(String),
    /// A parameter is out of its documented range.
    #[error("invalid parameter {name}: {problem}")]
    BadParameter {
        /// The parameter's name.
        name: &'static str,
        /// What is wrong with it.
        problem: String,
    },
}

/// Shorthand for results of this crate.
pub type Result<T, E = LearnerError> = std::result::Result<T, E>;

/// Checks that every value of `values` is finite, naming the first bad one.
/// The largest magnitude of a feature value, a count and a kernel weight. With all three
/// bounded so, every weighted squared distance (at most 151 · 1e100 · (2e100)²) and every
/// kernel sum stays finite, so no value overflows into a wrong posterior.
pub const MAX_MAGNITUDE: f64 = 1e100;

/// Checks that every value is finite and within ±[`MAX_MAGNITUDE`].
pub(crate) fn check_finite(what: &'static str, values: &[f64]) -> Result<()> {
    match values
        .iter()
        .position(|v| !(v.is_finite() && v.abs() <= MAX_MAGNITUDE))
    {
        Some(index) => Err(LearnerError::NotFinite {
            what,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

/// Checks that `values` has `expected` entries.
pub(crate) fn check_len(what: &'static str, values: &[f64], expected: usize) -> Result<()> {
    if values.len() == expected {
        Ok(())
    } else {
        Err(LearnerError::WrongLength {
            what,
            expected,
            found: values.len(),
        })
    }
}
