//! `afford render` (placeholder until its issue lands).

/// Arguments of `afford render`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `afford render`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`afford render` is not built yet")
}
