//! A configuration resolved from the embedded default, a file and the flags into a checked
//! [`Comparison`].

use std::path::{Path, PathBuf};

use afford_agent::ValidExplorerConfig;
use afford_agent::acquisition::StrategySpec;
use anyhow::{Result, bail};

use super::DEFAULT_TOML;
use super::schema::{CompareConfig, StrategyEntry};
use crate::compare::battery::BatterySpec;
use crate::env_config::base_dir;
use crate::run_folder::PYTHON_KIND;
use crate::toml_config::{Invalid, Source, invalid, locate, parse_toml};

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

/// The flag that sets `key` (`base_seed` → `--base-seed`).
fn flag_of(key: &str) -> String {
    format!("--{}", key.replace('_', "-"))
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
