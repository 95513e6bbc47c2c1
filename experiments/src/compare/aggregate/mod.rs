//! The long metrics table of a comparison (`metrics.csv`) and its aggregation across seeds (`aggregate.csv`).
//!
//! `metrics.csv` has one row per strategy, seed, checkpoint and metric, sorted by the
//! strategy's position in the configuration, then seed, trials and metric name, so that the
//! file does not depend on the order in which runs finished. `aggregate.csv` has one row per
//! strategy, checkpoint, metric and statistic: `mean` and `iqm` across seeds with their
//! bootstrap intervals (also of the per-object metrics `eval/<battery>/<kind>@<object>`, which
//! the runs record at the last checkpoint only), followed by the rows of [`super::effects`]: at
//! the last checkpoint the areas under the learning curves (`auc/...`) and every entry's paired
//! effects against the baseline (`diff_vs_<baseline>`, `p_beats_<baseline>`,
//! `p_value_vs_<baseline>`, `sd_diff_vs_<baseline>`). Every bootstrap is seeded from the
//! analysis seed, the metric and the checkpoint, never from an entry's name.

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

use super::config::AnalysisConfig;
use super::effects::effects;
use super::stats::{Bootstrap, Estimate, iqm, mean};
use crate::io::write_atomic;

/// One row of `metrics.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetricRow {
    /// The strategy entry's name.
    pub strategy: String,
    /// The seed of the run.
    pub seed: u64,
    /// Trials done when the value was measured.
    pub trials: u64,
    /// Namespaced metric name (`eval/novel/greedy_p`).
    pub metric: String,
    /// The value.
    pub value: f64,
}

/// One row of `aggregate.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AggregateRow {
    /// The strategy entry's name.
    pub strategy: String,
    /// Trials done at the checkpoint.
    pub trials: u64,
    /// Namespaced metric name.
    pub metric: String,
    /// `mean`, `iqm`, or a paired effect against the baseline: `diff_vs_<baseline>`,
    /// `p_beats_<baseline>`, `p_value_vs_<baseline>`, `sd_diff_vs_<baseline>` (see
    /// [`super::effects`]).
    pub statistic: String,
    /// Number of seeds (pairs, for a probability of improvement).
    pub n: usize,
    /// The statistic on the data.
    pub value: f64,
    /// Lower end of the bootstrap interval.
    pub ci_low: f64,
    /// Upper end of the bootstrap interval.
    pub ci_high: f64,
}

/// The strategies of `rows` in order of first appearance (the configuration's order in a
/// sorted table).
pub fn strategy_order(rows: &[MetricRow]) -> Vec<String> {
    let mut order: Vec<String> = Vec::new();
    for row in rows {
        if !order.contains(&row.strategy) {
            order.push(row.strategy.clone());
        }
    }
    order
}

/// Sorts rows by the position of their strategy in `strategies`, then seed, trials and metric.
pub fn sort_rows(rows: &mut [MetricRow], strategies: &[String]) {
    let position = |s: &str| strategies.iter().position(|x| x == s).unwrap_or(usize::MAX);
    rows.sort_by(|a, b| {
        (
            position(&a.strategy),
            &a.strategy,
            a.seed,
            a.trials,
            &a.metric,
        )
            .cmp(&(
                position(&b.strategy),
                &b.strategy,
                b.seed,
                b.trials,
                &b.metric,
            ))
    });
}

/// Renders rows as CSV with a header; floats in their shortest round-trip form.
fn to_csv<T: Serialize>(rows: &[T]) -> Result<Vec<u8>> {
    let mut writer = csv::Writer::from_writer(Vec::new());
    for row in rows {
        writer.serialize(row)?;
    }
    writer.into_inner().context("cannot render CSV")
}

