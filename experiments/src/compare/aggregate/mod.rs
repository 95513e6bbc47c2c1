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

mod csv_files;
mod rows;

use std::collections::BTreeMap;

use super::config::AnalysisConfig;
use super::effects::effects;
use super::stats::{bootstrap_for, iqm, mean};
pub use csv_files::{
    check_complete, read_aggregate, read_metrics, read_run_metrics, write_aggregate, write_metrics,
    write_run_metrics,
};
pub(in crate::compare) use rows::row;
pub use rows::{
    AggregateRow, MetricRow, check_unique, improvement_statistic, sort_rows, strategy_order,
};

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

#[cfg(test)]
pub(crate) mod tests {
    use std::path::Path;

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
