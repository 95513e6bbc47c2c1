//! `afford reproduce`: the paper's experiment end to end (see [`afford_experiments::reproduce`]).

use anyhow::Result;
use std::path::PathBuf;

use crate::args::CatalogueArg;
use afford_experiments::io::print_json;
use afford_experiments::io::run_folder::timestamp;
use afford_experiments::reproduce::config::{DEFAULT_TOML, load};

/// Arguments of `afford reproduce`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A TOML file overriding the embedded default configuration key by key (see
    /// `--print-config`); unknown keys are refused.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// The run folder (default `runs/reproduce__<timestamp>`); it must not hold a run yet,
    /// unless `--resume`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Continue the interrupted run in `--out` (same configuration): the logged trials are
    /// replayed, the missing ones made, and every later step computed again.
    #[arg(long, requires = "out")]
    pub resume: bool,
    /// The run seed, overriding the configuration's `seed`.
    #[arg(long)]
    pub seed: Option<u64>,
    /// The catalogue file (`--catalogue`).
    #[command(flatten)]
    pub catalogue: CatalogueArg,
    /// Print the embedded default configuration, with every key documented, and exit.
    #[arg(long)]
    pub print_config: bool,
}

/// Runs `afford reproduce`.
pub fn run(args: Args) -> Result<()> {
    if args.print_config {
        return afford_experiments::io::print_text(DEFAULT_TOML);
    }
    let config = load(
        args.config.as_deref(),
        args.seed,
        args.catalogue.catalogue.as_deref(),
    )?;
    let dir = args
        .out
        .unwrap_or_else(|| PathBuf::from(format!("runs/reproduce__{}", timestamp())));
    let summary = afford_experiments::reproduce::run(&config, &dir, args.resume, true)?;
    print_json(&summary)
}
