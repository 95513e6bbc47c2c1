//! Every metric afford writes, named in one place: a table of kinds and the names built from them.
//!
//! A metric's name is built from parts: `<namespace>/<kind>` (`explore/success_rate`,
//! `model/active_features`), and for a battery metric `<namespace>/<battery>/<kind>`
//! (`eval/novel/greedy_p`, `eval/known/mse`; the unnamed form `eval/greedy_p` is what folders
//! written before batteries were named hold). The table
//! [`KINDS`] says what each kind measures, which direction is better and how its value at a
//! checkpoint is formed; the battery's evaluation, the explorer's `metrics.csv`, the summary,
//! the learning curves and `afford report` all take names and descriptions from it.

use afford_agent::TrialRecord;

/// The first part of a metric's name: what the metric is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Namespace {
    /// A model scored on a battery of scenes with ground truth.
    Eval,
    /// The exploring agent's own trials.
    Explore,
    /// The model's state.
    Model,
}

impl Namespace {
    /// The namespace as written in a name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Eval => "eval",
            Self::Explore => "explore",
            Self::Model => "model",
        }
    }
}

/// How one run's value of a metric is formed at a checkpoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Aggregation {
    /// The mean over the battery's scenes.
    MeanOverScenes,
    /// The mean over the battery's candidates.
    MeanOverCandidates,
    /// Over all trials so far.
    OverTrials,
    /// The current state (of the model or of the last trial).
    Current,
}

/// One kind of metric.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MetricKind {
    /// The namespace.
    pub namespace: Namespace,
    /// The last part of the name.
    pub kind: &'static str,
    /// What it measures, in one line (the title of its learning curve).
    pub description: &'static str,
    /// Whether lower is better; `None` when neither direction is.
    pub lower_is_better: Option<bool>,
    /// How a run's value at a checkpoint is formed.
    pub aggregation: Aggregation,
}

const fn kind(
    namespace: Namespace,
    kind: &'static str,
    description: &'static str,
    lower_is_better: Option<bool>,
    aggregation: Aggregation,
) -> MetricKind {
    MetricKind {
        namespace,
        kind,
        description,
        lower_is_better,
        aggregation,
    }
}

use Aggregation::{Current, MeanOverCandidates, MeanOverScenes, OverTrials};
use Namespace::{Eval, Explore, Model};

/// The true success probability at the candidate the model ranks first (ties share).
pub const GREEDY_P: MetricKind = kind(
    Eval,
    "greedy_p",
    "true success probability when exploiting the model",
    Some(false),
    MeanOverScenes,
);
/// Best true p in the scene − true p obtained by exploiting the model.
pub const REGRET: MetricKind = kind(
    Eval,
    "regret",
    "regret of exploiting the model: best p − p obtained",
    Some(true),
    MeanOverScenes,
);
/// (Posterior mean − true p)².
pub const MSE: MetricKind = kind(
    Eval,
    "mse",
    "mean squared error of the posterior mean vs. true p",
    Some(true),
    MeanOverCandidates,
);
/// Expected calibration error of the posterior mean.
pub const ECE: MetricKind = kind(
    Eval,
    "ece",
    "expected calibration error, 10 bins",
    Some(true),
    MeanOverCandidates,
);
/// Successes over trials so far.
pub const SUCCESS_RATE: MetricKind = kind(
    Explore,
    "success_rate",
    "the exploring agent's cumulative success rate",
    Some(false),
    OverTrials,
);
/// Successful trials so far.
pub const SUCCESSES: MetricKind = kind(
    Explore,
    "successes",
    "the exploring agent's successful trials",
    Some(false),
    OverTrials,
);
/// Invalid trials so far.
pub const INVALID: MetricKind = kind(
    Explore,
    "invalid",
    "the exploring agent's invalid trials",
    Some(true),
    OverTrials,
);
/// The posterior mean at the point chosen in the last trial.
pub const PREDICTED_P: MetricKind = kind(
    Explore,
    "predicted_p",
    "posterior mean at the chosen point",
    None,
    Current,
);
/// Points in the model.
pub const POINTS: MetricKind = kind(Model, "points", "points of the model", None, Current);
/// Active features of the last fit.
pub const ACTIVE_FEATURES: MetricKind = kind(
    Model,
    "active_features",
    "active features of the model",
    None,
    Current,
);
/// The leave-one-out loss of a fit.
pub const LOO_LOSS: MetricKind = kind(
    Model,
    "loo_loss",
    "leave-one-out loss of the bandwidth fit",
    Some(true),
    Current,
);
/// The optimiser's iterations of a fit.
pub const FIT_ITERATIONS: MetricKind = kind(
    Model,
    "fit_iterations",
    "iterations of the bandwidth fit",
    None,
    Current,
);
/// The negative log posterior at the mode of a logistic fit.
pub const NEG_LOG_POSTERIOR: MetricKind = kind(
    Model,
    "neg_log_posterior",
    "negative log posterior at the mode of the logistic fit",
    None,
    Current,
);
/// The prior precision of a logistic fit.
pub const PRIOR_PRECISION: MetricKind = kind(
    Model,
    "prior_precision",
    "prior precision of the logistic fit's standardised weights",
    None,
    Current,
);

