//! The `afford` command line inside the package: [`run_cli`] is the cargo binary's own code
//! (`afford_cli::run`), which the console script `afford` calls, and the catalogue, the
//! default configurations and the ground truth as calls of the study library.

use std::ffi::OsString;
use std::path::PathBuf;

use afford_env::{Action, Catalogue, EnvConfig, GraspEnv};
use afford_experiments::compare::config::DEFAULT_TOML as COMPARE_TOML;
use afford_experiments::env_config::{check_noise, check_truth_samples, truth_seed, yaw_radians};
use afford_experiments::explore_options::ExploreOptions;
use afford_experiments::reproduce::config::DEFAULT_TOML as REPRODUCE_TOML;
use pyo3::prelude::*;

use crate::errors::{ConfigError, ToPy};

/// Runs the `afford` command line with `args` (the program name first), the GIL released, and
/// returns its exit code; it prints to the process's standard output and error.
#[pyfunction]
fn run_cli(py: Python<'_>, args: Vec<OsString>) -> i32 {
    py.detach(|| afford_cli::run(args))
}

/// The objects of the built-in catalogue, or of `catalogue` laid over it, as `afford objects
/// --json` prints them.
#[pyfunction]
#[pyo3(signature = (catalogue=None))]
fn objects_json(catalogue: Option<PathBuf>) -> PyResult<String> {
    let catalogue = Catalogue::resolve(catalogue.as_deref()).to_py()?;
    serde_json::to_string(&catalogue.objects()).to_py()
}

/// The default configuration of `command` (`compare`, `reproduce`, or `explore`: a run's
/// `config.toml` with the default strategy, greedy) as TOML.
#[pyfunction]
fn default_config(command: &str) -> PyResult<String> {
    match command {
        "compare" => Ok(COMPARE_TOML.to_string()),
        "reproduce" => Ok(REPRODUCE_TOML.to_string()),
        "explore" => {
            let options = ExploreOptions {
                strategy: Some("greedy".to_string()),
                ..ExploreOptions::default()
            };
            toml::to_string_pretty(&*options.resolve().to_py()?).to_py()
        }
        other => Err(ConfigError::new_err(format!(
            "print_config {other:?}: one of \"compare\", \"explore\", \"reproduce\""
        ))),
    }
}

/// The Monte-Carlo ground truth at `pixel` in the scene of `object` and `seed`, the hand
/// turned by `yaw` degrees, as `afford truth --pixel` prints it (JSON).
#[pyfunction]
#[pyo3(signature = (object, pixel, yaw=0.0, samples=64, seed=0, noise=None, catalogue=None))]
#[allow(clippy::too_many_arguments)]
fn truth_json(
    py: Python<'_>,
    object: String,
    pixel: (u32, u32),
    yaw: f64,
    samples: usize,
    seed: u64,
    noise: Option<f64>,
    catalogue: Option<PathBuf>,
) -> PyResult<String> {
    check_truth_samples(samples).to_py()?;
    let noise = check_noise(noise).to_py()?;
    let yaw = yaw_radians(yaw).to_py()?;
    let mut config = EnvConfig {
        objects: vec![object],
        catalogue,
        ..EnvConfig::default()
    };
    config.resolve_paths(std::path::Path::new(""));
    if let Some(noise) = noise {
        config.noise = noise;
    }
    let truth = py.detach(|| {
        let mut env = GraspEnv::new(config)?;
        env.reset(Some(seed));
        let action = Action::turned([pixel.0, pixel.1], yaw);
        env.success_probability_at(&action, samples, truth_seed(seed))
    });
    let mut value = serde_json::to_value(truth.to_py()?).to_py()?;
    if !afford_env::is_unturned(&yaw)
        && let Some(fields) = value.as_object_mut()
    {
        fields.insert("yaw".to_string(), yaw.into());
    }
    serde_json::to_string(&value).to_py()
}

/// Adds the command line and its queries to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run_cli, m)?)?;
    m.add_function(wrap_pyfunction!(objects_json, m)?)?;
    m.add_function(wrap_pyfunction!(default_config, m)?)?;
    m.add_function(wrap_pyfunction!(truth_json, m)?)?;
    Ok(())
}
