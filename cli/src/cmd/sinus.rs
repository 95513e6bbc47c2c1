//! `afford sinus`: the paper's Fig. 3 ([`afford_experiments::figures::sinus`]) into a folder.

use anyhow::{Result, bail};
use serde::Serialize;
use std::path::{Path, PathBuf};

use afford_experiments::figures::sinus::Sinus;
use afford_experiments::io::{print_json, write_atomic};

/// Arguments of `afford sinus`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Number of training points (x uniform on [-1, 3], one trial each).
    #[arg(long, default_value_t = 300)]
    n: usize,
    /// Seed of the data and of the fit's random starts.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output folder for sinus.png/.svg, posterior.png/.svg and sinus.csv.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

#[derive(Serialize)]
struct Summary {
    n: usize,
    seed: u64,
    weight: f64,
    bandwidth: f64,
    loss: f64,
    files: Vec<String>,
}

/// Runs `afford sinus`.
pub fn run(args: Args) -> Result<()> {
    // The exact leave-one-out fit holds an n × n kernel matrix.
    if !(2..=20_000).contains(&args.n) {
        bail!("--n {}: must be in [2, 20000] points", args.n);
    }
    let study = Sinus::new(args.n, args.seed)?;
    let files = study.files()?;
    for (name, bytes) in &files {
        write_atomic(&args.out.join(name), bytes)?;
    }
    let weight = study.fit.model.weights()[0];
    print_json(&Summary {
        n: args.n,
        seed: args.seed,
        weight,
        bandwidth: 1.0 / weight.sqrt(),
        loss: study.fit.loss,
        files: files
            .iter()
            .map(|(name, _)| path_string(&args.out.join(name)))
            .collect(),
    })
}

fn path_string(path: &Path) -> String {
    path.display().to_string()
}
