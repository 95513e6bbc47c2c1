//! The `features` section of `afford bench` (placeholder until its issue lands).

use super::Figure;

/// Measures the features figures.
pub fn run() -> anyhow::Result<Vec<Figure>> {
    anyhow::bail!("the features benchmarks are not built yet")
}
