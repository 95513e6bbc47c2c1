//! `afford features` (placeholder until its issue lands).

/// Arguments of `afford features`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `afford features`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`afford features` is not built yet")
}
