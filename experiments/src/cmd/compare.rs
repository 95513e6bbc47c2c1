//! `afford compare`: strategies × seeds × trials of the explorer, each model evaluated on the battery at checkpoints, aggregated across seeds into tables and learning curves.
//!
//! Order of work: resolve and check the whole configuration (nothing is written before it is
//! valid), open the comparison folder (config.toml first), obtain the battery (from the cache
//! or computed in parallel), run every explorer in parallel over `--jobs` threads, then write
//! `metrics.csv` and the report. A run is finished when its `checkpoints.csv` exists; `--resume`
//! reads finished runs back, resumes unfinished ones from their trial logs (the explorer replays
//! the log and the evaluation sees the same models again), and starts the missing ones.

use anyhow::{Context, Result, anyhow, bail};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use afford_agent::GraspWorld;

use crate::aggregate::{MetricRow, read_metrics, sort_rows, write_metrics};
use crate::battery::{self, Battery};
use crate::cmd::report::{BATTERY_FILE, print_screen, write_report};
use crate::compare_config::{CompareConfig, DEFAULT_TOML, Invalid, line_of_key};
use crate::config::parse_toml;
use crate::explore_run::{self, Checkpoint};
use crate::io::write_json_atomic;
use crate::run_folder::{RunFolder, timestamp};

/// The command name written into `meta.json`.
const COMMAND: &str = "compare";

/// A finished run's metrics (`trials,metric,value`) inside its explorer folder.
pub const CHECKPOINTS_FILE: &str = "checkpoints.csv";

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
    /// Worker threads (default: the number of cores). Results do not depend on it.
    #[arg(long, value_name = "J", allow_negative_numbers = true)]
    jobs: Option<i64>,
    /// Folder of the battery cache.
    #[arg(long, value_name = "DIR", default_value = "runs/.cache")]
    cache: PathBuf,
    /// Comparison folder (default runs/compare__<timestamp>).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Continue the comparison in --out: finished runs are kept, unfinished ones resumed.
    #[arg(long)]
    resume: bool,
    /// Print the configuration and exit: the commented default when no --config and no
    /// overriding flag is given, the resolved configuration otherwise.
    #[arg(long)]
    print_config: bool,
}

/// Where the configuration came from, for error lines.
struct Origin {
    /// The file's name and text, when a file was given.
    file: Option<(String, String)>,
    /// Keys set by flags, with the flag and its value as typed.
    flags: Vec<(&'static str, String)>,
}

impl Origin {
    /// One line naming where `invalid` came from: the flag, or the file and line.
    fn locate(&self, invalid: &Invalid) -> anyhow::Error {
        let Invalid {
            key,
            value,
            problem,
        } = invalid;
        if let Some((flag, typed)) = self
            .flags
            .iter()
            .find(|(k, _)| key == k || key.starts_with(&format!("{k}.")))
        {
            return anyhow!("{} {typed}: {problem}", flag_of(flag));
        }
        let setting = if value.is_empty() {
            key.clone()
        } else {
            format!("{key} = {value}")
        };
        match &self.file {
            Some((name, text)) => match line_of_key(text, key, value) {
                Some(line) => anyhow!("{name}:{line}: {setting}: {problem}"),
                None => anyhow!("{name}: {setting}: {problem}"),
            },
            None => anyhow!("{setting}: {problem}"),
        }
    }
}

fn flag_of(key: &str) -> String {
    format!("--{}", key.replace('_', "-"))
}

/// The configuration after the file and the flags, checked, with where it came from.
fn resolve(args: &Args) -> Result<(CompareConfig, Origin)> {
    let (mut config, file) = match &args.config {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| anyhow!("{}: cannot read: {e}", path.display()))?;
            let name = path.display().to_string();
            (
                parse_toml::<CompareConfig>(&text, &name)?,
                Some((name, text)),
            )
        }
        None => (parse_toml(DEFAULT_TOML, "embedded default")?, None),
    };
    let mut flags = Vec::new();
    let mut count = |key: &'static str, value: Option<i64>| -> Result<Option<u64>> {
        let Some(v) = value else { return Ok(None) };
        flags.push((key, v.to_string()));
        u64::try_from(v)
            .map(Some)
            .map_err(|_| anyhow!("{} {v}: must not be negative", flag_of(key)))
    };
    if let Some(n) = count("seeds", args.seeds)? {
        config.seeds = n;
    }
    if let Some(b) = count("base_seed", args.base_seed)? {
        config.base_seed = b;
    }
    if let Some(t) = count("trials", args.trials)? {
        config.trials = t;
    }
    if let Some(names) = &args.strategies {
        config.strategies = names
            .iter()
            .map(|name| {
                if let Some(entry) = config.strategies.iter().find(|e| e.name == *name) {
                    return Ok(entry.clone());
                }
                if afford_agent::StrategySpec::KNOWN.contains(&name.as_str()) {
                    return Ok(crate::compare_config::StrategyEntry::named(name));
                }
                let entries: Vec<&str> = config
                    .strategies
                    .iter()
                    .map(|e| e.name.as_str())
                    .filter(|n| !afford_agent::StrategySpec::KNOWN.contains(n))
                    .collect();
                let mut known = afford_agent::StrategySpec::KNOWN.join(", ");
                if !entries.is_empty() {
                    known = format!(
                        "{known}; entries of the configuration: {}",
                        entries.join(", ")
                    );
                }
                Err(anyhow!(
                    "--strategies: unknown strategy '{name}'; known: {known}"
                ))
            })
            .collect::<Result<_>>()?;
        flags.push(("strategies", names.join(",")));
    }
    let origin = Origin { file, flags };
    config.check().map_err(|e| origin.locate(&e))?;
    for entry in &config.strategies {
        config.strategy_spec(entry).map_err(|problem| {
            origin.locate(&Invalid {
                key: "strategies.name".to_string(),
                value: entry.name.clone(),
                problem,
            })
        })?;
    }
    config.check_explore().map_err(|e| origin.locate(&e))?;
    Ok((config, origin))
}

