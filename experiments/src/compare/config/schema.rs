//! The configuration's keys, their defaults and what follows from them directly.

use std::path::Path;

use afford_agent::{CandidateParams, FeatureParams, LearnerParams, RefitSchedule};
use afford_env::EnvConfig;
use serde::{Deserialize, Serialize};

use crate::compare::battery::{BatteryConfig, BatterySpec, one_or_many};
use crate::run_folder::PYTHON_KIND;

/// Everything that determines the results of a comparison. Keys that do not change results
/// (thread count, cache folder, output folder) are command-line options only, so a comparison
/// can be resumed with different ones.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CompareConfig {
    /// Number of seeds per strategy (at least 1).
    pub seeds: u64,
    /// The first seed; seeds are `base_seed .. base_seed + seeds`.
    pub base_seed: u64,
    /// Grasp trials per run (at least 1).
    pub trials: u64,
    /// Trial counts at which the current model is evaluated on the battery; counts above
    /// `trials` are skipped and `trials` itself is always evaluated.
    pub checkpoints: Vec<u64>,
    /// The strategies compared, each a named entry.
    pub strategies: Vec<StrategyEntry>,
    /// The evaluation batteries (`[[battery]]`; an old single `[battery]` table is one
    /// battery named `novel`).
    #[serde(deserialize_with = "one_or_many")]
    pub battery: Vec<BatteryConfig>,
    /// Aggregation across seeds.
    pub analysis: AnalysisConfig,
    /// The explorer's settings shared by every run (world, candidates, refits, learner).
    pub explore: ExploreSettings,
}

/// The explorer's settings shared by every run of a comparison; the strategy, seed and trial
/// count of each run come from the comparison.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExploreSettings {
    /// Score candidates by the posterior averaged over the control noise.
    pub noise_aware: bool,
    /// Grasps per round (default 1, then not written out; see the agent's `batch`).
    #[serde(skip_serializing_if = "is_one")]
    pub batch: usize,
    /// The agent's candidate rule (also used for the battery's candidates).
    pub candidates: CandidateParams,
    /// When the bandwidths are refitted.
    pub refit: RefitSchedule,
    /// The learner's prior and fit effort.
    pub learner: LearnerParams,
    /// The descriptor channels (also the batteries'; not written out when the default).
    #[serde(skip_serializing_if = "FeatureParams::is_default")]
    pub features: FeatureParams,
    /// The world of the training runs (each battery uses it with its own objects).
    pub env: EnvConfig,
}

impl Default for ExploreSettings {
    fn default() -> Self {
        Self {
            noise_aware: false,
            batch: 1,
            candidates: CandidateParams::default(),
            refit: RefitSchedule::default(),
            learner: LearnerParams::default(),
            features: FeatureParams::default(),
            env: EnvConfig::default(),
        }
    }
}

fn is_one(batch: &usize) -> bool {
    *batch == 1
}

/// One strategy of a comparison: a name (its folder and legend label) and a kind with its
/// parameters, so the same kind can appear twice with different parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StrategyEntry {
    /// The label of the entry: letters, digits, `-` and `_` (for example `ucb-k3`).
    pub name: String,
    /// The acquisition strategy (one of the agent's names); defaults to `name`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<String>,
    /// κ of `ucb` (mean + κ·std); the agent's default when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kappa: Option<f64>,
    /// ε of `epsilon-greedy`; the agent's default when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub epsilon: Option<f64>,
    /// `[explore]` keys set for this entry alone, merged key by key over the shared ones
    /// (`explore.env.hand.opening = 0.16`: the same table layout as `[explore]`). An entry
    /// whose world (env, candidates, channels) differs is scored on batteries built in it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub explore: Option<toml::Table>,
    /// The qualified name of the Python callable of an entry of kind `python` (set by
    /// `afford.compare(strategies=...)`, which holds the callable itself).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub callable: Option<String>,
}

impl StrategyEntry {
    /// An entry of kind `name` with the agent's default parameters.
    pub fn named(name: &str) -> Self {
        Self {
            name: name.to_string(),
            kind: None,
            kappa: None,
            epsilon: None,
            explore: None,
            callable: None,
        }
    }

    /// Whether the entry is a strategy written in Python (kind [`PYTHON_KIND`]).
    pub fn is_python(&self) -> bool {
        self.kind() == PYTHON_KIND
    }

    /// Makes an overridden `explore.env.catalogue` relative to `base_dir` (the folder of the
    /// file that names it) absolute, as the shared one is.
    pub(super) fn resolve_paths(&mut self, base_dir: &Path) {
        let catalogue = self
            .explore
            .as_mut()
            .and_then(|t| t.get_mut("env")?.as_table_mut()?.get_mut("catalogue"));
        if let Some(toml::Value::String(file)) = catalogue {
            *file = afford_env::resolve_path(base_dir, Path::new(file))
                .display()
                .to_string();
        }
    }

