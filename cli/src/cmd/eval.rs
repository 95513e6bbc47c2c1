//! `afford eval`: a model's metrics on every battery of a comparison's configuration, as a comparison records them (see [`afford_experiments::compare::export`]).

use anyhow::Result;
use std::path::PathBuf;

use afford_experiments::compare::config::{Overrides, resolve};
use afford_experiments::compare::export;
use afford_experiments::io::{print_json, read_model};

/// Arguments of `afford eval`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A fitted model of either family (`model.json` of a run folder, or of `afford learner
    /// fit`). A run's `model.json` is its model after the final refit, the one its last
    /// checkpoint was scored on, so this prints that checkpoint's battery metrics.
    #[arg(long, value_name = "FILE")]
    model: PathBuf,
    /// Comparison configuration whose batteries to score on (default: the embedded one of
    /// `afford compare`).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Folder of the battery cache: batteries are reused from it or built and cached there, as
    /// `afford compare` does.
    #[arg(long, value_name = "DIR", default_value = "runs/.cache")]
    cache: PathBuf,
}

/// Runs `afford eval`: prints `{"eval/<battery>/<metric>": value, ...}`.
pub fn run(args: Args) -> Result<()> {
    afford_experiments::io::derived_store::keep_in(&args.cache)?;
    let model = read_model(&args.model)?;
    let (config, _) = resolve(args.config.as_deref(), &Overrides::default())?;
    print_json(&export::eval(&model, &args.model, &config, &args.cache)?)
}
