//! [`ExploreOptions`]: what one explorer is asked for (`afford explore`'s flags, the keywords
//! of Python's `afford.explore`), resolved over a config file into the checked configuration.
//! Both front ends go through [`ExploreOptions::resolve`], so an option means the same and is
//! refused with the same line whichever way it came.

use anyhow::{Result, anyhow, bail};
use std::path::{Path, PathBuf};

use afford_agent::acquisition::StrategySpec;
use afford_agent::{AgentError, ExplorerConfig, FeatureParams, ValidExplorerConfig};
use afford_env::{Catalogue, EnvError};
use afford_learner::ModelKind;

use crate::compare::config::refused;
use crate::env_config::{base_dir, check_noise};
use crate::io::run_folder::CONFIG_FILE;
use crate::toml_config::{Source, locate};

/// The options of one explorer. `None` (or `false`) leaves the config file's value, or
/// without a file the default named on the field; messages name an option by its flag
/// (`--kappa`), as the config file's checks name a key.
#[derive(Debug, Clone, Default)]
pub struct ExploreOptions {
    /// Acquisition strategy: random, greedy, thompson, ucb, bayes-ucb, max-variance,
    /// epsilon-greedy (required unless the config file names one).
    pub strategy: Option<String>,
    /// Number of trials (default 100).
    pub trials: Option<usize>,
    /// Run seed (default 0): the same seed shows every strategy the same scenes.
    pub seed: Option<u64>,
    /// Objects of the scenes: a set label of the catalogue (`train`, `test`) or names
    /// separated by commas (default `train`).
    pub objects: Option<String>,
    /// A catalogue file laid over the built-in one, relative to the working folder; replaces
    /// the config file's `catalogue`.
    pub catalogue: Option<PathBuf>,
    /// κ of `ucb` (default 2).
    pub kappa: Option<f64>,
    /// ε of `epsilon-greedy` (default 0.1).
    pub epsilon: Option<f64>,
    /// Score candidates by the posterior averaged over the control noise.
    pub noise_aware: bool,
    /// Grasps per round, chosen in as many scenes and grasped in parallel (1 to
    /// [`afford_agent::MAX_BATCH`], default 1).
    pub batch: Option<usize>,
    /// Control noise σ of the hand, metres (default 0.01).
    pub noise: Option<f64>,
    /// Grid stride of the candidate pixels (default 2).
    pub stride: Option<u32>,
    /// Orientations of the hand at every candidate pixel, over a half turn (1 to 16,
    /// default 1).
    pub yaws: Option<u32>,
    /// Candidates from the env's object mask instead of the saturation threshold.
    pub use_mask: bool,
    /// The descriptor channels, in order, separated by commas: `saturation`, `depth`
    /// (default `saturation`).
    pub channels: Option<String>,
    /// The model family: `smoothed-beta` (the default) or `bayes-logistic`.
    pub model: Option<String>,
    /// A TOML config (the format of a run folder's `config.toml`); the options override it.
    pub config: Option<PathBuf>,
}

impl ExploreOptions {
    /// The checked configuration: the config file (or the defaults), then every option given.
    pub fn resolve(&self) -> Result<ValidExplorerConfig> {
        self.resolve_with(self.config.as_deref())
    }

    /// [`resolve`](Self::resolve) over the config file at `path` in place of
    /// [`config`](Self::config) (none: the defaults and the strategy option).
    pub fn resolve_with(&self, path: Option<&Path>) -> Result<ValidExplorerConfig> {
        let mut source = None;
        let mut config = match (path, &self.strategy) {
            (Some(path), strategy) => {
                let (config, text) = read_config(path, strategy.as_deref())?;
                source = Some(text);
                config
            }
            (None, Some(name)) => ExplorerConfig::new(StrategySpec::from_name(name)?),
            (None, None) => bail!(
                "--strategy is required (one of {})",
                StrategySpec::KNOWN.join(", ")
            ),
        };
        self.apply(&mut config)?;
        config.validate().map_err(|e| match (&source, e) {
            (None, e) => e.into(),
            (Some(source), e @ AgentError::BadParameter { .. })
            | (Some(source), e @ AgentError::Env(EnvError::InvalidConfig { .. })) => {
                locate(Some(source), &refused("", e))
            }
            (Some(source), e) => anyhow!("{}: {e}", source.name),
        })
    }

    /// The `config.toml` of the run folder `out` (or, without it, the default folder of the
    /// strategy and seed options) when it has one: a resumed run without a config file is the
    /// folder's own configuration with the options laid over it.
    pub fn resumed_config(&self, out: Option<&Path>) -> Option<PathBuf> {
        let out = match (out, &self.strategy) {
            (Some(out), _) => out.to_path_buf(),
            (None, Some(strategy)) => default_out(strategy, self.seed.unwrap_or(0)),
            (None, None) => return None,
        };
        Some(out.join(CONFIG_FILE)).filter(|path| path.is_file())
    }

