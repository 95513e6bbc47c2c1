//! `afford report` (placeholder until its issue lands).

/// Arguments of `afford report`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `afford report`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`afford report` is not built yet")
}
