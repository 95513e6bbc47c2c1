//! `afford map` (placeholder until its issue lands).

/// Arguments of `afford map`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `afford map`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`afford map` is not built yet")
}
