//! The errors of the agent: bad parameters, unknown names, a world that failed, a log that does
//! not match its run.

use thiserror::Error;

/// Everything that can go wrong while configuring or running an explorer.
#[derive(Debug, Error)]
pub enum AgentError {
    /// A strategy name that is not one of [`crate::acquisition::StrategySpec::KNOWN`].
    #[error("unknown strategy '{name}'; known strategies: {known}")]
    UnknownStrategy {
        /// The name asked for.
        name: String,
        /// The known names, comma-separated.
        known: String,
    },
    /// A parameter is out of its documented range.
    #[error("invalid parameter {name}: {problem}")]
    BadParameter {
        /// The parameter's name (a config key).
        name: &'static str,
        /// What is wrong with it.
        problem: String,
    },
    /// A descriptor channel that is not one of [`crate::perception::Channel::ALL`].
    #[error("unknown channel '{name}'; known channels: {known}")]
    UnknownChannel {
        /// The name asked for.
        name: String,
        /// The known names, comma-separated.
        known: String,
    },
    /// The depth channel was asked of an image without a depth image and camera.
    #[error("the depth channel needs a depth image and its camera")]
    NoDepth,
    /// A strategy was asked to choose among no candidates.
    #[error("no candidates to choose from")]
    NoCandidates,
    /// The simulator refused an action or a configuration. Its message is part of this one, so
    /// it is not also the error's source (a chain printed whole would say it twice).
    #[error("world: {0}")]
    Env(afford_env::EnvError),
    /// The image could not be described (wrong size, pixel outside it, unknown feature); the
    /// message is the learner's, so a command describing an image file reads as before.
    #[error(transparent)]
    Perception(#[from] afford_learner::features::FeatureError),
    /// The synthetic world was asked for a pixel or feature it does not have.
    #[error("world: {0}")]
    World(String),
    /// The learner refused data or parameters (its message part of this one, as the world's).
    #[error("learner: {0}")]
    Learner(afford_learner::LearnerError),
    /// A logged trial does not belong at this point of this run.
    #[error("trial log does not match this run at trial {trial}: {problem}")]
    LogMismatch {
        /// The trial index where the mismatch was found.
        trial: usize,
        /// What differs.
        problem: String,
    },
}

impl From<afford_env::EnvError> for AgentError {
    fn from(error: afford_env::EnvError) -> Self {
        Self::Env(error)
    }
}

impl From<afford_learner::LearnerError> for AgentError {
    fn from(error: afford_learner::LearnerError) -> Self {
        Self::Learner(error)
    }
}

/// Shorthand for results of this crate.
pub type Result<T, E = AgentError> = std::result::Result<T, E>;

/// `x` as a person reads it: plain, or in exponent form where plain would run to many digits
/// (`f64::MAX` is `1.7976931348623157e308`, not 309 digits).
fn readable(x: f64) -> String {
    let magnitude = x.abs();
    if magnitude != 0.0 && !(1e-6..1e16).contains(&magnitude) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Checks that a parameter is finite and within `[lo, hi]`.
pub(crate) fn check_range(name: &'static str, value: f64, lo: f64, hi: f64) -> Result<()> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(AgentError::BadParameter {
            name,
            problem: format!(
                "{} is not a finite number in [{}, {}]",
                readable(value),
                readable(lo),
                readable(hi)
            ),
        })
    }
}
