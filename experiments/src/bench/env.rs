//! The `env` section of `afford bench` (placeholder until its issue lands).

use super::Figure;

/// Measures the env figures.
pub fn run() -> anyhow::Result<Vec<Figure>> {
    anyhow::bail!("the env benchmarks are not built yet")
}
