//! The options shared by several subcommands: `--catalogue` of every command that builds a
//! world, the explorer's options of `explore` and `session new`, and the scene options of
//! `render`, `grasp` and `truth`.

use std::path::{Path, PathBuf};

use afford_env::{EnvConfig, GraspEnv};
use afford_experiments::env_config::{load_env_config, yaw_radians};
use afford_experiments::explore_options::ExploreOptions;
use anyhow::{Context, Result, anyhow, bail};

/// The `--catalogue` option of every command that builds a world.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct CatalogueArg {
    /// A catalogue file (TOML or JSON, see env/src/catalogue/README.md) laid over the built-in
    /// catalogue: its objects are added, or replace built-in ones of the same name. Overrides
    /// a config file's `catalogue`.
    #[arg(long, value_name = "FILE")]
    pub catalogue: Option<PathBuf>,
}

impl CatalogueArg {
    /// `config` with this option's catalogue, when given, in place of its own (relative to
    /// the working folder, made absolute as a config file's is).
    pub fn apply(&self, config: &mut EnvConfig) {
        if let Some(path) = &self.catalogue {
            config.catalogue = Some(path.clone());
            config.resolve_paths(Path::new(""));
        }
    }
}

/// The explorer's options of `afford explore` and `afford session new`.
#[derive(clap::Args, Debug)]
pub struct ExploreFlags {
    /// Acquisition strategy: random, greedy, thompson, ucb, bayes-ucb, max-variance,
    /// epsilon-greedy (required unless the config names one).
    #[arg(long)]
    strategy: Option<String>,
    /// Number of trials (default 100).
    #[arg(long)]
    trials: Option<usize>,
    /// Run seed (default 0): the same seed shows every strategy the same scenes.
    #[arg(long)]
    seed: Option<u64>,
    /// Objects of the scenes: `train` or `test` (the catalogue's objects of that set), or
    /// names in the catalogue in use separated by commas.
    #[arg(long)]
    objects: Option<String>,
    #[command(flatten)]
    catalogue: CatalogueArg,
    /// κ of `ucb` (default 2).
    #[arg(long)]
    kappa: Option<f64>,
    /// ε of `epsilon-greedy` (default 0.1).
    #[arg(long)]
    epsilon: Option<f64>,
    /// Score candidates by the posterior averaged over the control noise.
    #[arg(long)]
    noise_aware: bool,
    /// Grasps per round, chosen in as many scenes and grasped in parallel (1 to 64,
    /// default 1).
    #[arg(long)]
    batch: Option<usize>,
    /// Control noise σ of the hand, metres (default 0.01).
    #[arg(long)]
    noise: Option<f64>,
    /// Grid stride of the candidate pixels (default 2).
    #[arg(long)]
    stride: Option<u32>,
    /// Orientations of the hand tried at every candidate pixel, evenly spaced over a half
    /// turn (1 to 16, default 1: the paper's fixed hand).
    #[arg(long)]
    yaws: Option<u32>,
    /// Use the env's object mask for the candidates instead of the saturation threshold.
    #[arg(long)]
    use_mask: bool,
    /// Descriptor channels, in order, separated by commas: saturation, depth (default
    /// saturation).
    #[arg(long, value_name = "A,B")]
    channels: Option<String>,
    /// Model family: smoothed-beta (the default) or bayes-logistic.
    #[arg(long)]
    model: Option<String>,
    /// A TOML config (the format of a run folder's `config.toml`); flags override it.
    #[arg(long)]
    config: Option<PathBuf>,
}

impl ExploreFlags {
    /// The study library's options these flags give.
    pub fn options(&self) -> ExploreOptions {
        ExploreOptions {
            strategy: self.strategy.clone(),
            trials: self.trials,
            seed: self.seed,
            objects: self.objects.clone(),
            catalogue: self.catalogue.catalogue.clone(),
            kappa: self.kappa,
            epsilon: self.epsilon,
            noise_aware: self.noise_aware,
            batch: self.batch,
            noise: self.noise,
            stride: self.stride,
            yaws: self.yaws,
            use_mask: self.use_mask,
            channels: self.channels.clone(),
            model: self.model.clone(),
            config: self.config.clone(),
        }
    }
}

