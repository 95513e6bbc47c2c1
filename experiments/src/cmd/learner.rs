//! `afford learner` (placeholder until its issue lands).

/// Arguments of `afford learner`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `afford learner`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`afford learner` is not built yet")
}