/// Parses CSV with a header into rows, each with its line, naming `path` and the line of a bad
/// record. afford ends every CSV file with a newline, so a file that does not is refused as
/// truncated (its last record may be cut inside a number and still parse).
fn from_csv_lines<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<Vec<(u64, T)>> {
    let bytes = std::fs::read(path).with_context(|| format!("{}: cannot read", path.display()))?;
    if bytes.last().is_some_and(|&b| b != b'\n') {
        let line = bytes.iter().filter(|&&b| b == b'\n').count() + 1;
        bail!(
            "{}:{line}: truncated: the file does not end with a newline",
            path.display()
        );
    }
    let mut reader = csv::Reader::from_reader(bytes.as_slice());
    let mut rows = Vec::new();
    let mut record = csv::StringRecord::new();
    let headers = reader
        .headers()
        .with_context(|| format!("{}:1: no header", path.display()))?
        .clone();
    loop {
        let at = |e: &csv::Error| {
            let line = e
                .position()
                .map_or(String::new(), |p| format!(":{}", p.line()));
            anyhow::anyhow!("{}{line}: {e}", path.display())
        };
        if !reader.read_record(&mut record).map_err(|e| at(&e))? {
            return Ok(rows);
        }
        let line = record.position().map_or(0, |p| p.line());
        let row = record.deserialize(Some(&headers)).map_err(|e| at(&e))?;
        rows.push((line, row));
    }
}

/// Parses CSV with a header into rows (see [`from_csv_lines`]).
fn from_csv<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<Vec<T>> {
    Ok(from_csv_lines(path)?.into_iter().map(|(_, r)| r).collect())
}

/// Writes `metrics.csv` atomically (rows as given: sort them first).
pub fn write_metrics(path: &Path, rows: &[MetricRow]) -> Result<()> {
    write_atomic(path, &to_csv(rows)?)
}

/// Reads a `metrics.csv`, refusing a truncated file and a value that is not a finite number,
/// naming the line.
pub fn read_metrics(path: &Path) -> Result<Vec<MetricRow>> {
    finite_rows(path, from_csv_lines::<MetricRow>(path)?)
}

/// One row of a run's own tables (`checkpoints.csv`, `objects.csv`): a [`MetricRow`] without
/// the entry's name, which the run's folder carries, so that two entries of one strategy under
/// different names write byte-identical run folders.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct RunMetricRow {
    seed: u64,
    trials: u64,
    metric: String,
    value: f64,
}

/// Writes a run's table of `rows` atomically, without their entry's name.
pub fn write_run_metrics(path: &Path, rows: &[MetricRow]) -> Result<()> {
    let rows: Vec<RunMetricRow> = rows
        .iter()
        .map(|r| RunMetricRow {
            seed: r.seed,
            trials: r.trials,
            metric: r.metric.clone(),
            value: r.value,
        })
        .collect();
    write_atomic(path, &to_csv(&rows)?)
}

/// Reads a run's table (see [`write_run_metrics`]) as the rows of entry `strategy`, refusing
/// what [`read_metrics`] refuses.
pub fn read_run_metrics(path: &Path, strategy: &str) -> Result<Vec<MetricRow>> {
    let rows = from_csv_lines::<RunMetricRow>(path)?
        .into_iter()
        .map(|(line, r)| {
            let row = MetricRow {
                strategy: strategy.to_string(),
                seed: r.seed,
                trials: r.trials,
                metric: r.metric,
                value: r.value,
            };
            (line, row)
        })
        .collect();
    finite_rows(path, rows)
}

/// `rows` of the file at `path` (with their lines), refusing a value that is not finite.
fn finite_rows(path: &Path, rows: Vec<(u64, MetricRow)>) -> Result<Vec<MetricRow>> {
    rows.into_iter()
        .map(|(line, row)| {
            if !row.value.is_finite() {
                bail!(
                    "{}:{line}: value = {}: not a finite number",
                    path.display(),
                    row.value
                );
            }
            Ok(row)
        })
        .collect()
}