/// Runs `afford compare`.
pub fn run(args: Args) -> Result<()> {
    let (config, origin) = resolve(&args)?;
    if args.print_config {
        let text = if origin.file.is_none() && origin.flags.is_empty() {
            DEFAULT_TOML.to_string()
        } else {
            toml::to_string_pretty(&config)?
        };
        return print_screen(&text);
    }
    let jobs = match args.jobs {
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
        Some(j) if j >= 1 => j as usize,
        Some(j) => bail!("--jobs {j}: must be at least 1"),
    };
    if args.resume && args.out.is_none() {
        bail!("--resume needs --out DIR, the comparison folder to continue");
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(format!("compare__{}", timestamp())));
    let folder = RunFolder::open(&out, COMMAND, &config, args.resume)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .context("cannot start the worker threads")?;
    let (battery, rows) = pool.install(|| -> Result<_> {
        let battery = obtain_battery(&config, &args.cache)?;
        write_json_atomic(&folder.path(BATTERY_FILE), &battery.summary())?;
        let rows = run_all(&config, &battery, folder.dir())?;
        Ok((battery, rows))
    })?;
    write_metrics(&folder.path("metrics.csv"), &rows)?;
    let summary = battery.summary();
    let (screen, _) = write_report(folder.dir(), &rows, &config, Some(&summary), &[])?;
    folder.write_meta(COMMAND, true)?;
    print_screen(&screen)
}

/// A bar on standard error with the elapsed time and an estimate of the rest.
fn bar(len: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    if let Ok(style) = ProgressStyle::with_template(&format!(
        "{what} {{bar:30}} {{pos}}/{{len}} {{msg}}  {{elapsed}} elapsed, {{eta}} left"
    )) {
        bar.set_style(style);
    }
    bar
}

/// The battery from the cache, or computed (in the current rayon pool) and cached.
fn obtain_battery(config: &CompareConfig, cache: &Path) -> Result<Battery> {
    let spec = config.battery_spec();
    let (key, material) = spec.key()?;
    if let Some(b) = battery::load_cached(cache, &key, &material)? {
        note(&format!(
            "battery {key}: reused from {}",
            battery::cache_path(cache, &key).display()
        ));
        return Ok(b);
    }
    let started = std::time::Instant::now();
    let progress = bar(
        spec.total_candidates(),
        "battery: ground truth at candidates",
    );
    let built = spec.build(&key, &material, &progress)?;
    progress.finish_and_clear();
    let path = battery::store(cache, &built)?;
    note(&format!(
        "battery {key}: {} candidates computed in {:.1} s, cached in {}",
        built.len(),
        started.elapsed().as_secs_f64(),
        path.display()
    ));
    Ok(built)
}

