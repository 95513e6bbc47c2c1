//! The error type of the world: bad configuration, unknown objects, actions outside the space.

use thiserror::Error;

/// Everything that can go wrong when building or driving a [`crate::GraspEnv`].
#[derive(Debug, Error, Clone, PartialEq)]
pub enum EnvError {
    /// An object name that is not in the catalogue.
    #[error("unknown object `{name}`; known objects: {known}")]
    UnknownObject {
        /// The name asked for.
        name: String,
        /// The catalogue's names, comma separated.
        known: String,
    },
    /// A catalogue file that cannot be read as a catalogue: bad TOML, an unknown or missing key,
    /// or a value outside its range.
    #[error("invalid catalogue {origin}: {problem}")]
    InvalidCatalogue {
        /// The file, for example `builtin.toml`.
        origin: String,
        /// What is wrong, with the line and column when the TOML parser knows them.
        problem: String,
    },
    /// A mesh file that cannot be a part: missing, empty, unparsable, non-finite, degenerate,
    /// open, without volume, or of a size outside 1-50 cm.
    #[error("invalid mesh {file}{}: {problem}", line.map(|l| format!(":{l}")).unwrap_or_default())]
    InvalidMesh {
        /// The mesh file, as the catalogue resolved it.
        file: String,
        /// The line of the file, where the parser knows it.
        line: Option<usize>,
        /// What is wrong.
        problem: String,
    },
    /// A configuration value outside its allowed range.
    #[error("invalid configuration: {field} = {value}: {problem}")]
    InvalidConfig {
        /// Dotted name of the field, as in `ENV.toml` (for example `hand.closing_force`).
        field: String,
        /// The offending value, printed.
        value: String,
        /// What is required of it.
        problem: String,
    },
    /// An action whose pixel is outside the image.
    #[error("pixel [{u}, {v}] is outside the {width}x{height} image (u < {width}, v < {height})")]
    ActionOutOfSpace {
        /// Column asked for.
        u: u32,
        /// Row asked for.
        v: u32,
        /// Image width.
        width: u32,
        /// Image height.
        height: u32,
    },
    /// `step` called after the episode ended, without a `reset`.
    #[error("the episode is over: call reset before step")]
    NeedsReset,
    /// A parameter of a call outside its range (for example zero Monte-Carlo samples).
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
    /// `check_env` found a violation of the gym contract.
    #[error("check_env: {0}")]
    CheckFailed(String),
}

impl EnvError {
    /// An [`EnvError::InvalidConfig`] for `field` holding `value`.
    pub(crate) fn config(field: &str, value: impl std::fmt::Display, problem: &str) -> Self {
        Self::InvalidConfig {
            field: field.to_string(),
            value: value.to_string(),
            problem: problem.to_string(),
        }
    }
}

/// `x` as a person reads it in a message: plain, or in exponent form where plain would run to
/// many digits (`1e300` is `1e300`, not 301 digits; `1e-300` is `1e-300`).
pub fn readable(x: f64) -> String {
    let magnitude = x.abs();
    if magnitude != 0.0 && !(1e-6..1e16).contains(&magnitude) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}
