//! The configuration of `afford compare`: strategies, seeds, trials, checkpoints, batteries, analysis, and the explorer's own settings.
//!
//! The embedded default ([`DEFAULT_TOML`], printed by `afford compare --print-config`) documents
//! every key and runs without any file. A file given with `--config` overrides the default key
//! by key (a missing key keeps its default); command-line flags override both.

mod checks;
mod resolution;
mod schema;
#[cfg(test)]
mod tests;

pub(crate) use checks::refused;
pub use resolution::{Comparison, Origin, Overrides, World, resolve, resolve_source};
pub use schema::{
    AnalysisConfig, CompareConfig, CurveStatistic, ExploreSettings, MAX_SEEDS, MAX_TRIALS,
    StrategyEntry,
};

/// The embedded, commented default configuration.
pub const DEFAULT_TOML: &str = include_str!("../default.toml");
