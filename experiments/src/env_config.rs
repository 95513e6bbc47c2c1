//! The world's configuration file `ENV.toml` (unknown keys refused with file, line and key; its
//! `catalogue` path relative to it) and the check of a control-noise option.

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
