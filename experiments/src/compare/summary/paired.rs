//! The sections of `summary.md` that compare entries: the learning and earning views, each entry's numbers beside its paired difference with the baseline and the Holm-corrected verdict, and the per-object tables.
//!
//! The text calls an entry better or worse than the baseline only where [`verdicts`] separates
//! them; everywhere else it says that the data do not separate them at this number of seeds and
//! gives the half-width of the paired interval. When the seeds are too few for any sign-flip p
//! to pass Holm's first threshold (2/2^n > α/K), it gives no verdict at all and says so. Nothing
//! here ranks by point estimates.

use std::fmt::Write as _;

use super::{SummaryInput, number, with_arrow, with_interval};
use crate::compare::effects::{Verdict, compared_metrics, verdicts};
use crate::compare::stats::{Power, pairs_for_level, smallest_sign_flip_p};
use crate::metrics::{self, GREEDY_P, MSE, Namespace, SUCCESS_RATE, auc_name};

/// A difference with its sign (`+0.012`, `-0.0300`).
fn signed(x: f64) -> String {
    if x > 0.0 {
        format!("+{}", number(x))
    } else {
        number(x)
    }
}

/// Half the width of a paired interval.
fn half_width(v: &Verdict) -> f64 {
    (v.difference.ci_high - v.difference.ci_low) / 2.0
}

/// The power the power lines assume.
const POWER: f64 = 0.8;

/// The difference the power lines ask the seeds needed for, in the metric's units.
const TARGET_DIFFERENCE: f64 = 0.02;

/// What the seeds of a set of verdicts can reach under Holm's correction.
struct Reach {
    /// Seeds (pairs) of the comparisons (the most any of them has).
    n: usize,
    /// Comparisons Holm corrects over.
    k: usize,
    /// The smallest sign-flip p-value `n` pairs can give.
    floor: f64,
    /// Holm's first (strictest) threshold, α / K.
    threshold: f64,
}

impl Reach {
    fn of(list: &[Verdict], alpha: f64) -> Self {
        let n = list.iter().map(|v| v.difference.n).max().unwrap_or(0);
        let k = list.len().max(1);
        Self {
            n,
            k: list.len(),
            floor: smallest_sign_flip_p(n),
            threshold: alpha / k as f64,
        }
    }

    /// Whether any comparison can pass Holm: the smallest p must pass its first threshold.
    fn possible(&self) -> bool {
        self.k == 0 || self.floor <= self.threshold
    }

    /// The sentence of seeds too few to separate anything (see the module doc).
    fn cannot(&self) -> String {
        let needed = pairs_for_level(self.threshold)
            .map_or("no seed count reaches it".to_string(), |m| {
                format!("at least {m} seeds are needed at this K")
            });
        format!(
            "{n} seeds cannot separate any pair at this K (K = {k} comparisons): the smallest \
             sign-flip p that {n} seeds can give, {floor}, is above Holm's first threshold \
             {threshold} (level / K), so no comparison below gets a verdict; {needed}.",
            n = self.n,
            k = self.k,
            floor = number(self.floor),
            threshold = number(self.threshold)
        )
    }
}

/// What one verdict says: `better`/`worse` when separated, otherwise `not separated` with the
/// half-width of its interval; no verdict when the seeds cannot separate anything.
fn conclusion(v: &Verdict, reach: &Reach) -> String {
    match (reach.possible(), v.separated, v.better) {
        (false, _, _) => format!("no verdict ({} seeds cannot separate)", reach.n),
        (true, true, true) => "**better**".to_string(),
        (true, true, false) => "**worse**".to_string(),
        (true, false, _) => format!("not separated (±{})", number(half_width(v))),
    }
}

