//! Paired effects of every entry against the baseline: differences at the last checkpoint, areas under the learning curves, and the Holm-corrected verdicts the summary may state.
//!
//! Seed `s` of every entry sees the same training scenes (common random numbers), so an entry
//! is compared with the baseline seed by seed: per seed the difference `entry − baseline`, then
//! across the seeds both ran the mean difference with a percentile-bootstrap interval, the
//! probability of improvement and a two-sided sign-flip permutation p-value
//! ([`super::stats::sign_flip_p`]: exact over all 2^n sign patterns up to 16 seeds, 20,000
//! seeded patterns beyond). Every bootstrap of a metric at a checkpoint draws the same resample
//! indices whatever the entry (see [`super::stats::bootstrap_for`]), so the pairs stay
//! paired inside each resample too; the sign patterns are drawn from a branch of that seed.
//!
//! Rows added to `aggregate.csv`, all at the last checkpoint's trial count:
//! - `auc/eval/<battery>/<kind>` with `mean` and `iqm` for every entry: the normalised area
//!   under the run's learning curve, the trapezoid integral over the trial counts of the
//!   checkpoints divided by (last − first checkpoint), so it is on the scale of the metric (a
//!   run that learns sooner has the larger area of greedy_p and the smaller of mse).
//! - for every entry but the baseline, of every `eval/<battery>/<kind>`, of
//!   `explore/success_rate` (the earning view) and of every area: `diff_vs_<baseline>` (the
//!   mean paired difference entry − baseline in the metric's own units, with its interval),
//!   `p_beats_<baseline>` (the share of seeds where the entry does better, ties one half;
//!   "better" is lower for the kinds [`crate::metrics::KINDS`] marks lower-is-better: mse, ece,
//!   regret), `p_value_vs_<baseline>` (the sign-flip p-value of the mean difference: the share
//!   of the seeds' sign patterns whose |mean| reaches the observed one; at n seeds never below
//!   2/2^n; its interval is the value itself) and `sd_diff_vs_<baseline>` (the standard
//!   deviation of the paired differences, n − 1 in the denominator: the spread the summary's
//!   power lines start from; its interval is the value itself).
//!
//! The summary calls an entry better or worse than the baseline only where Holm's step-down
//! procedure at level 1 − confidence over the p-values of every comparison it makes
//! ([`verdicts`]) rejects "no difference"; identical entries (every paired difference zero)
//! have p = 1 and are never separated.

use std::collections::BTreeMap;

use super::aggregate::{AggregateRow, MetricRow, improvement_statistic, row, strategy_order};
use super::config::AnalysisConfig;
use super::stats::{Estimate, bootstrap_for, iqm, mean, standard_deviation};
use crate::metrics::{self, GREEDY_P, MSE, Namespace, SUCCESS_RATE, auc_name, lower_is_better};

/// The statistic name of the mean paired difference with `baseline`.
pub fn difference_statistic(baseline: &str) -> String {
    format!("diff_vs_{baseline}")
}

/// The statistic name of the two-sided sign-flip p-value of the difference with `baseline`.
pub fn p_value_statistic(baseline: &str) -> String {
    format!("p_value_vs_{baseline}")
}

/// The statistic name of the standard deviation of the paired differences with `baseline`.
pub fn spread_statistic(baseline: &str) -> String {
    format!("sd_diff_vs_{baseline}")
}

/// An estimate that is its own interval (a p-value, a spread).
fn exact(value: f64) -> Estimate {
    Estimate {
        value,
        low: value,
        high: value,
    }
}

/// The normalised area under a learning curve of (trials, value) points sorted by trials: the
/// trapezoid integral divided by (last − first trials); NaN for fewer than two trial counts.
pub fn normalised_auc(points: &[(u64, f64)]) -> f64 {
    let (Some(first), Some(last)) = (points.first(), points.last()) else {
        return f64::NAN;
    };
    if last.0 <= first.0 {
        return f64::NAN;
    }
    let area: f64 = points
        .windows(2)
        .map(|w| (w[1].0 - w[0].0) as f64 * (w[0].1 + w[1].1) / 2.0)
        .sum();
    area / (last.0 - first.0) as f64
}

/// Whether metric `name` is compared with the baseline: a battery metric or the explorer's
/// success rate (an area or a per-object name is neither).
fn is_paired(name: &str) -> bool {
    metrics::parse(name).is_some_and(|(k, _)| k.namespace == Namespace::Eval || *k == SUCCESS_RATE)
}

