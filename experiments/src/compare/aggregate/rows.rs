//! The rows of `metrics.csv` and `aggregate.csv`, their order, and the names of statistics.

use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};

use crate::compare::stats::Estimate;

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

/// The statistic name of the probability of improvement over `baseline`.
pub fn improvement_statistic(baseline: &str) -> String {
    format!("p_beats_{baseline}")
}

/// An aggregate row of `cell` (strategy, trials, metric).
pub(in crate::compare) fn row(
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
