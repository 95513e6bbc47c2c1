//! `afford sinus` (placeholder until its issue lands).

/// Arguments of `afford sinus`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `afford sinus`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`afford sinus` is not built yet")
}
