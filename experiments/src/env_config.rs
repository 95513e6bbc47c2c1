//! The world's configuration file `ENV.toml` (unknown keys refused with file, line and key; its
//! `catalogue` path relative to it), the checks of the scene options (control noise, yaw,
//! ground-truth samples) and the seed of a scene's ground truth.

use std::path::Path;

use afford_env::EnvConfig;
use anyhow::{Result, anyhow, bail};

use crate::toml_config::load_toml;

/// Reads `ENV.toml` at `path` into an [`EnvConfig`] (missing keys take their defaults, a
/// relative `catalogue` is relative to the file) and checks its values; errors name the file.
pub fn load_env_config(path: &Path) -> Result<EnvConfig> {
    let mut config: EnvConfig = load_toml(path)?;
    config.resolve_paths(base_dir(path));
    config
        .check()
        .map_err(|e| anyhow!("{}: {e}", path.display()))?;
    Ok(config)
}

/// The folder relative paths in the config file at `path` are relative to.
pub fn base_dir(path: &Path) -> &Path {
    path.parent().unwrap_or(Path::new(""))
}

/// Checks a `--noise` value: finite and non-negative.
pub fn check_noise(noise: Option<f64>) -> Result<Option<f64>> {
    match noise {
        Some(n) if !(n.is_finite() && n >= 0.0) => {
            bail!("--noise {n}: the control noise must be >= 0 metres")
        }
        other => Ok(other),
    }
}

/// Checks a `--yaw` value (degrees) and returns it in radians: finite, in [0, 180).
pub fn yaw_radians(degrees: f64) -> Result<f64> {
    if !(degrees.is_finite() && (0.0..180.0).contains(&degrees)) {
        bail!("--yaw {degrees}: the yaw must be finite degrees in [0, 180)");
    }
    Ok(degrees.to_radians())
}

/// The most Monte-Carlo samples of a ground truth: a battery's `truth_samples` bound.
pub const MAX_TRUTH_SAMPLES: usize = 100_000;

/// Checks a `--samples` value: 1 to [`MAX_TRUTH_SAMPLES`].
pub fn check_truth_samples(samples: usize) -> Result<()> {
    if samples == 0 {
        bail!("--samples 0: at least one sample is needed");
    }
    if samples > MAX_TRUTH_SAMPLES {
        bail!("--samples {samples}: must be at most {MAX_TRUTH_SAMPLES}");
    }
    Ok(())
}

/// The Monte-Carlo seed of the ground truth in the scene of `scene_seed` (distinct from the
/// grasp's own noise).
pub fn truth_seed(scene_seed: u64) -> u64 {
    scene_seed ^ 0x7275_7468_5f6d_6373
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_negative_noise_is_refused() {
        assert!(check_noise(Some(-0.1)).is_err());
        assert_eq!(check_noise(Some(0.0)).unwrap(), Some(0.0));
    }

    #[test]
    fn env_toml_refuses_unknown_keys_with_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("ENV.toml");
        std::fs::write(&path, "noise = 0.02\n[hand]\nopening = 0.1\nfingers = 3\n").unwrap();
        let err = load_env_config(&path).unwrap_err().to_string();
        assert!(
            err.contains("ENV.toml:4:") && err.contains("fingers"),
            "{err}"
        );
        std::fs::write(&path, "noise = 0.02\n[hand]\nopening = 0.1\n").unwrap();
        let config = load_env_config(&path).unwrap();
        assert_eq!(config.noise, 0.02);
        assert_eq!(config.hand.opening, 0.1);
        std::fs::write(&path, "[hand]\nclosing_force = -1.0\n").unwrap();
        let err = load_env_config(&path).unwrap_err().to_string();
        assert!(err.contains("hand.closing_force"), "{err}");
    }
}
