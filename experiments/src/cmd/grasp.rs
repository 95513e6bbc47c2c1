//! `afford grasp` (placeholder until its issue lands).

/// Arguments of `afford grasp`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs `afford grasp`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`afford grasp` is not built yet")
}