/// Whether a learning curve of `name` has an area row: the battery metrics.
fn has_area(name: &str) -> bool {
    metrics::parse(name).is_some_and(|(k, _)| k.namespace == Namespace::Eval)
}

/// The paired-effect rows of `rows` (see the module doc), entry by entry in order of first
/// appearance; none for a baseline that no row names.
pub fn effects(rows: &[MetricRow], analysis: &AnalysisConfig) -> Vec<AggregateRow> {
    // strategy -> metric -> seed -> (trials, value) sorted by trials
    type Curves<'a> = BTreeMap<&'a str, BTreeMap<u64, Vec<(u64, f64)>>>;
    let Some(last) = rows.iter().map(|r| r.trials).max() else {
        return Vec::new();
    };
    let mut curves: BTreeMap<&str, Curves> = BTreeMap::new();
    for r in rows.iter().filter(|r| is_paired(&r.metric)) {
        curves
            .entry(&r.strategy)
            .or_default()
            .entry(&r.metric)
            .or_default()
            .entry(r.seed)
            .or_default()
            .push((r.trials, r.value));
    }
    // strategy -> (metric name, seed -> value) of the compared quantities
    type Quantities = Vec<(String, BTreeMap<u64, f64>)>;
    let mut quantities: BTreeMap<&str, Quantities> = BTreeMap::new();
    for (&strategy, by_metric) in &mut curves {
        let list = quantities.entry(strategy).or_default();
        for (&metric, by_seed) in by_metric.iter_mut() {
            by_seed.values_mut().for_each(|c| c.sort_by_key(|p| p.0));
            let at_end: BTreeMap<u64, f64> = by_seed
                .iter()
                .filter_map(|(&s, c)| c.last().filter(|p| p.0 == last).map(|p| (s, p.1)))
                .collect();
            list.push((metric.to_string(), at_end));
            if has_area(metric) {
                let areas: BTreeMap<u64, f64> = by_seed
                    .iter()
                    .map(|(&s, c)| (s, normalised_auc(c)))
                    .filter(|(_, a)| a.is_finite())
                    .collect();
                if !areas.is_empty() {
                    list.push((auc_name(metric), areas));
                }
            }
        }
    }
    let baseline = quantities.get(analysis.baseline.as_str());
    let mut out = Vec::new();
    for strategy in strategy_order(rows) {
        let Some(list) = quantities.get(strategy.as_str()) else {
            continue;
        };
        for (metric, by_seed) in list {
            let cell = (strategy.as_str(), last, metric.as_str());
            let boot = bootstrap_for(analysis, metric, last);
            if metric.starts_with(metrics::AUC_PREFIX) {
                let values: Vec<f64> = by_seed.values().copied().collect();
                for (name, statistic) in [("mean", mean as fn(&[f64]) -> f64), ("iqm", iqm)] {
                    let e = boot.estimate(&values, statistic);
                    out.push(row(cell, name.to_string(), values.len(), e));
                }
            }
            let base = baseline.and_then(|l| l.iter().find(|(m, _)| m == metric));
            let (true, Some((_, base))) = (strategy != analysis.baseline, base) else {
                continue;
            };
            let (xs, ys): (Vec<f64>, Vec<f64>) = by_seed
                .iter()
                .filter_map(|(seed, &x)| base.get(seed).map(|&y| (x, y)))
                .unzip();
            let n = xs.len();
            let (difference, p) = boot.difference(&xs, &ys);
            let improvement = if lower_is_better(metric) == Some(true) {
                boot.improvement(&ys, &xs)
            } else {
                boot.improvement(&xs, &ys)
            };
            let baseline = &analysis.baseline;
            let spread: Vec<f64> = xs.iter().zip(&ys).map(|(x, y)| x - y).collect();
            let spread = exact(standard_deviation(&spread));
            out.push(row(cell, difference_statistic(baseline), n, difference));
            out.push(row(cell, improvement_statistic(baseline), n, improvement));
            out.push(row(cell, p_value_statistic(baseline), n, exact(p)));
            out.push(row(cell, spread_statistic(baseline), n, spread));
        }
    }
    out
}

/// Holm's step-down procedure at level `alpha`: whether each hypothesis (by its p-value) is
/// rejected. The k-th smallest p-value (k from 0) is rejected when it and every smaller one is
/// at most `alpha / (m − k)`; a NaN p-value is never rejected.
pub fn holm(p_values: &[f64], alpha: f64) -> Vec<bool> {
    let m = p_values.len();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| p_values[a].total_cmp(&p_values[b]));
    let mut rejected = vec![false; m];
    for (k, &i) in order.iter().enumerate() {
        if p_values[i] <= alpha / (m - k) as f64 {
            rejected[i] = true;
        } else {
            break;
        }
    }
    rejected
}