/// Refuses `rows` (read from `path`) unless they hold exactly the runs `strategies` × `seeds`,
/// each with the same checkpoints and metrics: what a finished comparison writes, so a file
/// cut at a line boundary or with runs missing is found.
pub fn check_complete(
    rows: &[MetricRow],
    strategies: &[String],
    seeds: &[u64],
    path: &Path,
) -> Result<()> {
    let mut runs: BTreeMap<(&str, u64), Vec<(u64, &str)>> = BTreeMap::new();
    for r in rows {
        if !strategies.contains(&r.strategy) || !seeds.contains(&r.seed) {
            bail!(
                "{}: holds strategy {} seed {}, which its config.toml does not name",
                path.display(),
                r.strategy,
                r.seed
            );
        }
        runs.entry((r.strategy.as_str(), r.seed))
            .or_default()
            .push((r.trials, r.metric.as_str()));
    }
    let mut reference: Option<Vec<(u64, &str)>> = None;
    for strategy in strategies {
        for &seed in seeds {
            let Some(cells) = runs.get_mut(&(strategy.as_str(), seed)) else {
                bail!(
                    "{}: incomplete: no rows of strategy {strategy} seed {seed}",
                    path.display()
                );
            };
            cells.sort_unstable();
            match &reference {
                None => reference = Some(cells.clone()),
                Some(cells0) if cells0 != cells => bail!(
                    "{}: incomplete: strategy {strategy} seed {seed} has {} rows where strategy {} seed {} has {}",
                    path.display(),
                    cells.len(),
                    strategies[0],
                    seeds[0],
                    cells0.len()
                ),
                Some(_) => {}
            }
        }
    }
    Ok(())
}

/// Writes `aggregate.csv` atomically.
pub fn write_aggregate(path: &Path, rows: &[AggregateRow]) -> Result<()> {
    write_atomic(path, &to_csv(rows)?)
}

/// Reads an `aggregate.csv`.
pub fn read_aggregate(path: &Path) -> Result<Vec<AggregateRow>> {
    from_csv(path)
}

/// The statistic name of the probability of improvement over `baseline`.
pub fn improvement_statistic(baseline: &str) -> String {
    format!("p_beats_{baseline}")
}

/// The bootstrap of `metric` at checkpoint `trials`, seeded from the analysis seed, the metric
/// and the checkpoint alone: never from an entry's name, so every entry's interval of a cell
/// draws the same resample indices (paired by construction), an entry renamed keeps its
/// intervals, and a cell's interval does not depend on which other entries or metrics are
/// present.
pub(super) fn bootstrap_for(analysis: &AnalysisConfig, metric: &str, trials: u64) -> Bootstrap {
    let key = format!("{}\u{1f}{trials}\u{1f}{metric}", analysis.bootstrap_seed);
    Bootstrap {
        resamples: analysis.bootstrap_resamples as usize,
        confidence: analysis.confidence,
        seed: afford_seeds::Seed::labelled(&key).value(),
    }
}

/// An aggregate row of `cell` (strategy, trials, metric).
pub(super) fn row(
    (strategy, trials, metric): (&str, u64, &str),
    statistic: String,
    n: usize,
    e: Estimate,
) -> AggregateRow {
    AggregateRow {
        strategy: strategy.to_string(),
        trials,
        metric: metric.to_string(),
        statistic,
        n,
        value: e.value,
        ci_low: e.low,
        ci_high: e.high,
    }
}