impl SummaryInput<'_> {
    /// `p <value>`: a sign-flip p-value is never 0 (at least 2/2^n).
    fn p_text(&self, p: f64) -> String {
        format!("p {}", number(p))
    }

    /// A cell of a "vs baseline" column: the difference, its interval, its p-value and the
    /// conclusion.
    fn verdict_cell(&self, v: &Verdict, reach: &Reach) -> String {
        let d = v.difference;
        format!(
            "{} [{}, {}], {}: {}",
            signed(d.value),
            signed(d.ci_low),
            signed(d.ci_high),
            self.p_text(v.p_value),
            conclusion(v, reach)
        )
    }

    /// The batteries of the rows' metrics: those of the batteries' summaries first, in their
    /// order, then any other in order of name.
    pub(super) fn battery_names(&self) -> Vec<String> {
        let mut names: Vec<String> = self
            .rows
            .iter()
            .filter_map(|r| match metrics::parse(&r.metric) {
                Some((k, Some(b))) if k.namespace == Namespace::Eval => Some(b.to_string()),
                _ => None,
            })
            .collect();
        let known = |n: &String| self.batteries.iter().position(|b| b.name == *n);
        names.sort_by(|a, b| {
            (known(a).unwrap_or(usize::MAX), a).cmp(&(known(b).unwrap_or(usize::MAX), b))
        });
        names.dedup();
        names
    }

    /// A table of every entry's `statistic` of each of `metrics` at `last`, each followed by its
    /// verdict against the baseline.
    fn view_table(&self, last: u64, metrics: &[String], list: &[Verdict], reach: &Reach) -> String {
        if !self.rows.iter().any(|r| metrics.contains(&r.metric)) {
            return "No entry has these metrics.\n".to_string();
        }
        let mut header = vec!["entry".to_string()];
        for m in metrics {
            header.push(with_arrow(m));
            header.push(format!("vs `{}`", self.baseline));
        }
        let mut md = format!(
            "| {} |\n|{}\n",
            header.join(" | "),
            "---|".repeat(header.len())
        );
        for s in self.strategies {
            let mut cells = vec![format!("`{s}`")];
            for m in metrics {
                cells.push(
                    self.find(s, last, m, self.statistic)
                        .map_or("–".to_string(), with_interval),
                );
                let verdict = list.iter().find(|v| v.strategy == s && v.metric == m);
                cells.push(match verdict {
                    Some(v) => self.verdict_cell(v, reach),
                    None if s == self.baseline => "baseline".to_string(),
                    None => "–".to_string(),
                });
            }
            let _ = writeln!(md, "| {} |", cells.join(" | "));
        }
        md
    }

    /// The findings in words: every separated comparison with its numbers, or that none is, with
    /// the range of half-widths.
    fn findings(&self, list: &[Verdict], reach: &Reach) -> String {
        let seeds = self.seeds.len();
        let separated: Vec<String> = list
            .iter()
            .filter(|v| v.separated)
            .map(|v| {
                let d = v.difference;
                format!(
                    "`{}` is {} than `{}` on {} ({} [{}, {}], {})",
                    v.strategy,
                    if v.better { "better" } else { "worse" },
                    self.baseline,
                    v.metric,
                    signed(d.value),
                    signed(d.ci_low),
                    signed(d.ci_high),
                    self.p_text(v.p_value)
                )
            })
            .collect();
        let open: Vec<&Verdict> = list.iter().filter(|v| !v.separated).collect();
        let mut text = String::new();
        if !reach.possible() {
            text.push_str(&reach.cannot());
        } else if separated.is_empty() {
            let _ = write!(
                text,
                "No comparison separates an entry from `{}` at {seeds} seeds.",
                self.baseline
            );
        } else {
            let _ = write!(
                text,
                "Separated after the Holm correction: {}.",
                separated.join("; ")
            );
        }
        let widths = open.iter().map(|v| half_width(v));
        let (low, high) = widths.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), w| {
            (l.min(w), h.max(w))
        });
        if !open.is_empty() {
            let other = if reach.possible() { " other" } else { "" };
            let _ = write!(
                text,
                " The data do not separate the{other} {} comparisons at {seeds} seeds; their \
                 paired intervals have half-widths from {} to {} (in each metric's units).",
                open.len(),
                number(low),
                number(high)
            );
        }
        text
    }

    /// One line for the screen: how many paired comparisons the summary makes and which
    /// ones Holm's correction separates.
    pub(super) fn screen_verdicts(&self) -> String {
        if !self.strategies.iter().any(|s| s == self.baseline) {
            return format!(
                "No paired comparisons: the baseline {} did not run (summary.md).",
                self.baseline
            );
        }
        let compared = compared_metrics(&self.battery_names());
        let list = verdicts(
            self.rows,
            self.strategies,
            &compared,
            self.baseline,
            1.0 - self.confidence,
        );
        let separated: Vec<String> = list
            .iter()
            .filter(|v| v.separated)
            .map(|v| {
                let word = if v.better { "better" } else { "worse" };
                format!("{} {word} on {}", v.strategy, v.metric)
            })
            .collect();
        let reach = Reach::of(&list, 1.0 - self.confidence);
        let found = if self.seeds.len() < 2 {
            "none can separate with one seed (a paired comparison needs at least 2)".to_string()
        } else if !reach.possible() {
            format!(
                "{} seeds cannot separate any pair at this K (K = {}: smallest p {} > {})",
                reach.n,
                reach.k,
                number(reach.floor),
                number(reach.threshold)
            )
        } else if separated.is_empty() {
            "none separated".to_string()
        } else {
            format!("separated: {}", separated.join(", "))
        };
        format!(
            "Paired with {} over {} seeds, {} comparisons after Holm: {found} (summary.md).",
            self.baseline,
            self.seeds.len(),
            list.len()
        )
    }

    /// The sections "What the data show" (the rule and the findings), "Learning" (per battery:
    /// greedy_p and mse at the end and the area under the greedy_p curve), "Earning" (the
    /// explorer's success rate) and "Per object".
    pub(super) fn comparisons(&self, last: u64) -> String {
        let batteries = self.battery_names();
        let compared = compared_metrics(&batteries);
        let alpha = 1.0 - self.confidence;
        let list = verdicts(self.rows, self.strategies, &compared, self.baseline, alpha);
        let mut quantities: Vec<&str> = list.iter().map(|v| v.metric).collect();
        quantities.sort_unstable();
        quantities.dedup();
        let entries = self
            .strategies
            .iter()
            .filter(|s| *s != self.baseline)
            .count();
        let seeds = self.seeds.len();
        let reach = Reach::of(&list, alpha);
        let mut md = String::new();
        let _ = writeln!(
            md,
            "## What the data show\n\n\
             Every entry is compared with `{base}` seed by seed (seed i gives both the same \
             training scenes): the mean paired difference entry − `{base}` with its {conf:.0}% \
             percentile-bootstrap interval over the {seeds} seeds, and a two-sided sign-flip \
             permutation p-value (the share of the 2^n sign patterns of the n paired \
             differences whose mean is as far from zero as the observed one or farther; every \
             pattern up to 16 seeds, 20,000 seeded ones beyond). With {seeds} seeds the \
             smallest attainable p is {floor}. This summary makes {k} comparisons ({entries} \
             entries × {q} quantities: per battery greedy_p and mse after {last} trials and the \
             area under the greedy_p curve; the explorer's success rate). An entry is called \
             better or worse than `{base}` only where Holm's step-down procedure at level \
             {alpha:.3} over these {k} p-values rejects \"no difference\" (its first threshold \
             is {threshold}) and the interval excludes zero; everywhere else the data do not \
             separate the two at {seeds} seeds.\n\n{}\n\n{}",
            self.findings(&list, &reach),
            self.power_lines(&batteries, &list, &reach),
            base = self.baseline,
            conf = self.confidence * 100.0,
            k = list.len(),
            q = quantities.len(),
            floor = number(reach.floor),
            threshold = number(reach.threshold),
        );
        let _ = writeln!(
            md,
            "### Learning: the model at the end and the area under its curve\n\n\
             {} across seeds with {:.0}% intervals. The area `auc/…` is the trapezoid integral \
             of the run's learning curve over the trial counts divided by (last − first \
             checkpoint): the curve's mean height, higher when a strategy learns sooner.\n",
            self.statistic.to_uppercase(),
            self.confidence * 100.0
        );
        for b in &batteries {
            let greedy = GREEDY_P.name(Some(b));
            let metrics = [greedy.clone(), MSE.name(Some(b)), auc_name(&greedy)];
            let _ = writeln!(
                md,
                "Battery `{b}`:\n\n{}",
                self.view_table(last, &metrics, &list, &reach)
            );
        }
        let _ = writeln!(
            md,
            "### Earning: the explorer's own cumulative success\n\n{}",
            self.view_table(last, &[SUCCESS_RATE.name(None)], &list, &reach)
        );
        md.push_str(&self.per_object(last, &batteries));
        md
    }

    /// One power line per headline metric (each battery's greedy_p at the end), by the normal
    /// approximation of [`Power`] at Holm's first level α/K and 80% power: from the spread sd of
    /// the paired differences (the root mean square of the entries' sds), the smallest mean
    /// difference the n seeds separate, (z(1 − α/2K) + z(0.8)) · sd / √n, and the seeds needed
    /// to separate 0.02, ⌈((z(1 − α/2K) + z(0.8)) · sd / 0.02)²⌉ and at least the fewest whose
    /// sign-flip floor 2/2^n reaches α/K.
    fn power_lines(&self, batteries: &[String], list: &[Verdict], reach: &Reach) -> String {
        let power = Power {
            level: reach.threshold,
            power: POWER,
        };
        let mut md = String::new();
        for b in batteries {
            let metric = GREEDY_P.name(Some(b));
            let spreads: Vec<f64> = list
                .iter()
                .filter(|v| v.metric == metric && v.spread.is_finite())
                .map(|v| v.spread)
                .collect();
            if spreads.is_empty() || reach.n < 2 {
                continue;
            }
            if md.is_empty() {
                let _ = writeln!(
                    md,
                    "Power (normal approximation at Holm's first level {} and {:.0}% power, from \
                     the observed spread of the paired differences):\n",
                    number(reach.threshold),
                    POWER * 100.0
                );
            }
            let sd = (spreads.iter().map(|s| s * s).sum::<f64>() / spreads.len() as f64).sqrt();
            let (low, high) = spreads
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), s| {
                    (l.min(*s), h.max(*s))
                });
            let needed = power
                .pairs_needed(sd, TARGET_DIFFERENCE)
                .map_or("is out of reach".to_string(), |m| {
                    format!("needs about {m} seeds")
                });
            let _ = writeln!(
                md,
                "- {metric}: paired differences with `{}` have sd {} (root mean square over {} \
                 entries, from {} to {}); these {} seeds separate a mean difference of about {} \
                 or more; separating {} {needed}.",
                self.baseline,
                number(sd),
                spreads.len(),
                number(low),
                number(high),
                reach.n,
                number(power.detectable(sd, reach.n)),
                TARGET_DIFFERENCE,
            );
        }
        md
    }

    /// The per-object tables of every battery: greedy_p and mse by object, per entry, at
    /// `last` (means over seeds with their intervals); nothing for rows without per-object
    /// metrics.
    fn per_object(&self, last: u64, batteries: &[String]) -> String {
        let mut md = String::new();
        for b in batteries {
            for kind in [GREEDY_P, MSE] {
                let metric = kind.name(Some(b));
                let mut objects: Vec<&str> = self
                    .rows
                    .iter()
                    .filter_map(|r| match metrics::split_derived(&r.metric) {
                        (m, Some(object)) if m == metric && r.trials == last => Some(object),
                        _ => None,
                    })
                    .collect();
                objects.sort_unstable();
                objects.dedup();
                if objects.is_empty() {
                    continue;
                }
                if md.is_empty() {
                    let _ = writeln!(
                        md,
                        "### Per object after {last} trials\n\nEach battery metric on the \
                         scenes of one object alone: mean across seeds with {:.0}% intervals \
                         (not compared between entries: no verdict).\n",
                        self.confidence * 100.0
                    );
                }
                let _ = writeln!(md, "Battery `{b}`, {} by object:\n", with_arrow(&metric));
                let _ = writeln!(
                    md,
                    "| entry | {} |\n|{}",
                    objects.join(" | "),
                    "---|".repeat(objects.len() + 1)
                );
                for s in self.strategies {
                    let cells: Vec<String> = objects
                        .iter()
                        .map(|o| {
                            self.find(s, last, &metrics::object_name(&metric, o), "mean")
                                .map_or("–".to_string(), with_interval)
                        })
                        .collect();
                    let _ = writeln!(md, "| `{s}` | {} |", cells.join(" | "));
                }
                md.push('\n');
            }
        }
        md
    }
}