/// One comparison of the summary: an entry against the baseline on one quantity.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict<'a> {
    /// The entry.
    pub strategy: &'a str,
    /// The quantity compared (`eval/novel/greedy_p`, `auc/eval/novel/greedy_p`, …).
    pub metric: &'a str,
    /// The mean paired difference entry − baseline with its interval.
    pub difference: &'a AggregateRow,
    /// The two-sided sign-flip p-value.
    pub p_value: f64,
    /// The standard deviation of the paired differences (NaN when the rows lack it).
    pub spread: f64,
    /// Whether Holm's procedure over every verdict rejects "no difference".
    pub separated: bool,
    /// Whether the entry does better than the baseline (by the metric's direction).
    pub better: bool,
}

/// The quantities the summary compares, for the batteries `batteries`: per battery the model
/// at the end (greedy_p and mse) and the area under its greedy_p curve (learning), then the
/// explorer's success rate (earning).
pub fn compared_metrics(batteries: &[String]) -> Vec<String> {
    let mut names = Vec::new();
    for b in batteries {
        let greedy = GREEDY_P.name(Some(b));
        names.push(greedy.clone());
        names.push(MSE.name(Some(b)));
        names.push(auc_name(&greedy));
    }
    names.push(SUCCESS_RATE.name(None));
    names
}

