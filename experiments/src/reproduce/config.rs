//! The configuration of `afford reproduce`: one table per step of the protocol, defaulting to the paper's.
//!
//! The embedded default ([`DEFAULT_TOML`], printed by `afford reproduce --print-config`)
//! documents every key and equals [`ReproduceConfig::default`]. A file given with `--config`
//! overrides it key by key; unknown keys are refused.

use afford_agent::{CandidateParams, FeatureParams};
use afford_env::{Catalogue, EnvConfig, TEST_OBJECTS, ValidEnvConfig};
use serde::{Deserialize, Serialize};
use std::path::Path;

use crate::env_config::base_dir;
use crate::toml_config::{Invalid, Source, invalid, locate, within};

/// The embedded, commented default configuration.
pub const DEFAULT_TOML: &str = include_str!("default.toml");

/// Everything that determines the results of a reproduction.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReproduceConfig {
    /// The run seed (default 0).
    pub seed: u64,
    /// The world; `env.objects` are the training objects of step 1.
    pub env: EnvConfig,
    /// How candidate pixels are picked.
    pub candidates: CandidateParams,
    /// The descriptor channels (default saturation alone, the paper's, not written out).
    #[serde(skip_serializing_if = "FeatureParams::is_default")]
    pub features: FeatureParams,
    /// Step 1: the training trials.
    pub collect: CollectConfig,
    /// Step 2: the bandwidth fit.
    pub fit: FitConfig,
    /// Step 3: the Fig. 7 maps.
    pub maps: MapsConfig,
    /// Step 4: Table II and Fig. 8.
    pub table2: Table2Config,
}

/// Step 1: grasps at random candidate points of the training objects.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CollectConfig {
    /// Trials, one scene each (default 550, at least 2).
    pub trials: usize,
    /// Grid stride of the candidates the random points are drawn from (default 4, at least 1;
    /// the other candidate settings are `[candidates]`'). The hand lands with control noise
    /// around the chosen point and the descriptor is taken where it lands, so a coarser grid
    /// changes little in the data; it saves the posterior the explorer records at every
    /// candidate, which the random strategy does not use.
    pub candidate_stride: u32,
}

impl Default for CollectConfig {
    fn default() -> Self {
        Self {
            trials: 550,
            candidate_stride: 4,
        }
    }
}

/// Step 2: the leave-one-out bandwidth fit on standardised descriptors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FitConfig {
    /// Seeded random starts (default 5, at least 1).
    pub restarts: usize,
    /// Iteration limit per start (default 500, at least 1).
    pub max_iter: usize,
    /// Prior pseudo-successes α0 (default 1).
    pub prior_alpha: f64,
    /// Prior pseudo-failures β0 (default 1).
    pub prior_beta: f64,
}

impl Default for FitConfig {
    fn default() -> Self {
        Self {
            restarts: 5,
            max_iter: 500,
            prior_alpha: 1.0,
            prior_beta: 1.0,
        }
    }
}

/// Step 3: the maps of Fig. 7.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MapsConfig {
    /// Training objects drawn (default blue_ball, pink_box, plastic_bottle).
    pub objects: Vec<String>,
    /// Scenes drawn per object, taken from its training trials (default 2).
    pub images: usize,
    /// Pixel stride of the ground-truth map (default 4, at least 1).
    pub truth_stride: u32,
    /// Monte-Carlo grasps per ground-truth pixel (default 16, at least 16).
    pub truth_samples: usize,
}

impl Default for MapsConfig {
    fn default() -> Self {
        Self {
            objects: ["blue_ball", "pink_box", "plastic_bottle"]
                .map(String::from)
                .to_vec(),
            images: 2,
            truth_stride: 4,
            truth_samples: 16,
        }
    }
}

/// Step 4: Table II on the novel objects, and the Fig. 8 pictures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Table2Config {
    /// Test objects (default the paper's 9).
    pub objects: Vec<String>,
    /// Scenes per object grasped at the noise-aware best point (default 5, at least 1).
    pub grasps: usize,
    /// Scenes per object of the longer run of the same protocol (default 100, at least
    /// `grasps`).
    pub repeats: usize,
    /// Monte-Carlo grasps for the ground truth at each chosen point (default 100, at least 1).
    pub truth_samples: usize,
    /// Objects drawn as in Fig. 8 (default ball, bat, salt_shaker, basket; each must be among
    /// `objects`).
    pub figures: Vec<String>,
}

impl Default for Table2Config {
    fn default() -> Self {
        Self {
            objects: TEST_OBJECTS.map(String::from).to_vec(),
            grasps: 5,
            repeats: 100,
            truth_samples: 100,
            figures: ["ball", "bat", "salt_shaker", "basket"]
                .map(String::from)
                .to_vec(),
        }
    }
}

/// The minimum ground-truth samples per map pixel.
const MIN_MAP_SAMPLES: usize = 16;