/// Aggregates `rows` across seeds: per strategy (in order of first appearance), checkpoint and
/// metric, the mean and IQM with bootstrap intervals; then the paired effects against the
/// baseline and the areas under the learning curves ([`effects`]).
pub fn aggregate(rows: &[MetricRow], analysis: &AnalysisConfig) -> Vec<AggregateRow> {
    // strategy -> (trials, metric) -> seed -> value
    type Cells<'a> = BTreeMap<(u64, &'a str), BTreeMap<u64, f64>>;
    let mut by_strategy: BTreeMap<&str, Cells> = BTreeMap::new();
    for r in rows {
        by_strategy
            .entry(&r.strategy)
            .or_default()
            .entry((r.trials, &r.metric))
            .or_default()
            .insert(r.seed, r.value);
    }
    let mut out = Vec::new();
    for strategy in &strategy_order(rows) {
        for (&(trials, metric), by_seed) in &by_strategy[strategy.as_str()] {
            let values: Vec<f64> = by_seed.values().copied().collect();
            let boot = bootstrap_for(analysis, metric, trials);
            for (name, statistic) in [("mean", mean as fn(&[f64]) -> f64), ("iqm", iqm)] {
                let e = boot.estimate(&values, statistic);
                out.push(row(
                    (strategy, trials, metric),
                    name.to_string(),
                    values.len(),
                    e,
                ));
            }
        }
    }
    out.extend(effects(rows, analysis));
    out
}

