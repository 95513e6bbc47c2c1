//! `summary.md`: what the paired comparisons with the baseline show (learning and earning views, per-object tables; see `paired.rs`), then every metric at the last checkpoint with its interval, and the model error against each battery's noise floor.
//!
//! The text never calls one entry better than another from point estimates: only the
//! Holm-corrected paired comparisons of [`super::effects`] may.

mod paired;

use std::fmt::Write as _;

use super::aggregate::{AggregateRow, improvement_statistic};
use super::battery::evaluate::BatterySummary;
use super::curves::file_stem;
use super::reliability::{self, RunBins};
use crate::metrics::{self, ECE, HEADLINE_BATTERY, MSE, headline, lower_is_better};

/// The metric's name with its better direction (`eval/novel/mse ↓`).
fn with_arrow(metric: &str) -> String {
    match lower_is_better(metric) {
        Some(true) => format!("{metric} ↓"),
        Some(false) => format!("{metric} ↑"),
        None => metric.to_string(),
    }
}

/// What the summary is about.
pub struct SummaryInput<'a> {
    /// Strategies in configuration order.
    pub strategies: &'a [String],
    /// The seeds that contributed.
    pub seeds: &'a [u64],
    /// The aggregate rows.
    pub rows: &'a [AggregateRow],
    /// The statistic of the ranking (`iqm` or `mean`).
    pub statistic: &'a str,
    /// Coverage of the intervals.
    pub confidence: f64,
    /// The baseline of the probability of improvement.
    pub baseline: &'a str,
    /// The batteries' summaries (none when unknown).
    pub batteries: &'a [BatterySummary],
    /// The comparison folders the metrics came from (shown when more than one).
    pub sources: &'a [String],
    /// The runs' calibration bins at the last checkpoint (none when the runs are not at hand).
    pub bins: &'a [RunBins],
    /// Each entry's learner, as `(entry, text)`: the model family, and for Thompson sampling
    /// which form it took (empty when unknown).
    pub learners: &'a [(String, String)],
}

/// A number for the text: three decimals, three significant digits when small, `–` for NaN.
pub(super) fn number(x: f64) -> String {
    if x.is_nan() {
        "–".to_string()
    } else if x.abs() >= 100.0 {
        format!("{x:.1}")
    } else if x != 0.0 && x.abs() < 0.1 {
        // Three significant digits for small values such as a noise floor of 0.00712.
        let decimals = (2 - x.abs().log10().floor() as i64).clamp(3, 8) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.3}")
    }
}

/// A row's value with its interval.
pub(super) fn with_interval(r: &AggregateRow) -> String {
    format!(
        "{} [{}, {}]",
        number(r.value),
        number(r.ci_low),
        number(r.ci_high)
    )
}

/// Seeds as a short text: `0–7` when consecutive, a list otherwise.
fn seed_text(seeds: &[u64]) -> String {
    match (seeds.first(), seeds.last()) {
        (Some(first), Some(last)) if last - first + 1 == seeds.len() as u64 => {
            if first == last {
                format!("{first}")
            } else {
                format!("{first}–{last}")
            }
        }
        _ => seeds
            .iter()
            .map(u64::to_string)
            .collect::<Vec<_>>()
            .join(", "),
    }
}

