//! `afford report`: rebuilds `aggregate.csv`, `summary.md` and the learning curves from the `metrics.csv` of one or more comparison folders, merging them when their configurations agree apart from seeds (see [`afford_experiments::compare::report`]).

use anyhow::Result;
use std::path::PathBuf;

use afford_experiments::compare::report::merge;
use afford_experiments::io::print_text;

/// Arguments of `afford report`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Comparison folders written by `afford compare` (each with config.toml and metrics.csv).
    #[arg(required = true, value_name = "DIR")]
    dirs: Vec<PathBuf>,
    /// Output folder. Default: the folder itself when one is given (its aggregate.csv,
    /// summary.md and figures are rebuilt), `runs/report__<timestamp>` for several.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

/// Runs `afford report`.
pub fn run(args: Args) -> Result<()> {
    print_text(&merge(&args.dirs, args.out.as_deref())?)
}
