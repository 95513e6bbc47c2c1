//! `afford battery export`: every battery of a comparison's configuration as NumPy and CSV files (see [`afford_experiments::compare::export`]).

use anyhow::Result;
use std::path::PathBuf;

use afford_experiments::compare::config::{Overrides, resolve};
use afford_experiments::compare::export;
use afford_experiments::io::print_json;

/// Arguments of `afford battery`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    action: Action,
}

#[derive(clap::Subcommand, Debug)]
enum Action {
    /// Write each battery into OUT/<battery>/: descriptors.npy (float64, candidates ×
    /// features, C order), truth.npy (float64, the Monte-Carlo p per candidate),
    /// candidates.csv (index,scene,object,scene_seed,u,v,p,stderr,samples,invalid; one row per
    /// candidate, in the rows' order) and features.csv (index,name: the descriptor columns).
    Export(ExportArgs),
}

/// Arguments of `afford battery export`.
#[derive(clap::Args, Debug)]
struct ExportArgs {
    /// Comparison configuration whose batteries to write (default: the embedded one of
    /// `afford compare`).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Folder of the battery cache: batteries are reused from it or built and cached there, as
    /// `afford compare` does.
    #[arg(long, value_name = "DIR", default_value = "runs/.cache")]
    cache: PathBuf,
    /// The folder to write into (absent or empty).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

/// Runs `afford battery`.
pub fn run(args: Args) -> Result<()> {
    match args.action {
        Action::Export(a) => {
            afford_experiments::io::derived_store::keep_in(&a.cache)?;
            let (config, _) = resolve(a.config.as_deref(), &Overrides::default())?;
            print_json(&export::export(&config, &a.cache, &a.out)?)
        }
    }
}
