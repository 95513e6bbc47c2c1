//! `metrics.csv`, a run's own metrics file and `aggregate.csv` on disk.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use super::rows::{AggregateRow, MetricRow};
use crate::io::write_atomic;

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