/// The verdicts of every entry of `strategies` but the baseline on every metric of `metrics`
/// that `rows` hold a paired difference of, entry by entry, with Holm's correction at `alpha`
/// over all of them.
pub fn verdicts<'a>(
    rows: &'a [AggregateRow],
    strategies: &'a [String],
    metrics: &'a [String],
    baseline: &str,
    alpha: f64,
) -> Vec<Verdict<'a>> {
    let (difference, p_value) = (difference_statistic(baseline), p_value_statistic(baseline));
    let spread = spread_statistic(baseline);
    let find = |s: &str, m: &str, statistic: &str| {
        rows.iter()
            .find(|r| r.strategy == s && r.metric == m && r.statistic == statistic)
    };
    let mut list: Vec<Verdict> = Vec::new();
    for strategy in strategies.iter().filter(|s| *s != baseline) {
        for metric in metrics {
            let (Some(d), Some(p)) = (
                find(strategy, metric, &difference),
                find(strategy, metric, &p_value),
            ) else {
                continue;
            };
            let sign = if lower_is_better(metric) == Some(true) {
                -1.0
            } else {
                1.0
            };
            list.push(Verdict {
                strategy,
                metric,
                difference: d,
                p_value: p.value,
                spread: find(strategy, metric, &spread).map_or(f64::NAN, |r| r.value),
                separated: false,
                better: sign * d.value > 0.0,
            });
        }
    }
    let p_values: Vec<f64> = list.iter().map(|v| v.p_value).collect();
    for (v, rejected) in list.iter_mut().zip(holm(&p_values, alpha)) {
        // An interval that holds zero does not separate, whatever the p-value's rounding.
        let excludes_zero = v.difference.ci_low > 0.0 || v.difference.ci_high < 0.0;
        v.separated = rejected && excludes_zero;
    }
    list
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compare::aggregate::tests::synthetic;

    #[test]
    fn area_of_known_curves() {
        // A constant curve has its value as its area, whatever the spacing.
        assert_eq!(normalised_auc(&[(0, 0.4), (10, 0.4), (50, 0.4)]), 0.4);
        // A line from 0 to 1 over [0, 100]: area 1/2.
        assert_eq!(normalised_auc(&[(0, 0.0), (25, 0.25), (100, 1.0)]), 0.5);
        // Uneven spacing: (10·(0+1)/2 + 30·(1+1)/2) / 40 = 35/40.
        assert_eq!(normalised_auc(&[(0, 0.0), (10, 1.0), (40, 1.0)]), 0.875);
        assert!(normalised_auc(&[(5, 1.0)]).is_nan());
        assert!(normalised_auc(&[]).is_nan());
    }

    #[test]
    fn holm_steps_down_and_stops_at_the_first_failure() {
        // m = 4, alpha 0.05: thresholds 0.0125, 0.0167, 0.025, 0.05.
        assert_eq!(
            holm(&[0.01, 0.04, 0.015, 0.03], 0.05),
            [true, false, true, false]
        );
        assert_eq!(
            holm(&[0.001, 0.001, 0.001, 0.06], 0.05),
            [true, true, true, false]
        );
        // The smallest fails (0.03 > 0.05 / 2): nothing is rejected, even p values below 0.05.
        assert_eq!(holm(&[0.03, 0.04], 0.05), [false, false]);
        assert_eq!(holm(&[f64::NAN, 0.0], 0.05), [false, true]);
        assert!(holm(&[], 0.05).is_empty());
    }

    fn find<'a>(rows: &'a [AggregateRow], s: &str, m: &str, st: &str) -> &'a AggregateRow {
        rows.iter()
            .find(|r| r.strategy == s && r.metric == m && r.statistic == st)
            .unwrap_or_else(|| panic!("no {s} {m} {st}"))
    }

    #[test]
    fn paired_differences_on_synthetic_rows() {
        // 8 seeds: the fewest whose sign-flip floor 2/2^8 passes Holm's 0.05/6.
        let mut rows = synthetic(&["random", "greedy"], 8);
        // A copy of the baseline under another name.
        let copy: Vec<MetricRow> = rows
            .iter()
            .filter(|r| r.strategy == "random")
            .map(|r| MetricRow {
                strategy: "random-again".into(),
                ..r.clone()
            })
            .collect();
        rows.extend(copy);
        let analysis = AnalysisConfig::default();
        let out = effects(&rows, &analysis);
        let greedy = "eval/novel/greedy_p";
        // greedy's gain is 0.4 at 20 trials against random's 0.2, with the same noise: +0.2.
        let d = find(&out, "greedy", greedy, "diff_vs_random");
        assert!(
            (d.value - 0.2).abs() < 1e-12 && (d.ci_low - 0.2).abs() < 1e-12,
            "{d:?}"
        );
        assert_eq!((d.trials, d.n), (20, 8));
        assert_eq!(find(&out, "greedy", greedy, "p_beats_random").value, 1.0);
        // Eight seeds of one sign: the sign-flip floor 2/2^8 (the bootstrap said 0).
        assert_eq!(
            find(&out, "greedy", greedy, "p_value_vs_random").value,
            2.0 / 256.0
        );
        // Every seed gains the same: no spread.
        assert!(find(&out, "greedy", greedy, "sd_diff_vs_random").value < 1e-12);
        // Lower mse is better: greedy's is lower on every seed.
        assert_eq!(
            find(&out, "greedy", "eval/novel/mse", "p_beats_random").value,
            1.0
        );
        assert!(find(&out, "greedy", "eval/novel/mse", "diff_vs_random").value < 0.0);
        // Areas: random's greedy_p rises linearly by 0.2 over [0, 20] on top of 0.3 and a noise
        // below 0.05, so its area is 0.4 plus the noise; greedy's rises twice as fast.
        let own = find(&out, "random", "auc/eval/novel/greedy_p", "mean");
        assert!(own.value > 0.4 && own.value < 0.45, "{own:?}");
        let area = find(&out, "greedy", "auc/eval/novel/greedy_p", "diff_vs_random");
        assert!((area.value - 0.1).abs() < 1e-12, "{area:?}");
        // No area nor comparison of a metric without a direction, none of the baseline itself.
        assert!(!out.iter().any(|r| r.metric.contains("active_features")));
        assert!(
            !out.iter()
                .any(|r| r.strategy == "random" && r.statistic.contains("vs"))
        );
        // The copy: zero differences, p = 1, never separated.
        let same = find(&out, "random-again", greedy, "diff_vs_random");
        assert_eq!((same.value, same.ci_low, same.ci_high), (0.0, 0.0, 0.0));
        let strategies: Vec<String> = ["random", "greedy", "random-again"]
            .map(String::from)
            .into();
        let metrics = compared_metrics(&["novel".to_string()]);
        let list = verdicts(&out, &strategies, &metrics, "random", 0.05);
        // 2 entries × (greedy_p, mse, area of greedy_p); no success rate in the synthetic rows.
        assert_eq!(list.len(), 6);
        for v in &list {
            assert_eq!(v.separated, v.strategy == "greedy", "{v:?}");
            assert_eq!(v.better, v.strategy == "greedy", "{v:?}");
        }
        // At 6 seeds the same gains cannot pass Holm over 6 comparisons: 2/2^6 > 0.05/6.
        let rows = synthetic(&["random", "greedy"], 6);
        let out = effects(&rows, &analysis);
        let list = verdicts(&out, &strategies, &metrics, "random", 0.05);
        assert_eq!(list.len(), 3);
        assert!(list.iter().all(|v| !v.separated && v.p_value == 2.0 / 64.0));
    }
}
