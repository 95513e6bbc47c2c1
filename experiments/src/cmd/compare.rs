//! `afford compare` (placeholder until its issue lands).

/// Arguments of `afford compare`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `afford compare`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`afford compare` is not built yet")
}
