//! `afford reproduce` (placeholder until its issue lands).

/// Arguments of `afford reproduce`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `afford reproduce`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`afford reproduce` is not built yet")
}
