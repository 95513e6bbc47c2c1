//! The `reproduce` section of `afford bench` (placeholder until its issue lands).

use super::Figure;

/// Measures the reproduce figures.
pub fn run() -> anyhow::Result<Vec<Figure>> {
    anyhow::bail!("the reproduce benchmarks are not built yet")
}
