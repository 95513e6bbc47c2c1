//! Running a comparison: each battery from the cache or built, the run units (entry × seed) in parallel, each model evaluated on every battery at checkpoints, then `metrics.csv` and the report.
//!
//! The runner is one loop over [`RunUnit`]s that a whole comparison ([`run`]) and a shard of
//! it ([`run_shard`], the units of [`Shard::select`]) share. Order of work: open the
//! comparison folder (config.toml first), obtain the batteries (each from the cache or computed
//! in parallel; [`build_batteries`] does only this, for a cache that shards then read), run
//! every selected unit in parallel, then write `metrics.csv` and, for a whole comparison, the
//! report. A run unit writes only inside its folder `runs/<id>/`, and is finished when its
//! `checkpoints.csv` exists (written atomically, last): a finished unit is read back, never
//! rerun, and an unfinished one is resumed from its trial log (the explorer replays the log and
//! the evaluation sees the same models again), so running a unit twice gives the same bytes.

use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use afford_agent::GraspWorld;
use afford_agent::acquisition::Acquisition;

use super::aggregate::{MetricRow, read_run_metrics, sort_rows, write_metrics, write_run_metrics};
use super::battery::evaluate::BatterySummary;
use super::battery::{self, Battery, BatterySpec};
use super::ceiling;
use super::config::Comparison;
use super::reliability::{BinRow, RELIABILITY_FILE, RunBins, read_bins, write_bins};
use super::report::{BATTERY_FILE, METRICS_FILE, write_report};
use super::shard::{Shard, ShardRecord, check_resume};
use super::units::{RunUnit, run_units};
use crate::explore_run::{self, Checkpoint, ForeignStrategy};
use crate::folder_lock::LOCK_FILE;
use crate::io::{write_all_atomic, write_atomic, write_json_atomic};
use crate::metrics::{ACTIVE_FEATURES, SUCCESS_RATE, success_rate};
use crate::run_folder::RunFolder;

/// The command name written into `meta.json`.
pub const COMMAND: &str = "compare";

/// A finished run's metrics (`trials,metric,value`) inside its explorer folder.
pub const CHECKPOINTS_FILE: &str = "checkpoints.csv";

/// A finished run's per-object metrics at its last checkpoint
/// (`eval/<battery>/<kind>@<object>`), beside [`CHECKPOINTS_FILE`], written first.
pub const OBJECTS_FILE: &str = "objects.csv";

/// Where and how a comparison runs; none of it changes the results.
pub struct Options<'a> {
    /// The comparison folder.
    pub out: &'a Path,
    /// The folder of the battery cache.
    pub cache: &'a Path,
    /// Continue the comparison in `out`.
    pub resume: bool,
    /// Worker threads.
    pub jobs: usize,
    /// The strategies of the entries of kind `python`, from the Python process that runs the
    /// comparison (`None` from the command line, which refuses such entries).
    pub python: Option<PythonStrategies<'a>>,
}