    /// Every option given, laid over `config`.
    fn apply(&self, config: &mut ExplorerConfig) -> Result<()> {
        if let Some(name) = &self.strategy
            && name != config.strategy.name()
        {
            config.strategy = StrategySpec::from_name(name)?;
        }
        match (&mut config.strategy, self.kappa) {
            (StrategySpec::Ucb { kappa }, Some(k)) => *kappa = k,
            (other, Some(_)) => bail!("--kappa applies to ucb only, not {}", other.name()),
            _ => {}
        }
        match (&mut config.strategy, self.epsilon) {
            (StrategySpec::EpsilonGreedy { epsilon }, Some(e)) => *epsilon = e,
            (other, Some(_)) => bail!(
                "--epsilon applies to epsilon-greedy only, not {}",
                other.name()
            ),
            _ => {}
        }
        if let Some(trials) = self.trials {
            config.trials = trials;
        }
        if let Some(seed) = self.seed {
            config.seed = seed;
        }
        if let Some(batch) = self.batch {
            config.batch = batch;
        }
        if let Some(path) = &self.catalogue {
            config.env.catalogue = Some(path.clone());
            config.env.resolve_paths(Path::new(""));
        }
        if let Some(objects) = &self.objects {
            let catalogue = Catalogue::resolve(config.env.catalogue.as_deref())?;
            config.env.objects = parse_objects(objects, &catalogue)?;
        }
        if let Some(noise) = check_noise(self.noise)? {
            config.env.noise = noise;
        }
        if let Some(stride) = self.stride {
            config.candidates.stride = stride;
        }
        if let Some(yaws) = self.yaws {
            config.candidates.yaws = yaws;
        }
        config.noise_aware |= self.noise_aware;
        config.candidates.use_mask |= self.use_mask;
        if let Some(channels) = &self.channels {
            config.features = FeatureParams::from_list(channels)?;
        }
        if let Some(name) = &self.model {
            config.learner.model = model_kind(name)?;
        }
        if i64::try_from(config.seed).is_err() {
            bail!("--seed {} is too large (at most {})", config.seed, i64::MAX);
        }
        Ok(())
    }
}

/// The model family named `name`, else an error naming the known ones.
fn model_kind(name: &str) -> Result<ModelKind> {
    let known = [ModelKind::SmoothedBeta, ModelKind::BayesLogistic];
    known
        .into_iter()
        .find(|kind| kind.name() == name)
        .ok_or_else(|| {
            let names: Vec<&str> = known.iter().map(|kind| kind.name()).collect();
            anyhow!(
                "--model {name}: unknown model (one of {})",
                names.join(", ")
            )
        })
}

/// The run folder of `strategy` and `seed` when none is given: `runs/explore__<strategy>__<seed>`.
pub fn default_out(strategy: &str, seed: u64) -> PathBuf {
    PathBuf::from("runs").join(format!("explore__{strategy}__{seed}"))
}

/// The config file at `path` as an [`ExplorerConfig`]: a file without a `[strategy]` takes
/// the one the options name (`strategy`), as options fill what the file lacks; without either
/// the file is refused, naming the missing key.
fn read_config(path: &Path, strategy: Option<&str>) -> Result<(ExplorerConfig, Source)> {
    let mut source = Source::read(path)?;
    let has_strategy = source
        .text
        .parse::<toml::Table>()
        .map_or(true, |table| table.contains_key("strategy"));
    if let (false, Some(name)) = (has_strategy, strategy) {
        #[derive(serde::Serialize)]
        struct Strategy {
            strategy: StrategySpec,
        }
        let table = toml::to_string(&Strategy {
            strategy: StrategySpec::from_name(name)?,
        })?;
        // After the file's own text, so the lines its errors name are the file's.
        if !source.text.is_empty() && !source.text.ends_with('\n') {
            source.text.push('\n');
        }
        source.text.push_str(&table);
    }
    let mut config: ExplorerConfig = source.parse()?;
    config.env.resolve_paths(base_dir(path));
    Ok((config, source))
}

/// A set label of `catalogue` (`train`, `test`, or a user catalogue's own: the objects of that
/// set, in catalogue order), or a comma-separated list of names in `catalogue`.
fn parse_objects(spec: &str, catalogue: &Catalogue) -> Result<Vec<String>> {
    let members = catalogue.set_members(spec);
    if !members.is_empty() {
        return Ok(members);
    }
    let names: Vec<String> = spec.split(',').map(|s| s.trim().to_string()).collect();
    for name in &names {
        if catalogue.find(name).is_err() {
            let known: Vec<&str> = catalogue
                .objects()
                .iter()
                .map(|o| o.name.as_str())
                .collect();
            bail!(
                "unknown object '{name}'; known sets: {}; known objects: {}",
                catalogue.set_labels().join(", "),
                known.join(", ")
            );
        }
    }
    Ok(names)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_lay_over_the_defaults_and_name_the_option_they_refuse() {
        let options = ExploreOptions {
            strategy: Some("ucb".into()),
            trials: Some(7),
            kappa: Some(3.0),
            ..ExploreOptions::default()
        };
        let config = options.resolve().unwrap();
        assert_eq!(config.trials, 7);
        assert!(matches!(config.strategy, StrategySpec::Ucb { kappa } if kappa == 3.0));
        let greedy = ExploreOptions {
            strategy: Some("greedy".into()),
            ..options
        };
        let err = greedy.resolve().unwrap_err().to_string();
        assert_eq!(err, "--kappa applies to ucb only, not greedy");
        let err = ExploreOptions::default().resolve().unwrap_err().to_string();
        assert!(err.starts_with("--strategy is required"), "{err}");
        let logistic = ExploreOptions {
            strategy: Some("greedy".into()),
            model: Some("bayes-logistic".into()),
            channels: Some("saturation,depth".into()),
            ..ExploreOptions::default()
        };
        let config = logistic.resolve().unwrap();
        assert_eq!(config.learner.model, ModelKind::BayesLogistic);
        assert_eq!(config.features.channels.len(), 2);
        let unknown = ExploreOptions {
            model: Some("forest".into()),
            ..logistic
        };
        let err = unknown.resolve().unwrap_err().to_string();
        assert!(err.starts_with("--model forest: unknown model"), "{err}");
    }
}
