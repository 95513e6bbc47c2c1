//! `afford explore`: one agent, one strategy, grasping and learning, into a run folder.

use anyhow::Result;
use std::path::PathBuf;

use afford_experiments::explore_options::default_out;
use afford_experiments::explore_run;
use afford_experiments::io::print_json;
use afford_experiments::io::run_folder::refuse_python_resume;
use afford_experiments::progress::{EVERY, Progress, stderr_lines};

use crate::args::ExploreFlags;

/// Arguments of `afford explore`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    options: ExploreFlags,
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

/// Runs `afford explore`.
pub fn run(args: Args) -> Result<()> {
    if let (true, Some(out)) = (args.resume, &args.out) {
        refuse_python_resume(out)?;
    }
    let options = args.options.options();
    let folder_config = args
        .resume
        .then(|| options.resumed_config(args.out.as_deref()))
        .flatten()
        .filter(|_| options.config.is_none());
    let config = options.resolve_with(folder_config.as_deref().or(options.config.as_deref()))?;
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