/// Every kind, in the order of the summary's columns.
pub const KINDS: [MetricKind; 14] = [
    GREEDY_P,
    REGRET,
    MSE,
    ECE,
    SUCCESS_RATE,
    SUCCESSES,
    INVALID,
    PREDICTED_P,
    POINTS,
    ACTIVE_FEATURES,
    LOO_LOSS,
    FIT_ITERATIONS,
    NEG_LOG_POSTERIOR,
    PRIOR_PRECISION,
];

/// The objects of an unnamed battery (a folder written before batteries were named), for
/// descriptions.
const UNNAMED_BATTERY: &str = "novel objects";

/// The metric whose paired comparison with the baseline is reported, and that ranks the
/// strategies: [`GREEDY_P`] on the battery [`HEADLINE_BATTERY`].
pub const HEADLINE: MetricKind = GREEDY_P;

/// The battery of the [`HEADLINE`] metric: the novel objects, the paper's question of transfer.
pub const HEADLINE_BATTERY: &str = "novel";

/// The name of the headline metric (`eval/novel/greedy_p`).
pub fn headline() -> String {
    HEADLINE.name(Some(HEADLINE_BATTERY))
}

impl MetricKind {
    /// The metric's name: `<namespace>/<kind>`, or `<namespace>/<battery>/<kind>` for a
    /// battery metric of a named battery.
    pub fn name(&self, battery: Option<&str>) -> String {
        let namespace = self.namespace.as_str();
        match battery {
            Some(b) if self.namespace == Eval => format!("{namespace}/{b}/{}", self.kind),
            _ => format!("{namespace}/{}", self.kind),
        }
    }
}

/// The kind of metric `name` and its battery, when it is one of [`KINDS`].
pub fn parse(name: &str) -> Option<(&'static MetricKind, Option<&str>)> {
    let (namespace, rest) = name.split_once('/')?;
    let (battery, leaf) = match rest.rsplit_once('/') {
        Some((b, l)) => (Some(b), l),
        None => (None, rest),
    };
    let found = KINDS
        .iter()
        .find(|k| k.namespace.as_str() == namespace && k.kind == leaf)?;
    (battery.is_none() || found.namespace == Eval).then_some((found, battery))
}

/// What metric `name` measures, for titles: a battery metric names its battery; an unknown
/// name describes itself.
pub fn describe(name: &str) -> String {
    match parse(name) {
        Some((k, battery)) if k.namespace == Eval => {
            format!("{} ({})", k.description, battery.unwrap_or(UNNAMED_BATTERY))
        }
        Some((k, _)) => k.description.to_string(),
        None => name.to_string(),
    }
}

/// The prefix of a derived metric: the normalised area under the learning curve of the metric
/// that follows it (`auc/eval/novel/greedy_p`).
pub const AUC_PREFIX: &str = "auc/";

/// The separator of a per-object metric: `eval/<battery>/<kind>@<object>` is `<kind>` on the
/// battery's scenes of `<object>` alone. `@` cannot occur in a battery, kind or object name.
pub const OBJECT_SEPARATOR: char = '@';