    /// The acquisition strategy's name.
    pub fn kind(&self) -> &str {
        self.kind.as_deref().unwrap_or(&self.name)
    }
}

/// How results are aggregated across seeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AnalysisConfig {
    /// Bootstrap resamples per interval (at least 1).
    pub bootstrap_resamples: u64,
    /// Coverage of the intervals, strictly between 0 and 1.
    pub confidence: f64,
    /// Seed of the bootstrap.
    pub bootstrap_seed: u64,
    /// The entry every strategy is compared with on paired seeds (probability of improvement);
    /// none is computed when no entry has this name.
    pub baseline: String,
    /// The statistic drawn as the learning curve and used for the ranking.
    pub curve_statistic: CurveStatistic,
}

/// The statistic across seeds that the learning curves and the ranking use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CurveStatistic {
    /// The arithmetic mean.
    Mean,
    /// The interquartile mean (robust to a stray seed).
    Iqm,
}

impl CurveStatistic {
    /// The name used in `aggregate.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Mean => "mean",
            Self::Iqm => "iqm",
        }
    }
}

impl Default for CompareConfig {
    fn default() -> Self {
        Self {
            seeds: 11,
            base_seed: 0,
            trials: 50,
            checkpoints: vec![0, 10, 25, 50],
            strategies: default_strategies(),
            battery: BatteryConfig::defaults(),
            analysis: AnalysisConfig::default(),
            explore: ExploreSettings::default(),
        }
    }
}

/// The default study's entries: four strategies of the logistic learner with a turning hand
/// (4 yaws, every 4th pixel) and the depth channel beside saturation, and `paper`, Thompson
/// sampling in the paper's world (the shared `[explore]`).
fn default_strategies() -> Vec<StrategyEntry> {
    let table = |pairs: Vec<(&str, toml::Value)>| -> toml::Table {
        pairs.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
    };
    let turning = table(vec![
        (
            "candidates",
            toml::Value::Table(table(vec![
                ("yaws", toml::Value::Integer(4)),
                ("stride", toml::Value::Integer(4)),
            ])),
        ),
        (
            "features",
            toml::Value::Table(table(vec![(
                "channels",
                toml::Value::Array(vec!["saturation".into(), "depth".into()]),
            )])),
        ),
        (
            "learner",
            toml::Value::Table(table(vec![("model", "bayes-logistic".into())])),
        ),
    ]);
    let mut entries: Vec<StrategyEntry> = ["random", "thompson", "greedy", "max-variance"]
        .into_iter()
        .map(|name| StrategyEntry {
            explore: Some(turning.clone()),
            ..StrategyEntry::named(name)
        })
        .collect();
    entries.push(StrategyEntry {
        kind: Some("thompson".to_string()),
        ..StrategyEntry::named("paper")
    });
    entries
}

impl Default for AnalysisConfig {
    fn default() -> Self {
        Self {
            bootstrap_resamples: 2000,
            confidence: 0.95,
            bootstrap_seed: 0,
            baseline: "random".to_string(),
            curve_statistic: CurveStatistic::Iqm,
        }
    }
}

/// The most seeds of a comparison (its run folders are entries × seeds).
pub const MAX_SEEDS: u64 = 10_000;
/// The most trials of a run.
pub const MAX_TRIALS: u64 = 1_000_000;

impl CompareConfig {
    /// Everything that determines each battery in the world of `explore`, in configuration
    /// order: its settings, and the world and candidate rule with the battery's objects.
    pub fn battery_specs_in(&self, explore: &ExploreSettings) -> Vec<BatterySpec> {
        self.battery
            .iter()
            .map(|battery| BatterySpec {
                afford_version: env!("CARGO_PKG_VERSION").to_string(),
                simulation_code: env!("AFFORD_SIMULATION_FINGERPRINT").to_string(),
                battery: battery.clone(),
                candidates: explore.candidates,
                features: explore.features.clone(),
                env: EnvConfig {
                    objects: battery.objects.clone(),
                    ..explore.env.clone()
                },
            })
            .collect()
    }

    /// The batteries of the shared `[explore]` world (those of an entry without overrides of
    /// its world).
    pub fn battery_specs(&self) -> Vec<BatterySpec> {
        self.battery_specs_in(&self.explore)
    }

    /// The seeds of the comparison, in order.
    pub fn seed_list(&self) -> Vec<u64> {
        (self.base_seed..self.base_seed + self.seeds).collect()
    }

    /// The trial counts evaluated: the checkpoints up to `trials`, and `trials`, ascending and
    /// without repeats.
    pub fn effective_checkpoints(&self) -> Vec<u64> {
        let mut list: Vec<u64> = self
            .checkpoints
            .iter()
            .copied()
            .filter(|&c| c <= self.trials)
            .chain([self.trials])
            .collect();
        list.sort_unstable();
        list.dedup();
        list
    }
}
