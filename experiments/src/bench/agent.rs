//! The `agent` section of `afford bench` (placeholder until its issue lands).

use super::Figure;

/// Measures the agent figures.
pub fn run() -> anyhow::Result<Vec<Figure>> {
    anyhow::bail!("the agent benchmarks are not built yet")
}
