//! `afford compare`: strategies × seeds × trials of the explorer, each model evaluated on the battery at checkpoints, aggregated across seeds into tables and learning curves (see [`afford_experiments::compare`]).
//!
//! The whole configuration is resolved and checked before anything is written; the work itself
//! is [`runner::run`] over `--jobs` threads. On a cluster the same work is split in two phases
//! (see [`afford_experiments::compare::shard`]): `--only battery` builds every battery into `--cache` and
//! writes nothing else (it takes no `--out`: there is no comparison folder), then `--shard K/N`
//! jobs run their share of the run units, each into its own `--out`.

use anyhow::{Result, bail};
use std::path::{Path, PathBuf};

use crate::args::CatalogueArg;
use afford_experiments::compare::battery;
use afford_experiments::compare::config::{Comparison, DEFAULT_TOML, Overrides};
use afford_experiments::compare::runner::{self, Options};
use afford_experiments::compare::shard::Shard;
use afford_experiments::compare::units::run_units;
use afford_experiments::compare_options::{CompareOptions, ConfigInput, DEFAULT_CACHE};
use afford_experiments::io::print_text;
use afford_experiments::io::run_folder::refuse_python_resume;
use afford_experiments::progress::{EVERY, Progress, stderr_lines};

/// Arguments of `afford compare`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Configuration file (TOML; every key optional, unknown keys refused). Default: the
    /// embedded configuration that --print-config shows.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Strategies to compare, by entry name: entries of the configuration, or the agent's
    /// strategies with default parameters (random, greedy, thompson, ucb, bayes-ucb,
    /// max-variance, epsilon-greedy).
    #[arg(long, value_delimiter = ',', value_name = "A,B,...")]
    strategies: Option<Vec<String>>,
    /// Seeds per strategy: base..base+N-1.
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    seeds: Option<i64>,
    /// The first seed (default 0).
    #[arg(long, value_name = "B", allow_negative_numbers = true)]
    base_seed: Option<i64>,
    /// Trials per run.
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    trials: Option<i64>,
    #[command(flatten)]
    catalogue: CatalogueArg,
    /// Worker threads (default: the number of cores). Results do not depend on it.
    #[arg(long, value_name = "J", allow_negative_numbers = true)]
    jobs: Option<i64>,
    /// Folder of the battery cache.
    #[arg(long, value_name = "DIR", default_value = DEFAULT_CACHE)]
    cache: PathBuf,
    /// Comparison folder (default runs/compare__<timestamp>).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Continue the comparison in --out: finished runs are kept, unfinished ones resumed.
    #[arg(long)]
    resume: bool,
    /// Run only shard K of N (1 <= K <= N <= the number of runs): the run unit at index i
    /// (entry by entry, seed by seed, from 0) belongs to shard (i mod N) + 1. The folder holds
    /// those runs' metrics and no report; merge the N folders with `afford report`.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Do only one phase: `battery` builds every battery into --cache (reusing valid cache
    /// files) and writes no comparison folder.
    #[arg(long, value_name = "PHASE")]
    only: Option<String>,
    /// Print the configuration and exit: the commented default when no --config and no
    /// overriding flag is given, the resolved configuration otherwise.
    #[arg(long)]
    print_config: bool,
}

impl Args {
    /// The options these flags give (`--shard`, `--only` and `--print-config` play no part).
    fn options(&self) -> CompareOptions {
        CompareOptions {
            config: self
                .config
                .clone()
                .map_or(ConfigInput::Default, ConfigInput::File),
            overrides: Overrides {
                seeds: self.seeds,
                base_seed: self.base_seed,
                trials: self.trials,
                strategies: self.strategies.clone(),
                catalogue: self.catalogue.catalogue.clone(),
                python: Vec::new(),
            },
            out: self.out.clone(),
            cache: self.cache.clone(),
            jobs: self.jobs,
            resume: self.resume,
        }
    }
}

/// Runs `afford compare`.
pub fn run(args: Args) -> Result<()> {
    if let (true, Some(out)) = (args.resume, &args.out) {
        refuse_python_resume(out)?;
    }
    afford_experiments::io::derived_store::keep_in(&args.cache)?;
    let options = args.options();
    let (config, origin) = options.resolve()?;
    if args.print_config {
        let text = if origin.is_default() {
            DEFAULT_TOML.to_string()
        } else {
            toml::to_string_pretty(&*config)?
        };
        return print_text(&text);
    }
    let jobs = options.jobs()?;
    let shard = args.shard.as_deref().map(Shard::parse).transpose()?;
    if let Some(phase) = &args.only {
        if phase != "battery" {
            bail!("--only {phase}: the only phase is 'battery'");
        }
        if let Some(flag) = [
            (args.out.is_some(), "--out"),
            (args.resume, "--resume"),
            (shard.is_some(), "--shard"),
        ]
        .iter()
        .find_map(|(given, flag)| given.then_some(flag))
        {
            bail!("--only battery writes only the battery cache: {flag} does not apply");
        }
        return print_text(&runner::build_batteries(&config, &args.cache, jobs)?);
    }
    let out = options.out()?;
    check_cache_writable(&config, &args.cache)?;
    let options = Options {
        out: &out,
        cache: &args.cache,
        resume: args.resume,
        jobs,
        python: None,
    };
    let units = run_units(&config);
    let units = match shard {
        Some(shard) => shard.select(&units)?,
        None => units,
    };
    let progress = Progress::runs("compare", &out, units.into_iter().map(|u| u.id).collect());
    let screen = progress.report(stderr_lines(), EVERY, || match shard {
        Some(shard) => runner::run_shard(&config, &options, shard),
        None => runner::run(&config, &options),
    })?;
    print_text(&screen)
}

/// Refuses, before the comparison folder is written, a battery cache that a battery missing
/// from it cannot be written into (a comparison whose batteries are all cached only reads it,
/// so a read-only cache of them is fine): the nearest folder of `cache` that exists must take
/// a new file, which is tried with a temporary file of [`afford_experiments::io`]'s naming, removed at once.
fn check_cache_writable(config: &Comparison, cache: &Path) -> Result<()> {
    let mut missing = Vec::new();
    for world in config.worlds() {
        for spec in &world.specs {
            let (key, _) = spec.key()?;
            if !battery::cache_path(cache, &key).is_file() {
                missing.push(spec.battery.name.clone());
            }
        }
    }
    if missing.is_empty() {
        return Ok(());
    }
    afford_experiments::io::check_writable(cache).map_err(|e| {
        anyhow::anyhow!(
            "{}: the battery cache cannot be written ({e}), and the batteries {} are not in it",
            cache.display(),
            missing.join(", ")
        )
    })
}