/// `--yaw DEG`, the hand's turn of `grasp` and `truth`.
#[derive(clap::Args, Debug, Clone)]
pub struct YawArg {
    /// The hand's turn about the vertical, degrees in [0, 180) (0: closing along world x).
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    yaw: f64,
}

impl YawArg {
    /// The yaw in radians: finite degrees in [0, 180), else an error naming the value.
    pub fn radians(&self) -> Result<f64> {
        yaw_radians(self.yaw)
    }
}

/// The scene options shared by `render`, `grasp` and `truth`.
#[derive(clap::Args, Debug, Clone)]
pub struct SceneArgs {
    /// Name of the object in the catalogue in use (see `afford objects`).
    #[arg(long)]
    pub object: String,
    /// Scene seed: fixes the pose, the light and camera jitter, and the grasp's control noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Image size, WxH (default from the config: 160x120).
    #[arg(long, value_name = "WxH")]
    pub size: Option<String>,
    /// The world's configuration file.
    #[arg(long, value_name = "ENV.toml")]
    pub config: Option<PathBuf>,
    /// The catalogue file (`--catalogue`).
    #[command(flatten)]
    pub catalogue: CatalogueArg,
}

impl SceneArgs {
    /// The configuration these options describe, with `noise` (metres) overriding the file's.
    pub fn env_config(&self, noise: Option<f64>) -> Result<EnvConfig> {
        let mut config = match &self.config {
            Some(path) => load_env_config(path)?,
            None => EnvConfig::default(),
        };
        self.catalogue.apply(&mut config);
        config.objects = vec![self.object.clone()];
        if let Some(size) = &self.size {
            let (w, h) = parse_size(size)?;
            config.camera.width = w;
            config.camera.height = h;
        }
        if let Some(noise) = noise {
            config.noise = noise;
        }
        config.check().map_err(|e| anyhow!("{e}"))?;
        Ok(config)
    }

    /// The world reset to this scene.
    pub fn env(&self, noise: Option<f64>) -> Result<GraspEnv> {
        let mut env = GraspEnv::new(self.env_config(noise)?).map_err(|e| anyhow!("{e}"))?;
        env.reset(Some(self.seed));
        Ok(env)
    }
}

/// Parses `WxH` into positive width and height.
pub fn parse_size(text: &str) -> Result<(u32, u32)> {
    let (w, h) = text
        .split_once(['x', 'X'])
        .with_context(|| format!("--size {text}: expected WxH, for example 160x120"))?;
    let parse = |s: &str| {
        s.trim()
            .parse::<u32>()
            .map_err(|_| anyhow!("--size {text}: expected WxH with whole numbers"))
    };
    let (w, h) = (parse(w)?, parse(h)?);
    if w == 0 || h == 0 {
        bail!("--size {text}: image size must be at least 1x1");
    }
    Ok((w, h))
}

/// Parses `U,V` into a pixel and checks it against the image bounds.
pub fn parse_pixel(text: &str, width: u32, height: u32) -> Result<[u32; 2]> {
    let (u, v) = text
        .split_once(',')
        .with_context(|| format!("--pixel {text}: expected U,V, for example 80,60"))?;
    let parse = |s: &str| {
        s.trim()
            .parse::<u32>()
            .map_err(|_| anyhow!("--pixel {text}: expected U,V with whole numbers"))
    };
    let (u, v) = (parse(u)?, parse(v)?);
    if u >= width || v >= height {
        bail!(
            "--pixel {text}: outside the {width}x{height} image (u must be in 0..{}, v in 0..{})",
            width - 1,
            height - 1
        );
    }
    Ok([u, v])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_and_pixels_parse_and_are_checked() {
        assert_eq!(parse_size("320x240").unwrap(), (320, 240));
        assert!(
            parse_size("0x10")
                .unwrap_err()
                .to_string()
                .contains("at least 1x1")
        );
        assert!(parse_size("big").is_err());
        assert_eq!(parse_pixel("3,4", 160, 120).unwrap(), [3, 4]);
        let err = parse_pixel("160,4", 160, 120).unwrap_err().to_string();
        assert!(err.contains("160x120") && err.contains("0..159"), "{err}");
    }
}
