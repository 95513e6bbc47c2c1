//! `afford explore` (placeholder until its issue lands).

/// Arguments of `afford explore`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `afford explore`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`afford explore` is not built yet")
}