/// Checks that `rows` hold at most one value per strategy, seed, checkpoint and metric,
/// naming the first repeated cell.
pub fn check_unique(rows: &[MetricRow]) -> Result<()> {
    let mut seen = std::collections::BTreeSet::new();
    for r in rows {
        if !seen.insert((&r.strategy, r.seed, r.trials, &r.metric)) {
            bail!(
                "two values for strategy {} seed {} trials {} metric {}",
                r.strategy,
                r.seed,
                r.trials,
                r.metric
            );
        }
    }
    Ok(())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A synthetic comparison: `strategies` × `seeds` × checkpoints 0, 10, 20 of three metrics,
    /// with strategy index i learning faster for larger i.
    pub(crate) fn synthetic(strategies: &[&str], seeds: u64) -> Vec<MetricRow> {
        let mut rows = Vec::new();
        for (i, s) in strategies.iter().enumerate() {
            for seed in 0..seeds {
                for trials in [0u64, 10, 20] {
                    let noise = ((seed * 7 + trials) % 5) as f64 * 0.01;
                    let gain = (i as f64 + 1.0) * trials as f64 / 100.0;
                    for (metric, value) in [
                        ("eval/novel/greedy_p", 0.3 + gain + noise),
                        ("eval/novel/mse", 0.1 / (1.0 + gain) + noise),
                        ("model/active_features", 151.0 - trials as f64),
                    ] {
                        rows.push(MetricRow {
                            strategy: s.to_string(),
                            seed,
                            trials,
                            metric: metric.to_string(),
                            value,
                        });
                    }
                }
            }
        }
        rows
    }

    #[test]
    fn aggregates_hold_means_iqms_and_improvements() {
        let rows = synthetic(&["random", "greedy"], 4);
        let agg = aggregate(&rows, &AnalysisConfig::default());
        // 2 strategies × 3 checkpoints × 3 metrics × 2 statistics; areas of greedy_p and mse
        // (mean, iqm) for both; greedy's 4 paired statistics of 2 metrics and their areas.
        assert_eq!(agg.len(), 36 + 2 * 2 * 2 + 4 * 4);
        let find = |s: &str, t: u64, m: &str, st: &str| {
            agg.iter()
                .find(|r| r.strategy == s && r.trials == t && r.metric == m && r.statistic == st)
                .unwrap()
        };
        let values: Vec<f64> = rows
            .iter()
            .filter(|r| {
                r.strategy == "greedy" && r.trials == 10 && r.metric == "eval/novel/greedy_p"
            })
            .map(|r| r.value)
            .collect();
        let m = find("greedy", 10, "eval/novel/greedy_p", "mean");
        assert_eq!(m.value, mean(&values));
        assert!(m.ci_low <= m.value && m.value <= m.ci_high);
        assert_eq!(
            find("greedy", 10, "eval/novel/greedy_p", "iqm").value,
            iqm(&values)
        );
        let p = find("greedy", 20, "eval/novel/greedy_p", "p_beats_random");
        assert_eq!((p.value, p.n), (1.0, 4));
        assert_eq!(agg[0].strategy, "random");
    }

    #[test]
    fn intervals_do_not_depend_on_an_entry_name() {
        let rows = synthetic(&["random", "greedy"], 5);
        let renamed: Vec<MetricRow> = rows
            .iter()
            .map(|r| MetricRow {
                strategy: r.strategy.replace("greedy", "greedy-renamed"),
                ..r.clone()
            })
            .collect();
        let analysis = AnalysisConfig::default();
        let strip = |agg: Vec<AggregateRow>| -> Vec<(u64, String, String, f64, f64, f64)> {
            agg.into_iter()
                .map(|r| {
                    (
                        r.trials,
                        r.metric,
                        r.statistic,
                        r.value,
                        r.ci_low,
                        r.ci_high,
                    )
                })
                .collect()
        };
        assert_eq!(
            strip(aggregate(&rows, &analysis)),
            strip(aggregate(&renamed, &analysis))
        );
    }

    #[test]
    fn aggregation_does_not_depend_on_row_order() {
        let mut rows = synthetic(&["random", "greedy"], 3);
        let a = aggregate(&rows, &AnalysisConfig::default());
        rows.reverse();
        let order = ["random".to_string(), "greedy".to_string()];
        sort_rows(&mut rows, &order);
        assert_eq!(a, aggregate(&rows, &AnalysisConfig::default()));
    }

    #[test]
    fn csv_round_trips_exactly() {
        let dir = tempfile::tempdir().unwrap();
        let rows = synthetic(&["random", "ucb-k1"], 2);
        let path = dir.path().join("metrics.csv");
        write_metrics(&path, &rows).unwrap();
        assert_eq!(read_metrics(&path).unwrap(), rows);
        let agg = aggregate(&rows, &AnalysisConfig::default());
        let path = dir.path().join("aggregate.csv");
        write_aggregate(&path, &agg).unwrap();
        assert_eq!(read_aggregate(&path).unwrap(), agg);
    }

    #[test]
    fn truncated_or_non_finite_metrics_are_refused_naming_the_line() {
        let dir = tempfile::tempdir().unwrap();
        let rows = synthetic(&["random", "greedy"], 2);
        let path = dir.path().join("metrics.csv");
        write_metrics(&path, &rows).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let lines = text.lines().count();
        std::fs::write(&path, &text[..text.len() - 3]).unwrap();
        let err = read_metrics(&path).unwrap_err().to_string();
        assert!(
            err.contains(&format!("metrics.csv:{lines}: truncated")),
            "{err}"
        );
        let with_nan: String = text
            .lines()
            .enumerate()
            .map(|(i, l)| match i {
                2 => format!("{}NaN\n", &l[..l.rfind(',').unwrap() + 1]),
                _ => format!("{l}\n"),
            })
            .collect();
        std::fs::write(&path, with_nan).unwrap();
        let err = read_metrics(&path).unwrap_err().to_string();
        assert!(err.contains("metrics.csv:3: value = NaN"), "{err}");
    }

    #[test]
    fn a_missing_run_or_row_is_found() {
        let rows = synthetic(&["random", "greedy"], 2);
        let names = ["random".to_string(), "greedy".to_string()];
        let path = Path::new("metrics.csv");
        check_complete(&rows, &names, &[0, 1], path).unwrap();
        let err = check_complete(&rows, &names, &[0, 1, 2], path).unwrap_err();
        assert!(
            err.to_string()
                .contains("no rows of strategy random seed 2"),
            "{err}"
        );
        let err = check_complete(&rows[..rows.len() - 1], &names, &[0, 1], path).unwrap_err();
        assert!(err.to_string().contains("incomplete"), "{err}");
    }

    #[test]
    fn repeated_cells_are_named() {
        let mut rows = synthetic(&["random"], 1);
        rows.push(rows[0].clone());
        assert!(
            check_unique(&rows)
                .unwrap_err()
                .to_string()
                .contains("seed 0")
        );
    }
}
