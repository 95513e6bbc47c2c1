//! The report of a comparison: `aggregate.csv`, `summary.md` and the learning curves from its `metrics.csv`, and the merge of several comparison folders whose configurations agree apart from seeds and whose metrics have the same names (`afford report`).
//!
//! Shard folders ([`super::shard`]) merge by other rules: one configuration, every run unit in
//! exactly one folder, and a merged folder that holds what one `afford compare` writes
//! (`config.toml`, `battery.json`, `metrics.csv`, the report) apart from `runs/`.

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

use super::aggregate::{
    MetricRow, aggregate, check_complete, check_unique, read_metrics, sort_rows, write_aggregate,
    write_metrics,
};
use super::battery::evaluate::BatterySummary;
use super::config::CompareConfig;
use super::curves::Curves;
use super::reliability::{self, Diagram, RELIABILITY_FILE, RunBins, read_bins};
use super::shard::{SHARD_FILE, ShardRecord, check_cover};
use super::summary::SummaryInput;
use super::units::run_units;
use crate::io::{write_atomic, write_json_atomic};
use crate::metrics::{self, MSE};
use crate::run_folder::{CONFIG_FILE, first_difference, timestamp};
use crate::toml_config::load_toml;

/// The name of the batteries' summaries in a comparison folder.
pub const BATTERY_FILE: &str = "battery.json";

/// The long metrics table of a comparison folder (see [`super::aggregate`]).
pub const METRICS_FILE: &str = "metrics.csv";

/// The folder of the learning-curve figures inside a comparison or report folder.
pub const FIGURES_DIR: &str = "figures";

/// One comparison folder read back.
struct Source {
    dir: PathBuf,
    config: CompareConfig,
    rows: Vec<MetricRow>,
    /// The calibration bins of the runs whose folders it holds.
    bins: Vec<RunBins>,
    batteries: Vec<BatterySummary>,
    shard: Option<ShardRecord>,
}

fn read_source(dir: &Path) -> Result<Source> {
    let config_path = dir.join(CONFIG_FILE);
    if !config_path.exists() {
        bail!(
            "{}: not a comparison folder (no config.toml)",
            dir.display()
        );
    }
    let config: CompareConfig = load_toml(&config_path)?;
    let metrics_path = dir.join(METRICS_FILE);
    if !metrics_path.exists() {
        bail!(
            "{}: no metrics.csv (an unfinished comparison? finish it with `afford compare --resume --out {}`)",
            dir.display(),
            dir.display()
        );
    }
    let rows = read_metrics(&metrics_path)?;
    let shard = ShardRecord::read(dir)?;
    // A shard's runs are checked as a set, with the other shards'.
    if shard.is_none() {
        let strategies: Vec<String> = config.strategies.iter().map(|s| s.name.clone()).collect();
        check_complete(&rows, &strategies, &config.seed_list(), &metrics_path)?;
    }
    let battery_path = dir.join(BATTERY_FILE);
    let batteries = if battery_path.exists() {
        let text = std::fs::read_to_string(&battery_path)
            .with_context(|| format!("{}: cannot read", battery_path.display()))?;
        serde_json::from_str::<Summaries>(&text)
            .with_context(|| format!("{}: not a battery summary", battery_path.display()))?
            .into_list()
    } else {
        Vec::new()
    };
    let bins = source_bins(dir, &config, shard.as_ref())?;
    Ok(Source {
        dir: dir.to_path_buf(),
        config,
        rows,
        bins,
        batteries,
        shard,
    })
}

/// The calibration bins of the runs of `config` (of `shard`'s runs only, for a shard) that the
/// folder `dir` holds under `runs/`; none of a folder without them (a merged report's, or one
/// written before runs had bins).
fn source_bins(
    dir: &Path,
    config: &CompareConfig,
    shard: Option<&ShardRecord>,
) -> Result<Vec<RunBins>> {
    let mut bins = Vec::new();
    for unit in run_units(config) {
        if shard.is_some_and(|s| !s.runs.contains(&unit.id)) {
            continue;
        }
        let rows = read_bins(&dir.join("runs").join(&unit.id).join(RELIABILITY_FILE))?;
        if !rows.is_empty() {
            bins.push(RunBins {
                strategy: config.strategies[unit.entry].name.clone(),
                seed: unit.seed,
                rows,
            });
        }
    }
    Ok(bins)
}

