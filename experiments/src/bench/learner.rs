//! The `learner` section of `afford bench` (placeholder until its issue lands).

use super::Figure;

/// Measures the learner figures.
pub fn run() -> anyhow::Result<Vec<Figure>> {
    anyhow::bail!("the learner benchmarks are not built yet")
}