/// A line of progress information on standard error.
fn note(text: &str) {
    #[allow(clippy::print_stderr)]
    {
        eprintln!("afford: {text}");
    }
}

/// The folder of one explorer inside the comparison folder.
pub fn run_dir(root: &Path, strategy: &str, seed: u64) -> PathBuf {
    root.join("runs").join(format!("{strategy}__{seed}"))
}

/// Runs (or reads back) every explorer and returns all metric rows, sorted.
fn run_all(config: &CompareConfig, battery: &Battery, root: &Path) -> Result<Vec<MetricRow>> {
    let jobs: Vec<(usize, u64)> = (0..config.strategies.len())
        .flat_map(|i| config.seed_list().into_iter().map(move |s| (i, s)))
        .collect();
    let total = jobs.len() as u64 * config.trials;
    let progress = bar(total, "runs");
    let finished = AtomicUsize::new(0);
    let message = |done: usize| format!("trials, {done}/{} runs done", jobs.len());
    progress.set_message(message(0));
    let descriptors = battery.descriptors();
    let per_run = jobs
        .par_iter()
        .map(|&(i, seed)| {
            let entry = &config.strategies[i];
            let dir = run_dir(root, &entry.name, seed);
            let rows = run_one(config, i, seed, &dir, battery, &descriptors, &progress)
                .with_context(|| format!("run {}__{seed}", entry.name))?;
            let done = finished.fetch_add(1, Ordering::Relaxed) + 1;
            progress.set_message(message(done));
            Ok(rows)
        })
        .collect::<Result<Vec<_>>>()?;
    progress.finish_and_clear();
    let mut rows: Vec<MetricRow> = per_run.into_iter().flatten().collect();
    let order: Vec<String> = config.strategies.iter().map(|s| s.name.clone()).collect();
    sort_rows(&mut rows, &order);
    Ok(rows)
}

/// One explorer: read back when finished, otherwise run or resumed with the battery
/// evaluation at every checkpoint; its rows are saved as `checkpoints.csv` when it ends.
fn run_one(
    config: &CompareConfig,
    strategy: usize,
    seed: u64,
    dir: &Path,
    battery: &Battery,
    descriptors: &[f64],
    progress: &ProgressBar,
) -> Result<Vec<MetricRow>> {
    let entry = &config.strategies[strategy];
    let name = entry.name.clone();
    let finished = dir.join(CHECKPOINTS_FILE);
    if finished.exists() {
        progress.inc(config.trials);
        return read_metrics(&finished);
    }
    let explorer_config = config.explorer_config(entry, seed)?;
    let checkpoints = config.effective_checkpoints();
    let mut rows: Vec<MetricRow> = Vec::new();
    let mut observe = |c: &Checkpoint<GraspWorld>| -> Result<()> {
        let trials = c.explorer.trials();
        let t = trials.len() as u64;
        if c.record.is_some() {
            progress.inc(1);
        }
        if !checkpoints.contains(&t) || rows.iter().any(|r| r.trials == t) {
            return Ok(());
        }
        let model = c.explorer.model();
        let d = battery.descriptor_len();
        if model.d() != d {
            bail!("the model has {} features, the battery {d}", model.d());
        }
        let means: Vec<f64> = model
            .posteriors(descriptors)
            .iter()
            .map(|p| p.mean())
            .collect();
        let evaluation = battery.evaluate(&means)?;
        let mut push = |metric: &str, value: f64| {
            rows.push(MetricRow {
                strategy: name.clone(),
                seed,
                trials: t,
                metric: metric.to_string(),
                value,
            });
        };
        for (metric, value) in evaluation.named() {
            push(metric, value);
        }
        if t > 0 {
            let successes = trials.iter().filter(|r| r.success).count();
            push("explore/success_rate", successes as f64 / t as f64);
        }
        push(
            "model/active_features",
            model.active_features().len() as f64,
        );
        Ok(())
    };
    explore_run::run(
        dir,
        &explorer_config,
        true,
        explore_run::Bars {
            trials: &ProgressBar::hidden(),
            screen: progress,
        },
        &mut observe,
    )?;
    sort_rows(&mut rows, &[name]);
    write_metrics(&finished, &rows)?;
    Ok(rows)
}