/// The bins of every source, each run once (the first source's when two hold it).
fn pooled_bins(sources: &[Source]) -> Vec<RunBins> {
    let mut bins: Vec<RunBins> = Vec::new();
    for run in sources.iter().flat_map(|s| &s.bins) {
        if !bins
            .iter()
            .any(|b| b.strategy == run.strategy && b.seed == run.seed)
        {
            bins.push(run.clone());
        }
    }
    bins
}

/// `battery.json`: a list of battery summaries, or the one summary of a folder written before
/// batteries were named.
#[derive(Deserialize)]
#[serde(untagged)]
enum Summaries {
    Named(Vec<BatterySummary>),
    Unnamed(BatterySummary),
}

impl Summaries {
    fn into_list(self) -> Vec<BatterySummary> {
        match self {
            Self::Named(list) => list,
            Self::Unnamed(one) => vec![one],
        }
    }
}

/// The metric names of `rows`, sorted, without repeats.
fn metric_names(rows: &[MetricRow]) -> std::collections::BTreeSet<&str> {
    rows.iter().map(|r| r.metric.as_str()).collect()
}

/// The first metric name (in sorted order) that one of `a` and `b` has and the other lacks,
/// with whether `a` is the one that has it.
fn first_metric_difference<'a>(
    a: &std::collections::BTreeSet<&'a str>,
    b: &std::collections::BTreeSet<&'a str>,
) -> Option<(&'a str, bool)> {
    a.symmetric_difference(b)
        .next()
        .map(|name| (*name, a.contains(name)))
}

/// The configuration as TOML with the seed keys removed: what must agree for a merge.
fn without_seeds(config: &CompareConfig) -> Result<toml::Value> {
    let mut value = toml::Value::try_from(config)?;
    if let Some(table) = value.as_table_mut() {
        table.remove("seeds");
        table.remove("base_seed");
    }
    Ok(value)
}

/// The files a report wrote.
#[derive(Debug, Serialize)]
pub struct ReportFiles {
    /// `aggregate.csv`.
    pub aggregate: PathBuf,
    /// `summary.md`.
    pub summary: PathBuf,
    /// The learning curves, PNG and SVG.
    pub figures: Vec<PathBuf>,
}

/// Aggregates `rows` (sorted) of a comparison with `config` and writes `aggregate.csv`,
/// `summary.md`, one learning-curve figure per metric and, from the runs' calibration `bins`,
/// one reliability diagram per battery into `dir`; returns the summary's one-screen form and
/// the files.
pub fn write_report(
    dir: &Path,
    rows: &[MetricRow],
    bins: &[RunBins],
    config: &CompareConfig,
    batteries: &[BatterySummary],
    sources: &[String],
) -> Result<(String, ReportFiles)> {
    let strategies: Vec<String> = config
        .strategies
        .iter()
        .map(|s| s.name.clone())
        .filter(|s| rows.iter().any(|r| r.strategy == *s))
        .collect();
    let mut seeds: Vec<u64> = rows.iter().map(|r| r.seed).collect();
    seeds.sort_unstable();
    seeds.dedup();
    let analysis = &config.analysis;
    let agg = aggregate(rows, analysis);
    let aggregate_path = dir.join("aggregate.csv");
    write_aggregate(&aggregate_path, &agg)?;
    let learners = learners(config);
    let summary = SummaryInput {
        strategies: &strategies,
        seeds: &seeds,
        rows: &agg,
        statistic: analysis.curve_statistic.name(),
        confidence: analysis.confidence,
        baseline: &analysis.baseline,
        batteries,
        sources,
        bins,
        learners: &learners,
    };
    let summary_path = dir.join("summary.md");
    write_atomic(&summary_path, summary.render().as_bytes())?;
    // Areas and per-object metrics have one value per run, not a curve.
    let mut metrics: Vec<&str> = agg
        .iter()
        .map(|r| r.metric.as_str())
        .filter(|m| metrics::is_curve(m))
        .collect();
    metrics.sort_unstable();
    metrics.dedup();
    let floor_label = "battery noise floor";
    let mut figures = Vec::new();
    for metric in metrics {
        // The noise floor of `eval/<battery>/mse` is that battery's.
        let reference = match metrics::parse(metric) {
            Some((kind, Some(name))) if *kind == MSE => batteries
                .iter()
                .find(|b| b.name == name)
                .map(|b| (b.noise_floor, floor_label)),
            _ => None,
        };
        let curves = Curves {
            metric,
            statistic: analysis.curve_statistic.name(),
            confidence: analysis.confidence,
            strategies: &strategies,
            rows: &agg,
            reference,
        };
        figures.extend(curves.write(&dir.join(FIGURES_DIR))?);
    }
    let last = rows.iter().map(|r| r.trials).max().unwrap_or(0);
    for battery in reliability::batteries(bins) {
        let diagram = Diagram {
            battery: &battery,
            trials: last,
            strategies: &strategies,
            runs: bins,
        };
        figures.extend(diagram.write(&dir.join(FIGURES_DIR))?);
    }
    let files = ReportFiles {
        aggregate: aggregate_path,
        summary: summary_path,
        figures,
    };
    Ok((summary.screen(dir), files))
}