/// Makes the strategy of one run of a Python entry: from the entry's name and the run seed.
pub type PythonStrategies<'a> = &'a (dyn Fn(&str, u64) -> Result<Box<dyn Acquisition>> + Sync + 'a);

/// Runs (or resumes) the comparison `config` and returns the one-screen summary.
pub fn run(config: &Comparison, options: &Options) -> Result<String> {
    run_selected(config, options, None, &[])
}

/// Stores `results` (run units finished elsewhere, by [`run_unit_files`]) into the comparison
/// folder, then runs (or resumes) the comparison as [`run`] does: the stored units are read
/// back, any others are run here. With every unit's result given, the folder is the one
/// [`run`] writes (the runs' `meta.json` aside).
pub fn run_with_results(
    config: &Comparison,
    options: &Options,
    results: &[UnitFiles],
) -> Result<String> {
    run_selected(config, options, None, results)
}

/// Runs (or resumes) shard `shard` of the comparison `config`: only its run units, into a
/// folder that records the shard ([`ShardRecord`]) and holds the metrics of its runs but no
/// report (`afford report` merges the shards' folders). Returns what the shard did, in one
/// screen.
pub fn run_shard(config: &Comparison, options: &Options, shard: Shard) -> Result<String> {
    run_selected(config, options, Some(shard), &[])
}

/// Builds (or checks in the cache) every battery of every world of `config` into `cache`, with
/// `jobs` threads, and returns one line per battery: its name, key and cache file.
pub fn build_batteries(config: &Comparison, cache: &Path, jobs: usize) -> Result<String> {
    let lines = pool(jobs)?.install(|| -> Result<Vec<String>> {
        let mut lines = Vec::new();
        for spec in config.worlds().iter().flat_map(|w| &w.specs) {
            let battery = obtain_battery(spec, cache)?;
            let path = battery::cache_path(cache, &battery.key);
            lines.push(format!(
                "battery {} ({}): {}",
                spec.battery.name,
                battery.key,
                path.display()
            ));
        }
        Ok(lines)
    })?;
    Ok(lines.join("\n") + "\n")
}

/// A pool of `jobs` worker threads (at least 1) for the batteries and the runs.
pub fn pool(jobs: usize) -> Result<rayon::ThreadPool> {
    if jobs == 0 {
        bail!("threads 0: must be at least 1");
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .context("cannot start the worker threads")
}

/// The loop of [`run`], [`run_shard`] and [`run_with_results`]: every run unit, or the units of
/// `shard`, with `results` stored first.
fn run_selected(
    config: &Comparison,
    options: &Options,
    shard: Option<Shard>,
    results: &[UnitFiles],
) -> Result<String> {
    if let (Some(entry), None) = (
        config.strategies.iter().find(|e| e.is_python()),
        options.python,
    ) {
        bail!(
            "strategies: '{}' is a Python strategy ({}); run the comparison from Python: \
             afford.compare(config, strategies={{...}})",
            entry.name,
            entry.callable.as_deref().unwrap_or("?")
        );
    }
    let all = run_units(config);
    let total = all.len();
    let units = match shard {
        Some(shard) => shard.select(&all)?,
        None => all,
    };
    if options.resume {
        check_resume(options.out, shard)?;
    }
    for result in results {
        result.check(&units)?;
    }
    let folder = RunFolder::open(options.out, COMMAND, &**config, options.resume)?;
    if let Some(shard) = shard {
        ShardRecord::new(shard, &units).write(folder.dir())?;
    }
    for result in results {
        result.store(folder.dir(), &units)?;
    }
    let (summaries, rows) = pool(options.jobs)?.install(|| -> Result<_> {
        let worlds = config
            .worlds()
            .iter()
            .map(|world| {
                world
                    .specs
                    .iter()
                    .map(|spec| obtain_battery(spec, options.cache))
                    .collect::<Result<Vec<_>>>()
            })
            .collect::<Result<Vec<_>>>()?;
        let summaries = world_summaries(config, &worlds, options.cache)?;
        write_json_atomic(&folder.path(BATTERY_FILE), &summaries)?;
        let (rows, bins) = run_all(config, &units, &worlds, folder.dir(), options.python)?;
        Ok((summaries, (rows, bins)))
    })?;
    let (rows, bins) = rows;
    write_metrics(&folder.path(METRICS_FILE), &rows)?;
    let screen = match shard {
        None => write_report(folder.dir(), &rows, &bins, config, &summaries, &[])?.0,
        Some(shard) => format!(
            "Shard {shard}: {} of {} runs ({}) in {}\nMerge the {} shard folders with `afford report DIR... --out DIR`.\n",
            units.len(),
            total,
            units
                .iter()
                .map(|u| u.id.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            folder.dir().display(),
            shard.count
        ),
    };
    folder.write_meta(COMMAND, true)?;
    Ok(screen)
}

/// The summaries of every battery of every world; with more than one world, each names the
/// entries scored on it.
fn world_summaries(
    config: &Comparison,
    worlds: &[Vec<Battery>],
    cache: &Path,
) -> Result<Vec<BatterySummary>> {
    let several = worlds.len() > 1;
    let mut summaries = Vec::new();
    for (world, batteries) in config.worlds().iter().zip(worlds) {
        for (index, battery) in batteries.iter().enumerate() {
            let mut summary = battery.summary();
            summary.ceiling = ceiling::ceiling(batteries, index, cache)?;
            if several {
                summary.entries = world
                    .entries
                    .iter()
                    .map(|&e| config.strategies[e].name.clone())
                    .collect();
            }
            summaries.push(summary);
        }
    }
    Ok(summaries)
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

/// The battery of `spec` from the cache, or computed (in the current rayon pool) and cached.
pub(crate) fn obtain_battery(spec: &BatterySpec, cache: &Path) -> Result<Battery> {
    let name = &spec.battery.name;
    let (key, material) = spec.key()?;
    match battery::load_cached(cache, &key, &material)? {
        battery::Cached::Valid(b) => {
            note(&format!(
                "battery {name} ({key}): reused from {}",
                battery::cache_path(cache, &key).display()
            ));
            return Ok(b);
        }
        battery::Cached::Rejected(why) => note(&format!("warning: {why}; recomputing it")),
        battery::Cached::Absent => {}
    }
    let started = std::time::Instant::now();
    let progress = bar(
        spec.total_candidates(),
        &format!("battery {name}: ground truth at candidates"),
    );
    let built = spec.build(&key, &material, &progress)?;
    progress.finish_and_clear();
    let path = battery::store(cache, &built)?;
    note(&format!(
        "battery {name} ({key}): {} candidates computed in {:.1} s, cached in {}",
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

/// The folder of run `id` inside the comparison folder.
fn run_dir(root: &Path, id: &str) -> PathBuf {
    root.join("runs").join(id)
}

/// A battery with its query matrix, built once for every evaluation.
struct Scored<'a> {
    battery: &'a Battery,
    descriptors: Vec<f64>,
}

/// Runs (or reads back) the explorers of `runs`, each scored on the batteries of its world, and
/// returns all metric rows, sorted, and every run's calibration bins, in the order of `runs`.
fn run_all(
    config: &Comparison,
    runs: &[RunUnit],
    worlds: &[Vec<Battery>],
    root: &Path,
    python: Option<PythonStrategies>,
) -> Result<(Vec<MetricRow>, Vec<RunBins>)> {
    let total = runs.len() as u64 * config.trials;
    let progress = bar(total, "runs");
    let finished = AtomicUsize::new(0);
    let message = |done: usize| format!("trials, {done}/{} runs done", runs.len());
    progress.set_message(message(0));
    let scored: Vec<Vec<Scored>> = worlds
        .iter()
        .map(|batteries| {
            batteries
                .iter()
                .map(|battery| Scored {
                    battery,
                    descriptors: battery.descriptors(),
                })
                .collect()
        })
        .collect();
    let per_run = runs
        .par_iter()
        .map(|unit| {
            let dir = run_dir(root, &unit.id);
            let batteries = &scored[unit_world(config, unit.entry)];
            let rows = run_one(config, unit, &dir, batteries, &progress, python)
                .with_context(|| format!("run {}", unit.id))?;
            let done = finished.fetch_add(1, Ordering::Relaxed) + 1;
            progress.set_message(message(done));
            Ok(rows)
        })
        .collect::<Result<Vec<_>>>()?;
    progress.finish_and_clear();
    let mut rows: Vec<MetricRow> = Vec::new();
    let mut bins: Vec<RunBins> = Vec::new();
    for (unit, (run_rows, run_bins)) in runs.iter().zip(per_run) {
        rows.extend(run_rows);
        bins.push(RunBins {
            strategy: config.strategies[unit.entry].name.clone(),
            seed: unit.seed,
            rows: run_bins,
        });
    }
    let order: Vec<String> = config.strategies.iter().map(|s| s.name.clone()).collect();
    sort_rows(&mut rows, &order);
    Ok((rows, bins))
}

/// The index among `config.worlds()` of the world of entry `entry`: the batteries its runs are
/// scored on.
pub fn unit_world(config: &Comparison, entry: usize) -> usize {
    config
        .worlds()
        .iter()
        .position(|w| w.entries.contains(&entry))
        .unwrap_or(0)
}

/// The files of one finished run unit, by path relative to its folder `runs/<id>/`: what a
/// worker without the comparison folder sends back.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnitFiles {
    /// The run unit's id.
    pub id: String,
    /// Every file of the unit's folder with its bytes, sorted by path.
    pub files: Vec<(PathBuf, Vec<u8>)>,
}

impl UnitFiles {
    /// Refuses a result that is not one of `units`, has a file outside its folder or lacks
    /// [`CHECKPOINTS_FILE`] (an unfinished unit); returns that file's bytes.
    fn check(&self, units: &[RunUnit]) -> Result<&[u8]> {
        if !units.iter().any(|u| u.id == self.id) {
            bail!("unit result {}: not a run of this comparison", self.id);
        }
        let finished = Path::new(CHECKPOINTS_FILE);
        let relative = |p: &Path| p.components().all(|c| matches!(c, Component::Normal(_)));
        if let Some((bad, _)) = self.files.iter().find(|(p, _)| !relative(p)) {
            bail!(
                "unit result {}: file {} is outside its folder",
                self.id,
                bad.display()
            );
        }
        let Some((_, last)) = self.files.iter().find(|(p, _)| p == finished) else {
            bail!(
                "unit result {}: no {CHECKPOINTS_FILE}, so not finished",
                self.id
            );
        };
        Ok(last)
    }

    /// Writes the files into `root/runs/<id>/`, all at once, [`CHECKPOINTS_FILE`] last (the
    /// mark of a finished unit); a unit already finished there is left as it is. A scheduler
    /// that keeps each result as it arrives (the Ray sweep, resumable) calls it directly.
    pub fn store(&self, root: &Path, units: &[RunUnit]) -> Result<()> {
        let last = self.check(units)?;
        let finished = Path::new(CHECKPOINTS_FILE);
        let dir = run_dir(root, &self.id);
        if dir.join(finished).exists() {
            return Ok(());
        }
        let targets: Vec<(PathBuf, &[u8])> = self
            .files
            .iter()
            .filter(|(p, _)| p != finished)
            .map(|(p, bytes)| (dir.join(p), bytes.as_slice()))
            .collect();
        let staged: Vec<(&Path, &[u8])> = targets.iter().map(|(p, b)| (p.as_path(), *b)).collect();
        write_all_atomic(&staged)?;
        write_atomic(&dir.join(finished), last)
    }
}

/// Runs the run unit `id` of `config` alone, in a temporary folder removed afterwards, scored
/// on `batteries` (those of its world, [`unit_world`], in configuration order), and returns
/// its files: the same bytes as its folder in `afford compare` (its `meta.json` aside).
pub fn run_unit_files(
    config: &Comparison,
    id: &str,
    batteries: &[Battery],
    python: Option<PythonStrategies>,
) -> Result<UnitFiles> {
    static SCRATCH: AtomicUsize = AtomicUsize::new(0);
    let units = run_units(config);
    let unit = units
        .iter()
        .find(|u| u.id == id)
        .with_context(|| format!("unit {id}: not a run of this comparison"))?;
    let scratch = std::env::temp_dir().join(format!(
        "afford-unit-{}-{}",
        std::process::id(),
        SCRATCH.fetch_add(1, Ordering::Relaxed)
    ));
    let scored: Vec<Scored> = batteries
        .iter()
        .map(|battery| Scored {
            battery,
            descriptors: battery.descriptors(),
        })
        .collect();
    let dir = scratch.join(id);
    let outcome = run_one(config, unit, &dir, &scored, &ProgressBar::hidden(), python)
        .with_context(|| format!("run {id}"))
        .and_then(|_| folder_files(&dir));
    let _ = std::fs::remove_dir_all(&scratch);
    Ok(UnitFiles {
        id: id.to_string(),
        files: outcome?,
    })
}

/// Every file under `dir` but its lock, by relative path, sorted.
fn folder_files(dir: &Path) -> Result<Vec<(PathBuf, Vec<u8>)>> {
    let mut files = Vec::new();
    let mut pending = vec![dir.to_path_buf()];
    while let Some(folder) = pending.pop() {
        let entries = std::fs::read_dir(&folder)
            .with_context(|| format!("{}: cannot read", folder.display()))?;
        for entry in entries {
            let path = entry?.path();
            if path.is_dir() {
                pending.push(path);
            } else if path.file_name().is_some_and(|n| n != LOCK_FILE) {
                let bytes = std::fs::read(&path)
                    .with_context(|| format!("{}: cannot read", path.display()))?;
                files.push((path.strip_prefix(dir)?.to_path_buf(), bytes));
            }
        }
    }
    files.sort();
    Ok(files)
}

/// One explorer: read back when finished, otherwise run or resumed with the evaluation on
/// every battery at every checkpoint; its rows are saved as `checkpoints.csv` when it ends,
/// after its per-object rows and its calibration bins at the last checkpoint.
fn run_one(
    config: &Comparison,
    unit: &RunUnit,
    dir: &Path,
    batteries: &[Scored],
    progress: &ProgressBar,
    python: Option<PythonStrategies>,
) -> Result<(Vec<MetricRow>, Vec<BinRow>)> {
    let (entry, seed) = (&config.strategies[unit.entry], unit.seed);
    let name = entry.name.clone();
    let finished = dir.join(CHECKPOINTS_FILE);
    let by_object = dir.join(OBJECTS_FILE);
    let calibration = dir.join(RELIABILITY_FILE);
    if finished.exists() {
        progress.inc(config.trials);
        let mut rows = read_run_metrics(&finished, &name)?;
        rows.extend(read_run_metrics(&by_object, &name)?);
        return Ok((rows, read_bins(&calibration)?));
    }
    let explorer_config = config.explorer(unit.entry, seed);
    let checkpoints = config.effective_checkpoints();
    let mut rows: Vec<MetricRow> = Vec::new();
    let mut object_rows: Vec<MetricRow> = Vec::new();
    let mut bin_rows: Vec<BinRow> = Vec::new();
    let mut observe = |c: &Checkpoint<GraspWorld>| -> Result<()> {
        let trials = c.explorer.trials();
        let t = trials.len() as u64;
        if c.record.is_some() {
            progress.inc(1);
        }
        // The last checkpoint is scored after finish()'s final refit: on the model that
        // model.json saves, so `afford eval --model` of it gives the same row.
        let last = t == config.trials;
        if !checkpoints.contains(&t) || last != c.finished || rows.iter().any(|r| r.trials == t) {
            return Ok(());
        }
        let model = c.explorer.model();
        let row = |metric: &str, value: f64| MetricRow {
            strategy: name.clone(),
            seed,
            trials: t,
            metric: metric.to_string(),
            value,
        };
        for Scored {
            battery,
            descriptors,
        } in batteries
        {
            for (metric, value) in battery.score(model, descriptors)? {
                rows.push(row(&metric, value));
            }
            if last {
                for (metric, value) in battery.score_by_object(model, descriptors)? {
                    object_rows.push(row(&metric, value));
                }
                let bins = battery.calibration(model, descriptors)?;
                bin_rows.extend(BinRow::of(&battery.name, &bins));
            }
        }
        let mut push = |metric: &str, value: f64| rows.push(row(metric, value));
        if t > 0 {
            push(&SUCCESS_RATE.name(None), success_rate(trials));
        }
        push(
            &ACTIVE_FEATURES.name(None),
            model.active_features().len() as f64,
        );
        Ok(())
    };
    let bars = explore_run::Bars {
        trials: &ProgressBar::hidden(),
        screen: progress,
    };
    match (&entry.callable, python) {
        (Some(callable), Some(strategies)) if entry.is_python() => {
            let foreign = ForeignStrategy {
                strategy: strategies(&name, seed)?,
                callable: callable.clone(),
            };
            explore_run::run_foreign(dir, &explorer_config, foreign, true, bars, &mut observe)?
        }
        _ => explore_run::run(dir, &explorer_config, true, bars, &mut observe)?,
    };
    sort_rows(&mut rows, std::slice::from_ref(&name));
    sort_rows(&mut object_rows, &[name]);
    // The per-object rows and the bins first: a run is finished when its checkpoints.csv
    // exists.
    write_run_metrics(&by_object, &object_rows)?;
    write_bins(&calibration, &bin_rows)?;
    write_run_metrics(&finished, &rows)?;
    rows.extend(object_rows);
    Ok((rows, bin_rows))
}
