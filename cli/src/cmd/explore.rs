//! `afford explore`: one agent, one strategy, grasping and learning, into a run folder.

use anyhow::Result;
use std::path::PathBuf;

use afford_experiments::explore_options::{ExploreOptions, default_out};
use afford_experiments::explore_run;
use afford_experiments::io::print_json;
use afford_experiments::io::run_folder::refuse_python_resume;
use afford_experiments::progress::{EVERY, Progress, stderr_lines};

use crate::args::CatalogueArg;

/// Arguments of `afford explore`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Acquisition strategy: random, greedy, thompson, ucb, bayes-ucb, max-variance,
    /// epsilon-greedy (required unless the config names one).
    #[arg(long)]
    strategy: Option<String>,
    /// Number of trials (default 100).
    #[arg(long)]
    trials: Option<usize>,
    /// Run seed (default 0): the same seed shows every strategy the same scenes.
    #[arg(long)]
    seed: Option<u64>,
    /// Objects of the scenes: `train` or `test` (the catalogue's objects of that set), or
    /// names in the catalogue in use separated by commas.
    #[arg(long)]
    objects: Option<String>,
    #[command(flatten)]
    catalogue: CatalogueArg,
    /// κ of `ucb` (default 2).
    #[arg(long)]
    kappa: Option<f64>,
    /// ε of `epsilon-greedy` (default 0.1).
    #[arg(long)]
    epsilon: Option<f64>,
    /// Score candidates by the posterior averaged over the control noise.
    #[arg(long)]
    noise_aware: bool,
    /// Control noise σ of the hand, metres (default 0.01).
    #[arg(long)]
    noise: Option<f64>,
    /// Grid stride of the candidate pixels (default 2).
    #[arg(long)]
    stride: Option<u32>,
    /// Orientations of the hand tried at every candidate pixel, evenly spaced over a half
    /// turn (1 to 16, default 1: the paper's fixed hand).
    #[arg(long)]
    yaws: Option<u32>,
    /// Use the env's object mask for the candidates instead of the saturation threshold.
    #[arg(long)]
    use_mask: bool,
    /// A TOML config (the format of a run folder's `config.toml`); flags override it.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Run folder (default `runs/explore__<strategy>__<seed>`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Continue the interrupted run in the folder.
    #[arg(long)]
    resume: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

impl Args {
    /// The options these flags give (`--out`, `--resume` and `--quiet` play no part).
    fn options(&self) -> ExploreOptions {
        ExploreOptions {
            strategy: self.strategy.clone(),
            trials: self.trials,
            seed: self.seed,
            objects: self.objects.clone(),
            catalogue: self.catalogue.catalogue.clone(),
            kappa: self.kappa,
            epsilon: self.epsilon,
            noise_aware: self.noise_aware,
            noise: self.noise,
            stride: self.stride,
            yaws: self.yaws,
            use_mask: self.use_mask,
            config: self.config.clone(),
            ..ExploreOptions::default()
        }
    }
}

/// Runs `afford explore`.
pub fn run(args: Args) -> Result<()> {
    if let (true, Some(out)) = (args.resume, &args.out) {
        refuse_python_resume(out)?;
    }
    let options = args.options();
    let folder_config = args
        .resume
        .then(|| options.resumed_config(args.out.as_deref()))
        .flatten()
        .filter(|_| args.config.is_none());
    let config = options.resolve_with(folder_config.as_deref().or(args.config.as_deref()))?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| default_out(config.strategy.name(), config.seed));
    let bar = if args.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        explore_run::progress_bar(config.trials)
    };
    let lines = stderr_lines().filter(|_| !args.quiet);
    let result = Progress::trials("explore", &bar).report(lines, EVERY, || {
        explore_run::run(
            &out,
            &config,
            args.resume,
            explore_run::Bars::single(&bar),
            &mut |_| Ok(()),
        )
    });
    bar.finish_and_clear();
    print_json(&result?)
}
