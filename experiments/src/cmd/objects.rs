//! `afford objects` (placeholder until its issue lands).

/// Arguments of `afford objects`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `afford objects`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`afford objects` is not built yet")
}
