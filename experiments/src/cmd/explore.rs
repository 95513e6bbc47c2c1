//! `afford explore`: one agent, one strategy, grasping and learning, into a run folder.

use anyhow::{Result, bail};
use std::path::PathBuf;

use afford_agent::{ExplorerConfig, StrategySpec, ValidExplorerConfig};
use afford_env::Catalogue;

use crate::env_config::{CatalogueArg, base_dir};
use crate::explore_run;
use crate::io::print_json;
use crate::run_folder::refuse_python_resume;
use crate::toml_config::load_toml;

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

/// Runs `afford explore`.
pub fn run(args: Args) -> Result<()> {
    if let (true, Some(out)) = (args.resume, &args.out) {
        refuse_python_resume(out)?;
    }
    let config = resolve(&args)?;
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("runs").join(format!(
            "explore__{}__{}",
            config.strategy.name(),
            config.seed
        ))
    });
    let bar = if args.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        explore_run::progress_bar(config.trials)
    };
    let result = explore_run::run(
        &out,
        &config,
        args.resume,
        explore_run::Bars::single(&bar),
        &mut |_| Ok(()),
    );
    bar.finish_and_clear();
    print_json(&result?)
}

/// The configuration `afford explore` would run with the given flags (`--strategy greedy`,
/// `--trials 10`, …; `--out`, `--resume` and `--quiet` are accepted and play no part): the
/// Python package's `afford.explore` resolves its options here, so they mean what the flags
/// mean and are refused with the same line.
pub fn config_from_flags(flags: &[String]) -> Result<ValidExplorerConfig> {
    use clap::{Args as _, FromArgMatches as _};
    let command = Args::augment_args(clap::Command::new("explore").no_binary_name(true));
    let parsed = command
        .try_get_matches_from(flags)
        .and_then(|matches| Args::from_arg_matches(&matches));
    match parsed {
        Ok(args) => resolve(&args),
        Err(e) => {
            let text = e.to_string();
            let line = text.lines().next().unwrap_or_default();
            bail!("{}", line.trim_start_matches("error: "))
        }
    }
}

/// The full configuration: the config file (or the defaults), then every flag given.
fn resolve(args: &Args) -> Result<ValidExplorerConfig> {
    let mut config = match (&args.config, &args.strategy) {
        (Some(path), _) => {
            let mut config = load_toml::<ExplorerConfig>(path)?;
            config.env.resolve_paths(base_dir(path));
            config
        }
        (None, Some(name)) => ExplorerConfig::new(StrategySpec::from_name(name)?),
        (None, None) => bail!(
            "--strategy is required (one of {})",
            StrategySpec::KNOWN.join(", ")
        ),
    };
    if let Some(name) = &args.strategy
        && name != config.strategy.name()
    {
        config.strategy = StrategySpec::from_name(name)?;
    }
    match (&mut config.strategy, args.kappa) {
        (StrategySpec::Ucb { kappa }, Some(k)) => *kappa = k,
        (other, Some(_)) => bail!("--kappa applies to ucb only, not {}", other.name()),
        _ => {}
    }
    match (&mut config.strategy, args.epsilon) {
        (StrategySpec::EpsilonGreedy { epsilon }, Some(e)) => *epsilon = e,
        (other, Some(_)) => bail!(
            "--epsilon applies to epsilon-greedy only, not {}",
            other.name()
        ),
        _ => {}
    }
    if let Some(trials) = args.trials {
        config.trials = trials;
    }
    if let Some(seed) = args.seed {
        config.seed = seed;
    }
    args.catalogue.apply(&mut config.env);
    if let Some(objects) = &args.objects {
        let catalogue = Catalogue::resolve(config.env.catalogue.as_deref())?;
        config.env.objects = parse_objects(objects, &catalogue)?;
    }
    if let Some(noise) = args.noise {
        config.env.noise = noise;
    }
    if let Some(stride) = args.stride {
        config.candidates.stride = stride;
    }
    if let Some(yaws) = args.yaws {
        config.candidates.yaws = yaws;
    }
    config.noise_aware |= args.noise_aware;
    config.candidates.use_mask |= args.use_mask;
    if i64::try_from(config.seed).is_err() {
        bail!("--seed {} is too large (at most {})", config.seed, i64::MAX);
    }
    Ok(config.validate()?)
}

/// A set label of `catalogue` (`train`, `test`, or a user catalogue's own: the objects of that
/// set, in catalogue order), or a comma-separated list of names in `catalogue`.
pub fn parse_objects(spec: &str, catalogue: &Catalogue) -> Result<Vec<String>> {
    let members = catalogue.set_members(spec);
    if !members.is_empty() {
        return Ok(members);
    }
    let names: Vec<String> = spec.split(',').map(|s| s.trim().to_string()).collect();
    for name in &names {
        if catalogue.find(name).is_err() {
            let known: Vec<&str> = catalogue
                .objects()
                .iter()
                .map(|o| o.name.as_str())
                .collect();
            bail!(
                "unknown object '{name}'; known sets: {}; known objects: {}",
                catalogue.set_labels().join(", "),
                known.join(", ")
            );
        }
    }
    Ok(names)
}
