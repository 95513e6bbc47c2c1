//! `afford explore`: one agent, one strategy, grasping and learning, into a run folder.

use anyhow::{Result, anyhow, bail};
use std::path::{Path, PathBuf};

use afford_agent::{AgentError, ExplorerConfig, StrategySpec, ValidExplorerConfig};
use afford_env::{Catalogue, EnvError};

use crate::compare::config::refused;
use crate::env_config::{CatalogueArg, base_dir, check_noise};
use crate::explore_run;
use crate::io::print_json;
use crate::progress::{EVERY, Progress, stderr_lines};
use crate::run_folder::{CONFIG_FILE, refuse_python_resume};
use crate::toml_config::{Source, locate};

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
    let folder_config = args
        .resume
        .then(|| resumed_config(&args))
        .flatten()
        .filter(|_| args.config.is_none());
    let config = resolve_with(&args, folder_config.as_deref().or(args.config.as_deref()))?;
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

/// The run folder of `strategy` and `seed` when no `--out` is given.
fn default_out(strategy: &str, seed: u64) -> PathBuf {
    PathBuf::from("runs").join(format!("explore__{strategy}__{seed}"))
}

/// The `config.toml` of the folder `--resume` continues (`--out`, or the default folder of
/// `--strategy` and `--seed`), when it has one: a resumed run without `--config` is the
/// folder's own configuration, the flags given laid over it.
fn resumed_config(args: &Args) -> Option<PathBuf> {
    let out = match (&args.out, &args.strategy) {
        (Some(out), _) => out.clone(),
        (None, Some(strategy)) => default_out(strategy, args.seed.unwrap_or(0)),
        (None, None) => return None,
    };
    Some(out.join(CONFIG_FILE)).filter(|path| path.is_file())
}

/// The full configuration: the config file (or the defaults), then every flag given.
fn resolve(args: &Args) -> Result<ValidExplorerConfig> {
    resolve_with(args, args.config.as_deref())
}

/// The config file at `path` as an [`ExplorerConfig`]: a file without a `[strategy]` takes
/// the one `--strategy` names (`strategy`), as flags fill what the file lacks; without either
/// the file is refused, naming the missing key.
fn read_config(path: &Path, strategy: Option<&str>) -> Result<(ExplorerConfig, Source)> {
    let mut source = Source::read(path)?;
    let has_strategy = source
        .text
        .parse::<toml::Table>()
        .map_or(true, |table| table.contains_key("strategy"));
    if let (false, Some(name)) = (has_strategy, strategy) {
        #[derive(serde::Serialize)]
        struct Strategy {
            strategy: StrategySpec,
        }
        let table = toml::to_string(&Strategy {
            strategy: StrategySpec::from_name(name)?,
        })?;
        // After the file's own text, so the lines its errors name are the file's.
        if !source.text.is_empty() && !source.text.ends_with('\n') {
            source.text.push('\n');
        }
        source.text.push_str(&table);
    }
    let mut config: ExplorerConfig = source.parse()?;
    config.env.resolve_paths(base_dir(path));
    Ok((config, source))
}

/// [`resolve`] with the config file at `path` (none: the defaults and `--strategy`).
fn resolve_with(args: &Args, path: Option<&Path>) -> Result<ValidExplorerConfig> {
    let mut source = None;
    let mut config = match (path, &args.strategy) {
        (Some(path), strategy) => {
            let (config, text) = read_config(path, strategy.as_deref())?;
            source = Some(text);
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
    if let Some(noise) = check_noise(args.noise)? {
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
    config.validate().map_err(|e| match (&source, e) {
        (None, e) => e.into(),
        (Some(source), e @ AgentError::BadParameter { .. })
        | (Some(source), e @ AgentError::Env(EnvError::InvalidConfig { .. })) => {
            locate(Some(source), &refused("", e))
        }
        (Some(source), e) => anyhow!("{}: {e}", source.name),
    })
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
