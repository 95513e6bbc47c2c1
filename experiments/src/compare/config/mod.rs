//! The configuration of `afford compare`: strategies, seeds, trials, checkpoints, batteries, analysis, and the explorer's own settings.
//!
//! The embedded default ([`DEFAULT_TOML`], printed by `afford compare --print-config`) documents
//! every key and runs without any file. A file given with `--config` overrides the default key
//! by key (a missing key keeps its default); command-line flags override both.

use afford_agent::{
    CandidateParams, ExplorerConfig, FeatureParams, LearnerParams, RefitSchedule, StrategySpec,
    ValidExplorerConfig,
    acquisition::{DEFAULT_EPSILON, DEFAULT_KAPPA},
};
use afford_env::EnvConfig;
use serde::{Deserialize, Serialize};

use super::battery::{BatteryConfig, BatterySpec, one_or_many};
use crate::env_config::base_dir;
use crate::run_folder::PYTHON_KIND;
use crate::toml_config::{Invalid, Source, invalid, locate, parse_toml, within};
use anyhow::{Result, bail};
use std::path::{Path, PathBuf};

/// The embedded, commented default configuration.
pub const DEFAULT_TOML: &str = include_str!("default.toml");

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
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExploreSettings {
    /// Score candidates by the posterior averaged over the control noise.
    pub noise_aware: bool,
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
    fn resolve_paths(&mut self, base_dir: &Path) {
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
    /// Checks every value that serde cannot: ranges, names, duplicates. Strategy kinds and
    /// object names are checked against the agent and the catalogue elsewhere.
    pub fn check(&self) -> Result<(), Invalid> {
        within("seeds", self.seeds, 1, MAX_SEEDS)?;
        within("trials", self.trials, 1, MAX_TRIALS)?;
        if self.base_seed.checked_add(self.seeds).is_none() {
            return Err(invalid(
                "base_seed",
                self.base_seed,
                "base_seed + seeds overflows",
            ));
        }
        if self.strategies.is_empty() {
            return Err(invalid("strategies", "[]", "the list is empty"));
        }
        for (i, entry) in self.strategies.iter().enumerate() {
            check_name("strategies.name", &entry.name)?;
            if self.strategies[..i].iter().any(|e| e.name == entry.name) {
                return Err(invalid("strategies.name", &entry.name, "appears twice"));
            }
        }
        if let Some(problem) = self.explore.features.problem() {
            return Err(invalid("explore.features.channels", "", problem));
        }
        if self.battery.is_empty() {
            return Err(invalid("battery", "[]", "the list is empty"));
        }
        for (i, b) in self.battery.iter().enumerate() {
            let key = |leaf: &str| format!("battery[{i}].{leaf}");
            check_name(&key("name"), &b.name)?;
            if self.battery[..i].iter().any(|other| other.name == b.name) {
                return Err(invalid(&key("name"), &b.name, "appears twice"));
            }
            if b.objects.is_empty() {
                return Err(invalid(&key("objects"), "[]", "the list is empty"));
            }
            within(&key("poses"), b.poses, 1, 1_000)?;
            within(
                &key("candidates_per_scene"),
                b.candidates_per_scene,
                1,
                10_000,
            )?;
            within(&key("truth_samples"), b.truth_samples, 2, 100_000)?;
        }
        let a = &self.analysis;
        within(
            "analysis.bootstrap_resamples",
            a.bootstrap_resamples,
            1,
            1_000_000,
        )?;
        if !(a.confidence > 0.0 && a.confidence < 1.0) {
            return Err(invalid(
                "analysis.confidence",
                a.confidence,
                "must be strictly between 0 and 1",
            ));
        }
        Ok(())
    }

    /// Refuses an `analysis.baseline` that names nothing: neither an entry of the
    /// configuration nor one of the agent's strategies (which `--strategies` may select). A
    /// baseline that names something left out of the comparison computes no improvement.
    pub fn check_baseline(&self) -> Result<(), Invalid> {
        let baseline = &self.analysis.baseline;
        let named = StrategySpec::KNOWN.contains(&baseline.as_str())
            || self.strategies.iter().any(|e| e.name == *baseline);
        if named {
            return Ok(());
        }
        let entries: Vec<&str> = self.strategies.iter().map(|e| e.name.as_str()).collect();
        Err(invalid(
            "analysis.baseline",
            baseline,
            format!(
                "names no strategy; known: {}; entries of the configuration: {}",
                StrategySpec::KNOWN.join(", "),
                entries.join(", ")
            ),
        ))
    }

    /// The agent's strategy of `entry`: its kind with its parameters (the agent's defaults
    /// where absent); a parameter that the kind does not take is refused.
    /// A Python entry needs its `callable`; its explorer is configured with `random` (which
    /// takes no parameters), whose place the callable takes when the run is made.
    pub fn strategy_spec(&self, entry: &StrategyEntry) -> Result<StrategySpec, String> {
        let kind = entry.kind();
        if entry.is_python() && entry.callable.is_none() {
            return Err(format!(
                "kind {PYTHON_KIND}: the callable is given from Python: \
                 afford.compare(config, strategies={{\"{}\": callable}})",
                entry.name
            ));
        }
        if entry.callable.is_some() && !entry.is_python() {
            return Err(format!(
                "callable applies to kind {PYTHON_KIND}, not to {kind}"
            ));
        }
        let kind = if entry.is_python() { "random" } else { kind };
        let mut spec = StrategySpec::from_name(kind).map_err(|e| e.to_string())?;
        match &mut spec {
            StrategySpec::Ucb { kappa } => *kappa = entry.kappa.unwrap_or(DEFAULT_KAPPA),
            StrategySpec::EpsilonGreedy { epsilon } => {
                *epsilon = entry.epsilon.unwrap_or(DEFAULT_EPSILON);
            }
            _ => {}
        }
        if entry.kappa.is_some() && kind != "ucb" {
            return Err(format!("kappa applies to ucb, not to {kind}"));
        }
        if entry.epsilon.is_some() && kind != "epsilon-greedy" {
            return Err(format!("epsilon applies to epsilon-greedy, not to {kind}"));
        }
        spec.check().map_err(|e| e.to_string())?;
        Ok(spec)
    }

    /// The `[explore]` settings of entry `index`: the shared ones with the entry's overrides
    /// merged in, key by key, and read as `[explore]` is (unknown keys and wrong types are
    /// refused, named `strategies[index].explore.<key>`).
    pub fn explore_of(&self, index: usize) -> Result<ExploreSettings, Invalid> {
        let Some(overrides) = &self.strategies[index].explore else {
            return Ok(self.explore.clone());
        };
        let key = |path: &str| format!("strategies[{index}].explore.{path}");
        let mut merged = toml::Table::try_from(&self.explore)
            .map_err(|e| invalid(&key(""), "", e.to_string()))?;
        merge_tables(&mut merged, overrides);
        serde_path_to_error::deserialize(toml::Value::Table(merged)).map_err(|e| {
            let path = e.path().to_string();
            let problem = e.into_inner().message().trim().to_string();
            invalid(&key(&path), "", problem)
        })
    }

    /// The explorer configuration of every entry (run seed `base_seed`; each run sets its
    /// own), checked once by the agent and the env: an entry's strategy and overrides' errors
    /// name it, the shared settings' errors name `explore`.
    /// Each comes with the entry's merged `[explore]` settings, which decide its batteries.
    fn explorers(&self) -> Result<Vec<(ValidExplorerConfig, ExploreSettings)>, Invalid> {
        let explorer = |strategy: StrategySpec, e: &ExploreSettings| {
            ExplorerConfig {
                trials: self.trials as usize,
                seed: self.base_seed,
                noise_aware: e.noise_aware,
                strategy,
                candidates: e.candidates,
                refit: e.refit,
                learner: e.learner,
                features: e.features.clone(),
                env: e.env.clone(),
            }
            .validate()
        };
        let strategies = self
            .strategies
            .iter()
            .map(|entry| {
                self.strategy_spec(entry).map_err(|problem| Invalid {
                    key: "strategies.name".to_string(),
                    value: entry.name.clone(),
                    problem,
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        explorer(strategies[0], &self.explore).map_err(|e| refused("explore", e))?;
        strategies
            .into_iter()
            .enumerate()
            .map(|(index, strategy)| {
                let settings = self.explore_of(index)?;
                let valid = explorer(strategy, &settings)
                    .map_err(|e| refused(&format!("strategies[{index}].explore"), e))?;
                Ok((valid, settings))
            })
            .collect()
    }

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

/// The command-line flags that override keys of the configuration, as typed.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    /// `--seeds`.
    pub seeds: Option<i64>,
    /// `--base-seed`.
    pub base_seed: Option<i64>,
    /// `--trials`.
    pub trials: Option<i64>,
    /// `--strategies`: entry names of the configuration or the agent's strategy names.
    pub strategies: Option<Vec<String>>,
    /// `--catalogue`: the catalogue file, in place of `explore.env.catalogue`.
    pub catalogue: Option<PathBuf>,
    /// Python strategies (`afford.compare(strategies=...)`): entry names with their callables'
    /// qualified names, each completing the configuration's entry of kind `python` of that
    /// name or added after its entries.
    pub python: Vec<(String, String)>,
}

/// Where the configuration came from, for error lines.
pub struct Origin {
    /// The file, when one was given.
    pub file: Option<Source>,
    /// Keys set by flags, with the flag and its value as typed.
    pub flags: Vec<(&'static str, String)>,
}

impl Origin {
    /// Whether the configuration is the embedded default, untouched.
    pub fn is_default(&self) -> bool {
        self.file.is_none() && self.flags.is_empty()
    }

    /// One line naming where `invalid` came from: the flag, or the file and line.
    pub fn locate(&self, invalid: &Invalid) -> anyhow::Error {
        let key = &invalid.key;
        if let Some((flag, typed)) = self
            .flags
            .iter()
            .find(|(k, _)| key == k || key.starts_with(&format!("{k}.")))
        {
            return anyhow::anyhow!("{} {typed}: {}", flag_of(flag), invalid.problem);
        }
        locate(self.file.as_ref(), invalid)
    }
}

/// Refuses a `name` (of an entry or a battery) that is empty or holds other characters than
/// letters, digits, `-` and `_`: names become folder names and parts of metric names.
fn check_name(key: &str, name: &str) -> Result<(), Invalid> {
    let ok = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if ok {
        Ok(())
    } else {
        Err(invalid(
            key,
            name,
            "must be non-empty letters, digits, '-' or '_'",
        ))
    }
}

/// The flag that sets `key` (`base_seed` → `--base-seed`).
fn flag_of(key: &str) -> String {
    format!("--{}", key.replace('_', "-"))
}

/// The [`Invalid`] of an explorer refused by the agent, its key under `table` (`explore`, or
/// an entry's `strategies[i].explore`; `""` for an explorer's own config file) where the agent
/// names the parameter.
pub(crate) fn refused(table: &str, error: afford_agent::AgentError) -> Invalid {
    use afford_agent::AgentError;
    let under = |key: &str| match table {
        "" => key.to_string(),
        _ => format!("{table}.{key}"),
    };
    match error {
        AgentError::BadParameter { name, problem } => invalid(&under(name), "", problem),
        AgentError::Env(afford_env::EnvError::InvalidConfig {
            field,
            value,
            problem,
        }) => invalid(&under(&format!("env.{field}")), value, problem),
        other => invalid(table, "", other.to_string()),
    }
}

/// Merges `overrides` into `base`: tables key by key, any other value replaced whole.
fn merge_tables(base: &mut toml::Table, overrides: &toml::Table) {
    for (key, value) in overrides {
        match (base.get_mut(key), value) {
            (Some(toml::Value::Table(inner)), toml::Value::Table(over)) => {
                merge_tables(inner, over)
            }
            _ => {
                base.insert(key.clone(), value.clone());
            }
        }
    }
}

/// The entries named on the command line: entries of `entries`, or the agent's strategies with
/// default parameters.
fn select_strategies(entries: &[StrategyEntry], names: &[String]) -> Result<Vec<StrategyEntry>> {
    let known = StrategySpec::KNOWN;
    names
        .iter()
        .map(|name| {
            if let Some(entry) = entries.iter().find(|e| e.name == *name) {
                return Ok(entry.clone());
            }
            if known.contains(&name.as_str()) {
                return Ok(StrategyEntry::named(name));
            }
            let own: Vec<&str> = entries
                .iter()
                .map(|e| e.name.as_str())
                .filter(|n| !known.contains(n))
                .collect();
            let mut list = known.join(", ");
            if !own.is_empty() {
                list = format!("{list}; entries of the configuration: {}", own.join(", "));
            }
            bail!("--strategies: unknown strategy '{name}'; known: {list}")
        })
        .collect()
}

/// The configuration after the file at `path` (the embedded default without one) and the
/// flags, checked, with where it came from.
pub fn resolve(path: Option<&Path>, overrides: &Overrides) -> Result<(Comparison, Origin)> {
    let file = path.map(Source::read).transpose()?;
    resolve_source(file, path.map(base_dir), overrides)
}

/// [`resolve`] of a configuration text (`file`, the embedded default without one) whose
/// relative paths are relative to `base` (the Python package's dict configurations are
/// relative to the working directory).
pub fn resolve_source(
    file: Option<Source>,
    base: Option<&Path>,
    overrides: &Overrides,
) -> Result<(Comparison, Origin)> {
    let mut config: CompareConfig = match &file {
        Some(source) => source.parse()?,
        None => parse_toml(DEFAULT_TOML, "embedded default")?,
    };
    if let Some(base) = base {
        config.explore.env.resolve_paths(base);
        for entry in &mut config.strategies {
            entry.resolve_paths(base);
        }
    }
    for (name, callable) in &overrides.python {
        match config.strategies.iter_mut().find(|e| e.name == *name) {
            Some(entry) if entry.is_python() => entry.callable = Some(callable.clone()),
            Some(_) => bail!(
                "strategies: '{name}' is an entry of the configuration; give the Python \
                 strategy a name of its own"
            ),
            None => config.strategies.push(StrategyEntry {
                kind: Some(PYTHON_KIND.to_string()),
                callable: Some(callable.clone()),
                ..StrategyEntry::named(name)
            }),
        }
    }
    config
        .check_baseline()
        .map_err(|e| locate(file.as_ref(), &e))?;
    let mut flags = Vec::new();
    let mut count = |key: &'static str, value: Option<i64>| -> Result<Option<u64>> {
        let Some(v) = value else { return Ok(None) };
        flags.push((key, v.to_string()));
        u64::try_from(v)
            .map(Some)
            .map_err(|_| anyhow::anyhow!("{} {v}: must not be negative", flag_of(key)))
    };
    if let Some(n) = count("seeds", overrides.seeds)? {
        config.seeds = n;
    }
    if let Some(b) = count("base_seed", overrides.base_seed)? {
        config.base_seed = b;
    }
    if let Some(t) = count("trials", overrides.trials)? {
        config.trials = t;
    }
    if let Some(names) = &overrides.strategies {
        config.strategies = select_strategies(&config.strategies, names)?;
        flags.push(("strategies", names.join(",")));
    }
    if let Some(catalogue) = &overrides.catalogue {
        config.explore.env.catalogue = Some(catalogue.clone());
        config.explore.env.resolve_paths(Path::new(""));
        flags.push(("catalogue", catalogue.display().to_string()));
    }
    let origin = Origin { file, flags };
    let comparison = Comparison::new(config).map_err(|e| origin.locate(&e))?;
    Ok((comparison, origin))
}

/// A comparison's configuration that passed every check, with the explorer configuration of
/// each entry validated once and the worlds its batteries are built in; it reads as the
/// [`CompareConfig`] it holds.
#[derive(Debug, Clone)]
pub struct Comparison {
    config: CompareConfig,
    explorers: Vec<ValidExplorerConfig>,
    worlds: Vec<World>,
}

/// The batteries of one world (hand, control noise, camera, channels, candidate rule) and the
/// entries scored on them: a battery's ground truth depends on the world, so entries whose
/// overrides change it are scored on batteries of their own.
#[derive(Debug, Clone, PartialEq)]
pub struct World {
    /// Each battery of the configuration, built in this world.
    pub specs: Vec<BatterySpec>,
    /// Indices into `strategies` of the entries scored here, ascending.
    pub entries: Vec<usize>,
}

impl Comparison {
    /// Checks `config`: its own ranges and names, each entry's explorer with the agent, and
    /// each battery's world with the env.
    pub fn new(config: CompareConfig) -> Result<Self, Invalid> {
        config.check()?;
        let (explorers, settings): (Vec<_>, Vec<_>) = config.explorers()?.into_iter().unzip();
        let mut worlds: Vec<World> = Vec::new();
        for (index, explore) in settings.iter().enumerate() {
            let specs = config.battery_specs_in(explore);
            match worlds.iter_mut().find(|w| w.specs == specs) {
                Some(world) => world.entries.push(index),
                None => worlds.push(World {
                    specs,
                    entries: vec![index],
                }),
            }
        }
        for world in &worlds {
            for (i, spec) in world.specs.iter().enumerate() {
                spec.env
                    .check()
                    .map_err(|e| invalid(&format!("battery[{i}].objects"), "", e.to_string()))?;
            }
        }
        Ok(Self {
            config,
            explorers,
            worlds,
        })
    }

    /// The explorer configuration of run `seed` of entry `entry` (an index into `strategies`).
    pub fn explorer(&self, entry: usize, seed: u64) -> ValidExplorerConfig {
        self.explorers[entry].clone().with_seed(seed)
    }

    /// The worlds of the comparison's batteries, in order of their first entry; one unless
    /// an entry's overrides change the world.
    pub fn worlds(&self) -> &[World] {
        &self.worlds
    }
}

impl std::ops::Deref for Comparison {
    type Target = CompareConfig;

    fn deref(&self) -> &CompareConfig {
        &self.config
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_default_parses_to_the_default() {
        let parsed: CompareConfig = parse_toml(DEFAULT_TOML, "default").unwrap();
        assert_eq!(parsed, CompareConfig::default());
        parsed.check().unwrap();
    }

    #[test]
    fn a_partial_file_keeps_the_other_defaults() {
        let parsed: CompareConfig = parse_toml("seeds = 2\n", "x.toml").unwrap();
        assert_eq!(parsed.seeds, 2);
        assert_eq!(parsed.battery, BatteryConfig::defaults());
        let names: Vec<&str> = parsed.battery.iter().map(|b| b.name.as_str()).collect();
        assert_eq!(names, ["novel", "known"]);
        assert_eq!(parsed.strategies.len(), 5);
    }

    #[test]
    fn an_old_single_battery_table_is_the_novel_battery() {
        let parsed: CompareConfig =
            parse_toml("seeds = 2\n[battery]\nposes = 1\n", "x.toml").unwrap();
        let expected = BatteryConfig {
            poses: 1,
            ..BatteryConfig::default()
        };
        assert_eq!(parsed.battery, [expected]);
        assert_eq!(parsed.battery[0].name, "novel");
        // Written back, it is one [[battery]] entry that reads the same.
        let text = toml::to_string(&parsed).unwrap();
        assert!(text.contains("[[battery]]"), "{text}");
        assert_eq!(parse_toml::<CompareConfig>(&text, "y").unwrap(), parsed);
    }

    #[test]
    fn named_batteries_are_checked() {
        let text = "[[battery]]\nname = \"a\"\nposes = 1\n[[battery]]\nname = \"b\"\nobjects = [\"mug\"]\n";
        let parsed: CompareConfig = parse_toml(text, "x.toml").unwrap();
        assert_eq!(parsed.battery.len(), 2);
        assert_eq!(
            (parsed.battery[1].objects.len(), parsed.battery[1].poses),
            (1, 2)
        );
        Comparison::new(parsed.clone()).unwrap();
        let refused = |edit: &dyn Fn(&mut CompareConfig)| {
            let mut c = parsed.clone();
            edit(&mut c);
            let err = Comparison::new(c).unwrap_err();
            (err.key, err.problem)
        };
        let (key, problem) = refused(&|c| c.battery[1].name = "a".into());
        assert_eq!(
            (key.as_str(), problem.as_str()),
            ("battery[1].name", "appears twice")
        );
        assert_eq!(
            refused(&|c| c.battery[0].name = "a/b".into()).0,
            "battery[0].name"
        );
        assert_eq!(
            refused(&|c| c.battery[1].objects.clear()).0,
            "battery[1].objects"
        );
        let (key, problem) = refused(&|c| c.battery[1].objects = vec!["mugg".into()]);
        assert_eq!(key, "battery[1].objects");
        assert!(problem.contains("mugg"), "{problem}");
        assert_eq!(refused(&|c| c.battery.clear()).0, "battery");
        let err = parse_toml::<CompareConfig>("[[battery]]\nname = \"a\"\ncolour = 1\n", "z.toml")
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("z.toml:3:"), "{err}");
    }

    #[test]
    fn unknown_keys_are_refused_with_their_line() {
        let err = parse_toml::<CompareConfig>("seeds = 2\n[battery]\nbogus = 1\n", "x.toml")
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("x.toml:3:"), "{err}");
        assert!(err.contains("bogus"), "{err}");
        let err = parse_toml::<CompareConfig>(
            "[[strategies]]\nname = \"ucb-k1\"\nkapa = 1.0\n",
            "y.toml",
        )
        .unwrap_err()
        .to_string();
        assert!(err.starts_with("y.toml:3:"), "{err}");
    }

    #[test]
    fn negative_trials_are_refused_by_the_parser() {
        let err = parse_toml::<CompareConfig>("trials = -3\n", "x.toml").unwrap_err();
        assert!(err.to_string().starts_with("x.toml:1:"), "{err}");
    }

    #[test]
    fn out_of_range_values_name_their_key() {
        let mut c = CompareConfig {
            seeds: 0,
            ..CompareConfig::default()
        };
        assert_eq!(c.check().unwrap_err().key, "seeds");
        c.seeds = 1;
        c.strategies.push(StrategyEntry::named("random"));
        let err = c.check().unwrap_err();
        assert_eq!(
            (err.value.as_str(), err.problem.as_str()),
            ("random", "appears twice")
        );
        c.strategies.pop();
        c.analysis.confidence = 1.0;
        assert_eq!(c.check().unwrap_err().key, "analysis.confidence");
    }

    #[test]
    fn a_baseline_naming_no_strategy_is_refused_with_its_line() {
        let text = "[[strategies]]\nname = \"ucb-k3\"\nkind = \"ucb\"\n\n[analysis]\nbaseline = \"randon\"\n";
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.toml");
        std::fs::write(&path, text).unwrap();
        let err = resolve(Some(&path), &Overrides::default()).err().unwrap();
        let expected = format!("{}:6: analysis.baseline", path.display());
        assert!(err.to_string().starts_with(&expected), "{err}");
        for baseline in ["ucb-k3", "greedy"] {
            let mut c: CompareConfig = parse_toml(text, "c.toml").unwrap();
            c.analysis.baseline = baseline.to_string();
            assert!(c.check_baseline().is_ok(), "{baseline}");
        }
    }

    /// The comparison of `text` written to a file, or its one error line.
    fn resolved(text: &str) -> Result<Comparison, String> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.toml");
        std::fs::write(&path, text).unwrap();
        resolve(Some(&path), &Overrides::default())
            .map(|(c, _)| c)
            .map_err(|e| e.to_string().replace(&path.display().to_string(), "c.toml"))
    }

    #[test]
    fn an_entry_overrides_explore_keys_and_gets_a_world_of_its_own() {
        let base = "[[strategies]]\nname = \"thompson\"\n[[strategies]]\nname = \"thompson-wide\"\nkind = \"thompson\"\n";
        let c = resolved(&format!("{base}explore.env.hand.opening = 0.16\n")).unwrap();
        assert_eq!(c.explorer(0, 0).env().hand.opening, 0.11);
        assert_eq!(c.explorer(1, 0).env().hand.opening, 0.16);
        assert_eq!(c.explorer(1, 0).env().noise, c.explorer(0, 0).env().noise);
        let entries: Vec<&[usize]> = c.worlds().iter().map(|w| &w.entries[..]).collect();
        assert_eq!(entries, [&[0][..], &[1][..]]);
        assert_eq!(c.worlds()[1].specs[0].env.hand.opening, 0.16);
        assert_ne!(
            c.worlds()[0].specs[0].key().unwrap().0,
            c.worlds()[1].specs[0].key().unwrap().0
        );
        // Overrides of the learner leave the world, and so the batteries, shared.
        let c = resolved(&format!(
            "{base}[strategies.explore.learner]\nrestarts = 0\n"
        ))
        .unwrap();
        assert_eq!(c.worlds().len(), 1);
        assert_eq!(c.explorer(1, 0).learner.restarts, 0);
        // The resolved configuration writes the overrides back, and reads the same.
        let text = toml::to_string(&*c).unwrap();
        assert_eq!(parse_toml::<CompareConfig>(&text, "t").unwrap(), *c);
    }

    #[test]
    fn bad_overrides_name_the_entry_key_and_line() {
        let head = "seeds = 1\n[[strategies]]\nname = \"wide\"\nkind = \"random\"\n";
        let err = resolved(&format!("{head}explore.env.hand.opening = \"wide\"\n")).unwrap_err();
        assert!(
            err.starts_with("c.toml:5: strategies[0].explore.env.hand.opening: invalid type"),
            "{err}"
        );
        let err = resolved(&format!("{head}explore.env.hand.openning = 0.2\n")).unwrap_err();
        assert!(
            err.starts_with("c.toml:5: strategies[0].explore.env.hand"),
            "{err}"
        );
        assert!(err.contains("openning"), "{err}");
        let err = resolved(&format!("{head}explore.env.hand.opening = -0.2\n")).unwrap_err();
        assert!(
            err.starts_with("c.toml:5: strategies[0].explore.env.hand.opening"),
            "{err}"
        );
        let err = resolved(&format!(
            "{head}[strategies.explore.features]\nchannels = [\"colour\"]\n"
        ))
        .unwrap_err();
        assert!(
            err.starts_with("c.toml:6: strategies[0].explore.features"),
            "{err}"
        );
        assert!(err.contains("colour"), "{err}");
    }

    #[test]
    fn checkpoints_are_clipped_and_end_at_trials() {
        let c = CompareConfig {
            trials: 30,
            checkpoints: vec![25, 0, 10, 50],
            ..CompareConfig::default()
        };
        assert_eq!(c.effective_checkpoints(), vec![0, 10, 25, 30]);
        assert_eq!(CompareConfig::default().effective_checkpoints().len(), 4);
    }
}
