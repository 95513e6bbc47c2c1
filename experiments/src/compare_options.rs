//! [`CompareOptions`]: what one comparison is asked for (`afford compare`'s options, the
//! keywords of Python's `afford.compare`), resolved into the checked configuration and the
//! runner's settings. Both front ends go through it, so an option means the same and is
//! refused with the same line whichever way it came.

use anyhow::{Result, bail};
use std::path::{Path, PathBuf};

use crate::compare::config::{Comparison, Origin, Overrides, resolve, resolve_source};
use crate::io::run_folder::{CONFIG_FILE, timestamp};
use crate::toml_config::Source;

/// The most worker threads (`jobs`): each holds a world and a model.
pub const MAX_JOBS: i64 = 256;

/// The battery cache when none is given.
pub const DEFAULT_CACHE: &str = "runs/.cache";

/// Where a comparison's configuration comes from.
#[derive(Debug, Clone, Default)]
pub enum ConfigInput {
    /// The embedded default (`afford compare --print-config`), or on resume the folder's own.
    #[default]
    Default,
    /// A TOML file; its relative paths are relative to its folder.
    File(PathBuf),
    /// A configuration text (a Python dict as TOML); its relative paths are relative to the
    /// working directory.
    Text(Source),
}

/// The options of one comparison; `None` leaves the configuration's value or the default
/// named on the field. Messages name an option by its flag (`--jobs`).
#[derive(Debug, Clone)]
pub struct CompareOptions {
    /// The configuration.
    pub config: ConfigInput,
    /// Values laid over the configuration's (seeds, trials, strategies, catalogue, the
    /// Python entries).
    pub overrides: Overrides,
    /// The comparison folder (default `runs/compare__<timestamp>`).
    pub out: Option<PathBuf>,
    /// The folder of the battery cache (default [`DEFAULT_CACHE`]).
    pub cache: PathBuf,
    /// Worker threads, 1 to [`MAX_JOBS`] (default: the number of cores); results do not
    /// depend on it.
    pub jobs: Option<i64>,
    /// Continue the comparison in `out`: finished runs are kept, unfinished ones resumed.
    pub resume: bool,
}

impl Default for CompareOptions {
    fn default() -> Self {
        Self {
            config: ConfigInput::Default,
            overrides: Overrides::default(),
            out: None,
            cache: PathBuf::from(DEFAULT_CACHE),
            jobs: None,
            resume: false,
        }
    }
}

impl CompareOptions {
    /// The checked configuration and where it came from: the configuration input with the
    /// overrides laid over it. A resumed comparison without a configuration is the folder's
    /// own `config.toml`.
    pub fn resolve(&self) -> Result<(Comparison, Origin)> {
        match (&self.config, self.resumed_config()) {
            (ConfigInput::Default, Some(path)) => resolve(Some(&path), &self.overrides),
            (ConfigInput::Default, None) => resolve(None, &self.overrides),
            (ConfigInput::File(path), _) => resolve(Some(path), &self.overrides),
            (ConfigInput::Text(source), _) => {
                resolve_source(Some(source.clone()), Some(Path::new("")), &self.overrides)
            }
        }
    }

    /// The worker threads: the option checked, else the number of cores.
    pub fn jobs(&self) -> Result<usize> {
        match self.jobs {
            None => Ok(std::thread::available_parallelism().map_or(1, |n| n.get())),
            Some(j) if (1..=MAX_JOBS).contains(&j) => Ok(j as usize),
            Some(j) => bail!("--jobs {j}: must be in [1, {MAX_JOBS}]"),
        }
    }

    /// The comparison folder: the option, else a new `runs/compare__<timestamp>`; a resume
    /// needs the option.
    pub fn out(&self) -> Result<PathBuf> {
        match (&self.out, self.resume) {
            (Some(out), _) => Ok(out.clone()),
            (None, true) => bail!("--resume needs --out DIR, the comparison folder to continue"),
            (None, false) => Ok(PathBuf::from("runs").join(format!("compare__{}", timestamp()))),
        }
    }

    /// The `config.toml` of the folder a resume continues, when it has one.
    fn resumed_config(&self) -> Option<PathBuf> {
        let out = self.out.as_ref().filter(|_| self.resume)?;
        Some(out.join(CONFIG_FILE)).filter(|path| path.is_file())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jobs_and_out_are_checked_with_the_flags_names() {
        let options = CompareOptions {
            jobs: Some(0),
            ..CompareOptions::default()
        };
        let err = options.jobs().unwrap_err().to_string();
        assert_eq!(err, "--jobs 0: must be in [1, 256]");
        let resumed = CompareOptions {
            resume: true,
            ..CompareOptions::default()
        };
        assert!(
            resumed
                .out()
                .unwrap_err()
                .to_string()
                .starts_with("--resume needs --out")
        );
        let (config, origin) = CompareOptions::default().resolve().unwrap();
        assert!(origin.is_default());
        assert!(config.seeds >= 1);
    }
}