/// The name of the normalised area under the learning curve of `metric`.
pub fn auc_name(metric: &str) -> String {
    format!("{AUC_PREFIX}{metric}")
}

/// The name of `metric` on the scenes of `object` alone (`eval/novel/mse@ball`).
pub fn object_name(metric: &str, object: &str) -> String {
    format!("{metric}{OBJECT_SEPARATOR}{object}")
}

/// Metric `name` without the area prefix and the object suffix, with its object: the metric
/// whose table entry describes it.
pub fn split_derived(name: &str) -> (&str, Option<&str>) {
    let base = name.strip_prefix(AUC_PREFIX).unwrap_or(name);
    match base.split_once(OBJECT_SEPARATOR) {
        Some((metric, object)) => (metric, Some(object)),
        None => (base, None),
    }
}

/// Whether `name` is measured at every checkpoint (a learning curve of its own), rather than
/// derived from one (an area under a curve) or a part of one (a per-object metric at the last
/// checkpoint).
pub fn is_curve(name: &str) -> bool {
    split_derived(name) == (name, None)
}

/// Whether lower is better for metric `name`, also for an area or a per-object metric (`None`
/// for neither or an unknown name). The one place that says so is [`KINDS`].
pub fn lower_is_better(name: &str) -> Option<bool> {
    parse(split_derived(name).0).and_then(|(k, _)| k.lower_is_better)
}

/// The position of metric `name` in [`KINDS`] (`None` for an unknown name).
pub fn position(name: &str) -> Option<usize> {
    let (found, _) = parse(name)?;
    KINDS.iter().position(|k| k == found)
}

/// Successes over `trials` (0 for no trial).
pub fn success_rate(trials: &[TrialRecord]) -> f64 {
    if trials.is_empty() {
        return 0.0;
    }
    let successes = trials.iter().filter(|r| r.success).count();
    successes as f64 / trials.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_built_from_their_parts() {
        assert_eq!(GREEDY_P.name(None), "eval/greedy_p");
        assert_eq!(GREEDY_P.name(Some("novel")), "eval/novel/greedy_p");
        assert_eq!(SUCCESS_RATE.name(Some("novel")), "explore/success_rate");
        assert_eq!(ACTIVE_FEATURES.name(None), "model/active_features");
        assert_eq!(parse("eval/novel/mse"), Some((&KINDS[2], Some("novel"))));
        assert_eq!(parse("model/x/points"), None);
        assert_eq!(parse("eval/bogus"), None);
        assert_eq!(headline(), "eval/novel/greedy_p");
    }

    #[test]
    fn descriptions_and_directions_come_from_the_table() {
        assert_eq!(
            describe("eval/ece"),
            "expected calibration error, 10 bins (novel objects)"
        );
        assert_eq!(
            describe("eval/known/ece"),
            "expected calibration error, 10 bins (known)"
        );
        assert_eq!(describe("other/x"), "other/x");
        assert_eq!(lower_is_better("eval/greedy_p"), Some(false));
        assert_eq!(lower_is_better("eval/mse"), Some(true));
        assert_eq!(lower_is_better("model/active_features"), None);
        assert_eq!(position("explore/success_rate"), Some(4));
    }

    #[test]
    fn derived_names_keep_their_metric_direction() {
        let mse = MSE.name(Some("novel"));
        assert_eq!(auc_name(&mse), "auc/eval/novel/mse");
        assert_eq!(object_name(&mse, "ball"), "eval/novel/mse@ball");
        assert_eq!(
            split_derived("eval/novel/mse@ball"),
            (mse.as_str(), Some("ball"))
        );
        assert_eq!(split_derived("auc/eval/novel/mse"), (mse.as_str(), None));
        assert_eq!(lower_is_better("auc/eval/novel/mse"), Some(true));
        assert_eq!(lower_is_better("eval/novel/greedy_p@ball"), Some(false));
        assert!(is_curve(&mse) && !is_curve("auc/eval/novel/mse"));
        assert!(!is_curve("eval/novel/mse@ball"));
        // A derived name is not a metric of the table itself.
        assert_eq!(parse("eval/novel/mse@ball"), None);
    }
}