/// What `afford report` records about a merge in `report.json`.
#[derive(Serialize)]
struct MergeRecord<'a> {
    sources: &'a [String],
    seeds: Vec<u64>,
}

/// Merges the comparison folders `dirs` and writes their report into `out` (default: the folder
/// itself when one is given, `runs/report__<timestamp>` for several); returns the one-screen
/// summary.
pub fn merge(dirs: &[PathBuf], out: Option<&Path>) -> Result<String> {
    let sources = dirs
        .iter()
        .map(|d| read_source(d))
        .collect::<Result<Vec<_>>>()?;
    if sources.iter().any(|s| s.shard.is_some()) {
        return merge_shards(&sources, out);
    }
    let first = &sources[0];
    let reference = without_seeds(&first.config)?;
    for other in &sources[1..] {
        if let Some(key) = first_difference(&reference, &without_seeds(&other.config)?, "") {
            bail!(
                "{}: cannot merge with {}: the configurations differ at key '{key}' (only seeds may differ)",
                other.dir.display(),
                first.dir.display()
            );
        }
    }
    let first_metrics = metric_names(&first.rows);
    for other in &sources[1..] {
        if let Some((name, in_first)) =
            first_metric_difference(&first_metrics, &metric_names(&other.rows))
        {
            let (has, lacks) = if in_first {
                (first, other)
            } else {
                (other, first)
            };
            bail!(
                "{}: cannot merge with {}: the metric names differ: '{name}' is in {} but not in {}",
                other.dir.display(),
                first.dir.display(),
                has.dir.join(METRICS_FILE).display(),
                lacks.dir.join(METRICS_FILE).display()
            );
        }
    }
    let (mut rows, _) = pooled_rows(&sources);
    rows.dedup();
    check_unique(&rows).context("the folders disagree")?;
    if rows.is_empty() {
        bail!("{}: metrics.csv holds no rows", first.dir.display());
    }
    let names: Vec<String> = sources
        .iter()
        .map(|s| s.dir.display().to_string())
        .collect();
    let (out, is_source) = output_folder(&sources, out)?;
    if !is_source {
        write_metrics(&out.join(METRICS_FILE), &rows)?;
        if !first.batteries.is_empty() {
            write_json_atomic(&out.join(BATTERY_FILE), &first.batteries)?;
        }
        let mut seeds: Vec<u64> = rows.iter().map(|r| r.seed).collect();
        seeds.sort_unstable();
        seeds.dedup();
        write_json_atomic(
            &out.join("report.json"),
            &MergeRecord {
                sources: &names,
                seeds,
            },
        )?;
    }
    let bins = pooled_bins(&sources);
    let (screen, _) = write_report(&out, &rows, &bins, &first.config, &first.batteries, &names)?;
    Ok(screen)
}

/// Every metric row of `sources`, sorted in the first source's entry order, and the names of
/// those entries.
fn pooled_rows(sources: &[Source]) -> (Vec<MetricRow>, Vec<String>) {
    let strategies: Vec<String> = sources[0]
        .config
        .strategies
        .iter()
        .map(|s| s.name.clone())
        .collect();
    let mut rows: Vec<MetricRow> = sources.iter().flat_map(|s| s.rows.clone()).collect();
    sort_rows(&mut rows, &strategies);
    (rows, strategies)
}

