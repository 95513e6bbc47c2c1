//! The checks of a configuration, and the explorer configuration of each entry.

use afford_agent::acquisition::{DEFAULT_EPSILON, DEFAULT_KAPPA, StrategySpec};
use afford_agent::{ExplorerConfig, ValidExplorerConfig};

use super::schema::{CompareConfig, ExploreSettings, MAX_SEEDS, MAX_TRIALS, StrategyEntry};
use crate::run_folder::PYTHON_KIND;
use crate::toml_config::{Invalid, invalid, within};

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
    pub(super) fn explorers(&self) -> Result<Vec<(ValidExplorerConfig, ExploreSettings)>, Invalid> {
        let explorer = |strategy: StrategySpec, e: &ExploreSettings| {
            ExplorerConfig {
                trials: self.trials as usize,
                seed: self.base_seed,
                noise_aware: e.noise_aware,
                batch: e.batch,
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