impl ReproduceConfig {
    /// Checks every value once, naming the key of the first bad one, into the
    /// [`ValidReproduceConfig`] that [`crate::reproduce::run`] takes.
    pub fn validate(self) -> Result<ValidReproduceConfig, Invalid> {
        let env = self
            .env
            .clone()
            .validate()
            .map_err(|e| invalid("env", "", e.to_string()))?;
        self.candidates
            .check()
            .map_err(|e| invalid("candidates", "", e.to_string()))?;
        if let Some(problem) = self.features.problem() {
            return Err(invalid("features.channels", "", problem));
        }
        within("collect.trials", self.collect.trials, 2, 1_000_000)?;
        within(
            "collect.candidate_stride",
            self.collect.candidate_stride,
            1,
            1_000,
        )?;
        within(
            "fit.restarts",
            self.fit.restarts,
            1,
            afford_learner::MAX_RESTARTS,
        )?;
        within(
            "fit.max_iter",
            self.fit.max_iter,
            1,
            afford_learner::MAX_ITER,
        )?;
        let (alpha, beta) = (self.fit.prior_alpha, self.fit.prior_beta);
        afford_learner::Prior::new(alpha, beta).map_err(|e| {
            let alpha_ok = alpha.is_finite() && alpha > 0.0;
            let key = if alpha_ok {
                "fit.prior_beta"
            } else {
                "fit.prior_alpha"
            };
            invalid(key, "", e.to_string())
        })?;
        within("maps.images", self.maps.images, 1, 1_000)?;
        within("maps.truth_stride", self.maps.truth_stride, 1, 1_000)?;
        within(
            "maps.truth_samples",
            self.maps.truth_samples,
            MIN_MAP_SAMPLES,
            100_000,
        )?;
        within("table2.grasps", self.table2.grasps, 1, 100_000)?;
        within(
            "table2.repeats",
            self.table2.repeats,
            self.table2.grasps,
            1_000_000,
        )?;
        within(
            "table2.truth_samples",
            self.table2.truth_samples,
            1,
            100_000,
        )?;
        let catalogue = env.catalogue();
        check_objects("env.objects", &self.env.objects, catalogue)?;
        check_objects("maps.objects", &self.maps.objects, catalogue)?;
        check_objects("table2.objects", &self.table2.objects, catalogue)?;
        if let Some(o) = self
            .maps
            .objects
            .iter()
            .find(|o| !self.env.objects.contains(o))
        {
            return Err(invalid(
                "maps.objects",
                "",
                format!("'{o}' is not among the training objects env.objects"),
            ));
        }
        if let Some(o) = self
            .table2
            .figures
            .iter()
            .find(|o| !self.table2.objects.contains(o))
        {
            return Err(invalid(
                "table2.figures",
                "",
                format!("'{o}' is not among table2.objects"),
            ));
        }
        Ok(ValidReproduceConfig { config: self, env })
    }
}

/// A [`ReproduceConfig`] that passed [`ReproduceConfig::validate`], with its world's
/// configuration checked too; it reads as the config it holds.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidReproduceConfig {
    config: ReproduceConfig,
    env: ValidEnvConfig,
}

impl ValidReproduceConfig {
    /// The training world's configuration, checked.
    pub fn env(&self) -> &ValidEnvConfig {
        &self.env
    }
}

impl std::ops::Deref for ValidReproduceConfig {
    type Target = ReproduceConfig;

    fn deref(&self) -> &ReproduceConfig {
        &self.config
    }
}

/// The configuration in the file at `path` (the embedded default without one; its
/// `env.catalogue` relative to it) with the run `seed` and the `catalogue` file overriding its
/// own, checked; a bad value is named with the file and line.
pub fn load(
    path: Option<&Path>,
    seed: Option<u64>,
    catalogue: Option<&Path>,
) -> anyhow::Result<ValidReproduceConfig> {
    let source = match path {
        Some(path) => Source::read(path)?,
        None => Source::embedded(DEFAULT_ORIGIN, DEFAULT_TOML),
    };
    let mut config: ReproduceConfig = source.parse()?;
    if let Some(path) = path {
        config.env.resolve_paths(base_dir(path));
    }
    if let Some(seed) = seed {
        config.seed = seed;
    }
    if let Some(catalogue) = catalogue {
        config.env.catalogue = Some(catalogue.to_path_buf());
        config.env.resolve_paths(Path::new(""));
    }
    config.validate().map_err(|e| locate(Some(&source), &e))
}

/// The name of the embedded default in errors.
const DEFAULT_ORIGIN: &str = "default config";

/// Every name must be an object of `catalogue`, with no repeats.
fn check_objects(key: &str, names: &[String], catalogue: &Catalogue) -> Result<(), Invalid> {
    if names.is_empty() {
        return Err(invalid(key, "", "needs at least one object"));
    }
    for (i, name) in names.iter().enumerate() {
        catalogue
            .find(name)
            .map_err(|e| invalid(key, "", e.to_string()))?;
        if names[..i].contains(name) {
            return Err(invalid(key, "", format!("'{name}' is listed twice")));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::toml_config::parse_toml;

    #[test]
    fn the_embedded_default_is_the_default_and_valid() {
        let parsed: ReproduceConfig = parse_toml(DEFAULT_TOML, "default.toml").unwrap();
        assert_eq!(parsed, ReproduceConfig::default());
        parsed.validate().unwrap();
    }

    #[test]
    fn a_partial_file_overrides_key_by_key_and_unknown_keys_are_refused() {
        let c: ReproduceConfig =
            parse_toml("[collect]\ntrials = 40\n[env]\nnoise = 0.0\n", "small.toml").unwrap();
        assert_eq!(c.collect.trials, 40);
        assert_eq!(c.env.noise, 0.0);
        assert_eq!(c.fit, FitConfig::default());
        let err = parse_toml::<ReproduceConfig>("[maps]\nimages = 1\nbogus = 2\n", "bad.toml")
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("bad.toml:3:"), "{err}");
        assert!(err.contains("bogus"), "{err}");
    }

    #[test]
    fn bad_values_are_named() {
        let mut c = ReproduceConfig::default();
        c.maps.truth_samples = 8;
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("maps.truth_samples")
        );
        let mut c = ReproduceConfig::default();
        c.table2.figures = vec!["mug".into()];
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("table2.figures")
        );
        let mut c = ReproduceConfig::default();
        c.table2.objects.push("teapot".into());
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("table2.objects")
        );
        let mut c = ReproduceConfig::default();
        c.table2.repeats = 3;
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("table2.repeats")
        );
    }
}