/// The folder a merge of `sources` writes into, and whether it is the one source itself;
/// refuses one of several sources or another comparison's folder.
fn output_folder(sources: &[Source], out: Option<&Path>) -> Result<(PathBuf, bool)> {
    let out = match (out, sources.len()) {
        (Some(out), _) => out.to_path_buf(),
        (None, 1) => sources[0].dir.clone(),
        (None, _) => PathBuf::from("runs").join(format!("report__{}", timestamp())),
    };
    let is_source = sources.iter().any(|s| same_folder(&s.dir, &out));
    if is_source && sources.len() > 1 {
        bail!(
            "--out {}: is one of the merged folders; its metrics.csv would no longer match its aggregate, choose another --out",
            out.display()
        );
    }
    if !is_source && out.join(CONFIG_FILE).exists() {
        bail!(
            "{}: holds a comparison of its own; choose another --out",
            out.display()
        );
    }
    Ok((out, is_source))
}

/// What `afford report` records about a merge of shards in `report.json`.
#[derive(Serialize)]
struct ShardMergeRecord {
    /// Each shard (`K/N`) with its folder.
    shards: Vec<(String, String)>,
    runs: usize,
}

/// Merges shard folders of one comparison into `out` (see the module's documentation): the
/// same `config.toml`, `battery.json`, `metrics.csv`, `aggregate.csv`, `summary.md` and figures
/// as one `afford compare` of that configuration.
fn merge_shards(sources: &[Source], out: Option<&Path>) -> Result<String> {
    let first = &sources[0];
    let mut folders = Vec::with_capacity(sources.len());
    for source in sources {
        let Some(record) = &source.shard else {
            bail!(
                "{}: not a shard folder (no {SHARD_FILE}); shards merge only with shards of their comparison",
                source.dir.display()
            );
        };
        if let Some(key) = first_difference(
            &toml::Value::try_from(&first.config)?,
            &toml::Value::try_from(&source.config)?,
            "",
        ) {
            bail!(
                "{}: not a shard of the comparison in {}: the configurations differ at key '{key}'",
                source.dir.display(),
                first.dir.display()
            );
        }
        if source.batteries != first.batteries {
            bail!(
                "{}: its {BATTERY_FILE} differs from that of {}: the shards were scored on different batteries",
                source.dir.display(),
                first.dir.display()
            );
        }
        folders.push((source.dir.clone(), record.clone()));
    }
    let runs = run_units(&first.config);
    check_cover(&runs, &folders)?;
    let (rows, strategies) = pooled_rows(sources);
    let merged = PathBuf::from(METRICS_FILE);
    check_complete(&rows, &strategies, &first.config.seed_list(), &merged)
        .context("the shards' metrics.csv files do not hold their runs")?;
    check_unique(&rows).context("the shards disagree")?;
    let (out, is_source) = output_folder(sources, out)?;
    if !is_source {
        let config_path = first.dir.join(CONFIG_FILE);
        let config_text = std::fs::read(&config_path)
            .with_context(|| format!("{}: cannot read", config_path.display()))?;
        write_atomic(&out.join(CONFIG_FILE), &config_text)?;
        write_json_atomic(&out.join(BATTERY_FILE), &first.batteries)?;
        write_json_atomic(
            &out.join("report.json"),
            &ShardMergeRecord {
                shards: folders
                    .iter()
                    .map(|(dir, r)| (r.shard.to_string(), dir.display().to_string()))
                    .collect(),
                runs: runs.len(),
            },
        )?;
    }
    write_metrics(&out.join(METRICS_FILE), &rows)?;
    let bins = pooled_bins(sources);
    let (screen, _) = write_report(&out, &rows, &bins, &first.config, &first.batteries, &[])?;
    Ok(screen)
}

fn same_folder(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}

/// Each entry's learner for the summary: the model family and, for Thompson sampling, its
/// form (exact with the logistic model's joint posterior, per-candidate Beta draws otherwise).
fn learners(config: &CompareConfig) -> Vec<(String, String)> {
    config
        .strategies
        .iter()
        .enumerate()
        .filter_map(|(i, entry)| {
            let model = config.explore_of(i).ok()?.learner.model;
            let thompson = match (entry.kind(), model) {
                ("thompson", afford_learner::ModelKind::BayesLogistic) => {
                    ", Thompson sampling exact (one draw of the weights per decision)"
                }
                ("thompson", _) => ", Thompson sampling by one Beta draw per candidate",
                _ => "",
            };
            Some((entry.name.clone(), format!("{}{thompson}", model.name())))
        })
        .collect()
}
