//! `afford truth` (placeholder until its issue lands).

/// Arguments of `afford truth`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `afford truth`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`afford truth` is not built yet")
}