impl SummaryInput<'_> {
    /// The row of `statistic` of `metric` for `strategy` at `trials`.
    pub(super) fn find(
        &self,
        strategy: &str,
        trials: u64,
        metric: &str,
        statistic: &str,
    ) -> Option<&AggregateRow> {
        self.rows.iter().find(|r| {
            r.strategy == strategy
                && r.trials == trials
                && r.metric == metric
                && r.statistic == statistic
        })
    }

    fn metrics(&self) -> Vec<&str> {
        let mut metrics: Vec<&str> = self
            .rows
            .iter()
            .map(|r| r.metric.as_str())
            .filter(|m| metrics::is_curve(m))
            .collect();
        metrics.sort_by_key(|m| (metrics::position(m).unwrap_or(usize::MAX), *m));
        metrics.dedup();
        metrics
    }

    /// Strategies sorted by the ranking statistic of the headline metric at `last`, best first;
    /// strategies without it keep their order at the end.
    fn ranking(&self, last: u64) -> Vec<&String> {
        let headline = headline();
        let score = |s: &str| {
            self.find(s, last, &headline, self.statistic)
                .map_or(f64::NEG_INFINITY, |r| r.value)
        };
        let mut order: Vec<&String> = self.strategies.iter().collect();
        order.sort_by(|a, b| score(b).total_cmp(&score(a)));
        order
    }

    /// The final model error of each battery against its noise floor, in one sentence each:
    /// the range across entries, with no ranking (the paired comparisons say which differ).
    fn error_sentences(&self, last: u64) -> String {
        let mut text = String::new();
        for b in self.batteries {
            let mse = MSE.name(Some(&b.name));
            let values: Vec<f64> = self
                .strategies
                .iter()
                .filter_map(|s| self.find(s, last, &mse, self.statistic).map(|r| r.value))
                .collect();
            let low = values.iter().copied().fold(f64::INFINITY, f64::min);
            let high = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            if values.is_empty() {
                continue;
            }
            let _ = write!(
                text,
                "After {last} trials the entries' {mse} lies between {} and {} ({}), against a \
                 noise floor of {} from the battery's own truth estimates. ",
                number(low),
                number(high),
                self.statistic.to_uppercase(),
                number(b.noise_floor)
            );
        }
        text.trim_end().to_string()
    }

    /// The section "Headroom": per battery, the random pick, the ceiling of a learner trained
    /// on the truth and the best candidate, and the share of the gap between random and the
    /// ceiling that each entry's greedy_p closes at `last`.
    fn headroom(&self, last: u64) -> String {
        let mut md = String::new();
        for b in self.batteries {
            let Some(ceiling) = b.ceiling else { continue };
            let metric = metrics::GREEDY_P.name(Some(&b.name));
            // With several worlds, each battery scores only the entries of its own.
            let rows: Vec<(&String, &AggregateRow)> = self
                .strategies
                .iter()
                .filter(|s| b.entries.is_empty() || b.entries.contains(s))
                .filter_map(|s| Some((s, self.find(s, last, &metric, self.statistic)?)))
                .collect();
            if rows.is_empty() {
                continue;
            }
            if md.is_empty() {
                let _ = writeln!(
                    md,
                    "
## Headroom after {last} trials
"
                );
            }
            let random = b.mean_p;
            let gap = ceiling - random;
            let _ = writeln!(
                md,
                "Battery `{}`{}: a random pick gets {metric} {}, a logistic model trained on \
                 the truth of the other objects {} (the ceiling), the best candidate {}.",
                b.name,
                if b.entries.is_empty() {
                    String::new()
                } else {
                    format!(" (the world of {})", b.entries.join(", "))
                },
                number(random),
                number(ceiling),
                number(b.mean_best_p)
            );
            let half_width = rows
                .iter()
                .map(|(_, r)| 0.5 * (r.ci_high - r.ci_low))
                .fold(0.0, f64::max);
            if gap <= half_width {
                let _ = writeln!(
                    md,
                    "The ceiling is within the entries' intervals (half-width up to {}) of the \
                     random pick: no strategy can separate on this battery.",
                    number(half_width)
                );
            }
            let shares: Vec<String> = rows
                .iter()
                .map(|(s, r)| format!("`{s}` {}", number((r.value - random) / gap)))
                .collect();
            let _ = writeln!(
                md,
                "Share of the gap from random to the ceiling closed ({}): {}.
",
                self.statistic.to_uppercase(),
                shares.join(", ")
            );
        }
        md
    }

    /// The section "Calibration": per battery, each entry's ECE at `last` across seeds with
    /// its interval and, from its seeds' calibration bins pooled, the pooled ECE and the mean
    /// prediction minus the mean true p (positive: it over-predicts), with the battery's
    /// reliability diagram.
    fn calibration(&self, last: u64) -> String {
        let with_bins = reliability::batteries(self.bins);
        let mut md = String::new();
        for b in self.battery_names() {
            let ece = ECE.name(Some(&b));
            if !self.rows.iter().any(|r| r.metric == ece) {
                continue;
            }
            if md.is_empty() {
                let _ = writeln!(
                    md,
                    "\n## Calibration after {last} trials\n\n\
                     ECE: Σ over 10 equal-width bins of the posterior mean of (bin's share of the \
                     candidates) × |mean prediction − mean true p|; {} across seeds with {:.0}% \
                     intervals. Pooled: every seed's bins of the entry added up, the ECE of \
                     those, and the mean prediction minus the mean true p over all their \
                     candidates (positive: the model over-predicts). Not compared between \
                     entries: no verdict.",
                    self.statistic.to_uppercase(),
                    self.confidence * 100.0
                );
            }
            let _ = writeln!(
                md,
                "\nBattery `{b}`:\n\n| entry | {} | pooled ECE | mean predicted − true |\n|---|---|---|---|",
                with_arrow(&ece)
            );
            let pooled = reliability::pooled(self.bins, self.strategies, &b);
            for (i, s) in self.strategies.iter().enumerate() {
                let own = self
                    .find(s, last, &ece, self.statistic)
                    .map_or("–".to_string(), with_interval);
                let (pooled_ece, bias) = match pooled.iter().find(|(j, _)| *j == i) {
                    Some((_, bins)) => {
                        let n = bins.iter().map(|b| b.count).sum::<u64>().max(1) as f64;
                        let gap: f64 = bins.iter().map(|b| (b.predicted - b.truth).abs()).sum();
                        let bias: f64 = bins.iter().map(|b| b.predicted - b.truth).sum();
                        (number(gap / n), number(bias / n))
                    }
                    None => ("–".to_string(), "–".to_string()),
                };
                let _ = writeln!(md, "| `{s}` | {own} | {pooled_ece} | {bias} |");
            }
            if with_bins.contains(&b) {
                let stem = reliability::file_stem(&b);
                let _ = writeln!(
                    md,
                    "\nReliability diagram (predicted vs true p in 10 bins with their counts, a \
                     panel per entry): [{stem}.png](figures/{stem}.png), \
                     [svg](figures/{stem}.svg)"
                );
            }
        }
        md
    }

    /// The one-screen form printed at the end of a command: the ranking with the headline
    /// metric, the probability of improvement and the model error, and the folder `dir`.
    pub fn screen(&self, dir: &std::path::Path) -> String {
        let (headline, mse) = (headline(), MSE.name(Some(HEADLINE_BATTERY)));
        let last = self.rows.iter().map(|r| r.trials).max().unwrap_or(0);
        let improvement = improvement_statistic(self.baseline);
        let cell = |s: &str, metric: &str, statistic: &str| {
            self.find(s, last, metric, statistic)
                .map_or("–".to_string(), with_interval)
        };
        let mut text = String::new();
        let _ = writeln!(
            text,
            "{} strategies × {} seeds × {last} trials, ranked by {headline} ({}, {:.0}% CI):",
            self.strategies.len(),
            self.seeds.len(),
            self.statistic.to_uppercase(),
            self.confidence * 100.0
        );
        let width = self
            .strategies
            .iter()
            .map(|s| s.len())
            .max()
            .unwrap_or(8)
            .max(8);
        let _ = writeln!(
            text,
            "  {:>4}  {:<width$}  {:<24}  {:<24}  {:<24}",
            "rank",
            "strategy",
            headline,
            format!("P(beats {})", self.baseline),
            mse
        );
        for (rank, s) in self.ranking(last).iter().enumerate() {
            let _ = writeln!(
                text,
                "  {:>4}  {:<width$}  {:<24}  {:<24}  {:<24}",
                rank + 1,
                s,
                cell(s, &headline, self.statistic),
                cell(s, &headline, &improvement),
                cell(s, &mse, self.statistic)
            );
        }
        let _ = writeln!(text, "{}", self.screen_verdicts());
        for b in self.batteries {
            let world = match b.entries.is_empty() {
                true => String::new(),
                false => format!(" (the world of {})", b.entries.join(", ")),
            };
            let _ = writeln!(
                text,
                "Battery {}{world}: {} scenes, {} candidates; {} noise floor {}.",
                b.name,
                b.scenes,
                b.candidates,
                MSE.name(Some(&b.name)),
                number(b.noise_floor)
            );
        }
        let _ = writeln!(
            text,
            "Folder: {} (summary.md, aggregate.csv, metrics.csv, figures/)",
            dir.display()
        );
        text
    }

    /// The Markdown text of `summary.md`.
    pub fn render(&self) -> String {
        let headline = headline();
        let mut md = String::new();
        let last = self.rows.iter().map(|r| r.trials).max().unwrap_or(0);
        let _ = writeln!(
            md,
            "# afford compare: {} strategies × {} seeds × {last} trials\n",
            self.strategies.len(),
            self.seeds.len()
        );
        let _ = writeln!(md, "Seeds: {}.", seed_text(self.seeds));
        if self.sources.len() > 1 {
            let _ = writeln!(md, "Merged from: {}.", self.sources.join(", "));
        }
        for b in self.batteries {
            let _ = writeln!(
                md,
                "Battery `{}`: {} scenes of {} objects, {} candidates with {} Monte-Carlo grasps \
                 each (mean true p {}, mean best p per scene {}); noise floor of {} \
                 (mean variance of the truth estimates): {}.",
                b.name,
                b.scenes,
                b.objects,
                b.candidates,
                b.truth_samples,
                number(b.mean_p),
                number(b.mean_best_p),
                MSE.name(Some(&b.name)),
                number(b.noise_floor)
            );
            if !b.entries.is_empty() {
                let _ = writeln!(
                    md,
                    "  Built in the world of {} (their `explore` overrides change the hand, \
                     noise, camera, channels or candidate rule, and so the ground truth): their \
                     `eval/{}/*` metrics are measured on this battery.",
                    b.entries
                        .iter()
                        .map(|e| format!("`{e}`"))
                        .collect::<Vec<_>>()
                        .join(", "),
                    b.name
                );
            }
        }
        if !self.learners.is_empty() {
            let learners: Vec<String> = self
                .learners
                .iter()
                .map(|(entry, text)| format!("`{entry}` {text}"))
                .collect();
            let _ = writeln!(md, "Learners: {}.", learners.join("; "));
        }
        let _ = writeln!(md, "\n{}", self.comparisons(last));
        let stat = self.statistic.to_uppercase();
        let _ = writeln!(
            md,
            "## Every metric after {last} trials\n\n{stat} across seeds with {:.0}% \
             percentile-bootstrap intervals, ranked by {headline}: the order of the point \
             estimates, which says no more than the paired comparisons above. P(beats {}) is \
             the probability that the strategy's {headline} exceeds `{}`'s on the same seed.\n",
            self.confidence * 100.0,
            self.baseline,
            self.baseline
        );
        let metrics = self.metrics();
        let improvement = improvement_statistic(self.baseline);
        let mut header = vec!["rank".to_string(), "strategy".to_string()];
        for m in &metrics {
            header.push(with_arrow(m));
            if *m == headline {
                header.push(format!("P(beats {})", self.baseline));
            }
        }
        let _ = writeln!(md, "| {} |", header.join(" | "));
        let _ = writeln!(md, "|{}", "---|".repeat(header.len()));
        let ranking = self.ranking(last);
        for (rank, s) in ranking.iter().enumerate() {
            let mut cells = vec![(rank + 1).to_string(), format!("`{s}`")];
            for m in &metrics {
                cells.push(
                    self.find(s, last, m, self.statistic)
                        .map_or("–".to_string(), with_interval),
                );
                if *m == headline {
                    cells.push(
                        self.find(s, last, m, &improvement)
                            .map_or("–".to_string(), with_interval),
                    );
                }
            }
            let _ = writeln!(md, "| {} |", cells.join(" | "));
        }
        let errors = self.error_sentences(last);
        if !errors.is_empty() {
            let _ = writeln!(md, "\n{errors}");
        }
        md.push_str(&self.headroom(last));
        md.push_str(&self.calibration(last));
        let _ = writeln!(md, "\n## Learning curves\n");
        for m in &metrics {
            let stem = file_stem(m);
            let _ = writeln!(
                md,
                "- {m}: [{stem}.png](figures/{stem}.png), [svg](figures/{stem}.svg)"
            );
        }
        md
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compare::aggregate::{aggregate, strategy_order, tests::synthetic};
    use crate::compare::config::AnalysisConfig;

    #[test]
    fn summary_ranks_and_quotes_numbers() {
        // 8 seeds: the fewest whose sign-flip floor 2/2^8 passes Holm's 0.05/6.
        let rows = synthetic(&["random", "greedy", "thompson"], 8);
        let agg = aggregate(&rows, &AnalysisConfig::default());
        let strategies = strategy_order(&rows);
        let battery = BatterySummary {
            name: "novel".into(),
            key: "k".into(),
            objects: 9,
            scenes: 27,
            candidates: 600,
            truth_samples: 24,
            mean_p: 0.3,
            mean_best_p: 0.7,
            noise_floor: 0.0071,
            entries: Vec::new(),
            ceiling: None,
        };
        let md = SummaryInput {
            strategies: &strategies,
            seeds: &[0, 1, 2, 3, 4, 5, 6, 7],
            rows: &agg,
            statistic: "iqm",
            confidence: 0.95,
            baseline: "random",
            batteries: std::slice::from_ref(&battery),
            sources: &[],
            bins: &[],
            learners: &[],
        }
        .render();
        let table_start = md.find("| 1 | `thompson`").expect(&md);
        assert!(md[table_start..].contains("| 3 | `random`"), "{md}");
        let best = agg
            .iter()
            .find(|r| {
                r.strategy == "thompson"
                    && r.trials == 20
                    && r.metric == "eval/novel/greedy_p"
                    && r.statistic == "iqm"
            })
            .unwrap();
        // Every seed gains the same in the synthetic rows: the paired intervals exclude zero.
        assert!(
            md.contains("`thompson` is better than `random` on eval/novel/greedy_p"),
            "{md}"
        );
        assert!(
            md.contains("This summary makes 6 comparisons (2 entries × 3"),
            "{md}"
        );
        assert!(!md.contains("exploits its model best"), "{md}");
        assert!(md.contains(&number(best.value)), "{md}");
        assert!(md.contains("0.00710"), "{md}");
        assert!(md.contains("Seeds: 0–7."));
        assert!(md.contains("the smallest attainable p is 0.00781"), "{md}");
        assert!(md.contains("p 0.00781: **better**"), "{md}");
        // The power line of the headline metric: every seed gains the same, so the spread is 0
        // and the sign-flip floor sets the seeds needed (2/2^n ≤ 0.05/6 from n = 8).
        assert!(
            md.contains("- eval/novel/greedy_p: paired differences with `random` have sd"),
            "{md}"
        );
        assert!(md.contains("separating 0.02 needs about 8 seeds"), "{md}");
    }

    #[test]
    fn too_few_seeds_give_no_verdict() {
        // Every seed gains the same, but 4 seeds' smallest sign-flip p, 2/2^4 = 0.125, cannot
        // pass Holm's 0.05/6 (the bootstrap called these separated with p = 0).
        let rows = synthetic(&["random", "greedy", "thompson"], 4);
        let agg = aggregate(&rows, &AnalysisConfig::default());
        let strategies = strategy_order(&rows);
        let input = SummaryInput {
            strategies: &strategies,
            seeds: &[0, 1, 2, 3],
            rows: &agg,
            statistic: "iqm",
            confidence: 0.95,
            baseline: "random",
            batteries: &[],
            sources: &[],
            bins: &[],
            learners: &[],
        };
        let md = input.render();
        assert!(
            md.contains("4 seeds cannot separate any pair at this K (K = 6 comparisons)"),
            "{md}"
        );
        assert!(md.contains("at least 8 seeds are needed at this K"), "{md}");
        assert!(md.contains("no verdict (4 seeds cannot separate)"), "{md}");
        assert!(
            !md.contains("**better**") && !md.contains("is better than"),
            "{md}"
        );
        let screen = input.screen(std::path::Path::new("out"));
        assert!(
            screen.contains("4 seeds cannot separate any pair at this K (K = 6"),
            "{screen}"
        );
    }

    #[test]
    fn identical_entries_are_never_separated() {
        let mut rows = synthetic(&["random"], 8);
        let copy: Vec<_> = rows
            .iter()
            .map(|r| crate::compare::aggregate::MetricRow {
                strategy: "random-again".into(),
                ..r.clone()
            })
            .collect();
        rows.extend(copy);
        let agg = aggregate(&rows, &AnalysisConfig::default());
        let strategies = strategy_order(&rows);
        let md = SummaryInput {
            strategies: &strategies,
            seeds: &[0, 1, 2, 3, 4, 5, 6, 7],
            rows: &agg,
            statistic: "iqm",
            confidence: 0.95,
            baseline: "random",
            batteries: &[],
            sources: &[],
            bins: &[],
            learners: &[],
        }
        .render();
        assert!(
            md.contains("No comparison separates an entry from `random` at 8 seeds."),
            "{md}"
        );
        assert!(md.contains("not separated (±0.000)"), "{md}");
        assert!(
            !md.contains("**better**") && !md.contains("**worse**"),
            "{md}"
        );
    }

    #[test]
    fn numbers_keep_three_significant_digits_when_small() {
        assert_eq!(number(0.00712), "0.00712");
        assert_eq!(number(0.0712), "0.0712");
        assert_eq!(number(0.712), "0.712");
        assert_eq!(number(0.0), "0.000");
        assert_eq!(number(151.0), "151.0");
    }

    #[test]
    fn seeds_are_shown_as_a_range_or_a_list() {
        assert_eq!(seed_text(&[3, 4, 5]), "3–5");
        assert_eq!(seed_text(&[0, 2]), "0, 2");
        assert_eq!(seed_text(&[4]), "4");
    }
}
