//! Studies from Python: `afford compare` run by the CLI's own code
//! (`afford_experiments::compare`), with entries whose strategies are Python callables beside
//! the built-in ones.
//!
//! The configuration is a path (as `--config`), a JSON text (a Python dict, its relative paths
//! relative to the working directory) or none (the embedded default); each Python strategy is
//! an entry of kind `python` that `config.toml` records with the callable's qualified name.
//! The comparison runs with the GIL released; each decision of a Python entry takes it back
//! for the call, from whichever worker thread runs that entry's run. A failed call stops the
//! comparison with an `afford.ExploreError` naming the run and the trial, caused by (`__cause__`) the
//! call's own exception; finished runs and logged trials are kept, and a resume from Python
//! continues them.

use std::path::{Path, PathBuf};

use afford_agent::acquisition::Acquisition;
use afford_experiments::compare::config::{Comparison, Overrides};
use afford_experiments::compare::runner::{self, Options};
use afford_experiments::compare::units::run_units;
use afford_experiments::compare_options::{CompareOptions, ConfigInput};
use afford_experiments::progress::{EVERY, Progress, Sink};
use afford_experiments::toml_config::Source;
use pyo3::prelude::*;

use crate::errors::{ExploreError, ToPy, python_error};
use crate::explore::{Failure, PythonStrategy};
use crate::progress::python_lines;

/// The study library's `CompareOptions`, typed from Python's keywords: the configuration
/// (`config_json`, a dict's JSON whose relative paths are relative to the working directory;
/// `config_path`, a TOML file; neither: the embedded default), the overrides of `afford
/// compare`'s flags, the folder, the cache, the threads and `resume`.
#[pyclass(module = "afford._native", name = "CompareOptions", frozen)]
pub struct NativeCompareOptions(CompareOptions);

#[pymethods]
impl NativeCompareOptions {
    #[new]
    #[pyo3(signature = (*, config_json=None, config_path=None, seeds=None, base_seed=None,
        trials=None, catalogue=None, out=None, cache=None, jobs=None, resume=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        config_json: Option<&str>,
        config_path: Option<PathBuf>,
        seeds: Option<i64>,
        base_seed: Option<i64>,
        trials: Option<i64>,
        catalogue: Option<PathBuf>,
        out: Option<PathBuf>,
        cache: Option<PathBuf>,
        jobs: Option<i64>,
        resume: bool,
    ) -> PyResult<Self> {
        let defaults = CompareOptions::default();
        Ok(Self(CompareOptions {
            config: config_input(config_json, config_path)?,
            overrides: Overrides {
                seeds,
                base_seed,
                trials,
                catalogue,
                ..Overrides::default()
            },
            out,
            cache: cache.unwrap_or(defaults.cache),
            jobs,
            resume,
        }))
    }
}

/// Runs (or continues) the comparison of `options` and returns the summary `afford compare`
/// prints. `strategies` are `(entry name, qualified name, callable)`; `progress`, if given, is
/// called with a progress line every few seconds and once more at the end of a success.
#[pyfunction]
#[pyo3(signature = (options, strategies=Vec::new(), progress=None))]
pub fn compare(
    py: Python<'_>,
    options: &NativeCompareOptions,
    strategies: Vec<Strategy>,
    progress: Option<Py<PyAny>>,
) -> PyResult<String> {
    let mut options = options.0.clone();
    options.overrides.python = python_entries(&strategies);
    let (config, _) = options.resolve().to_py()?;
    let jobs = options.jobs().to_py()?;
    let out = options.out().to_py()?;
    afford_experiments::io::derived_store::keep_in(&options.cache).to_py()?;
    let failure = Failure::default();
    let make = strategy_maker(&strategies, &failure);
    let runner_options = Options {
        out: &out,
        cache: &options.cache,
        resume: options.resume,
        jobs,
        python: Some(&make),
    };
    let units = run_units(&config).into_iter().map(|u| u.id).collect();
    let lines = python_lines(progress);
    let lines = lines.as_ref().map(|sink| sink as Sink);
    py.detach(|| {
        Progress::runs("compare", &out, units)
            .report(lines, EVERY, || runner::run(&config, &runner_options))
    })
    .map_err(|e| stopped(py, &e, &failure))
}

/// A Python strategy given to the runner: `(entry name, qualified name, callable)`.
pub type Strategy = (String, String, Py<PyAny>);

/// The configuration input of `config_json` or `config_path` (neither: the default).
fn config_input(config_json: Option<&str>, config_path: Option<PathBuf>) -> PyResult<ConfigInput> {
    Ok(match (config_json, config_path) {
        (Some(json), _) => ConfigInput::Text(Source::from_json("config", json).to_py()?),
        (None, Some(path)) => ConfigInput::File(path),
        (None, None) => ConfigInput::Default,
    })
}

/// The comparison of `config_json` (a dict's JSON, relative paths relative to the working
/// directory), `config_path` (a TOML file) or neither (the embedded default), with the Python
/// entries `strategies`.
pub fn resolve_config(
    config_json: Option<&str>,
    config_path: Option<&Path>,
    strategies: &[Strategy],
) -> PyResult<Comparison> {
    let options = CompareOptions {
        config: config_input(config_json, config_path.map(Path::to_path_buf))?,
        overrides: Overrides {
            python: python_entries(strategies),
            ..Overrides::default()
        },
        ..CompareOptions::default()
    };
    Ok(options.resolve().to_py()?.0)
}

/// The entries of `strategies` as the overrides name them: (entry name, qualified name).
fn python_entries(strategies: &[Strategy]) -> Vec<(String, String)> {
    strategies
        .iter()
        .map(|(name, callable, _)| (name.clone(), callable.clone()))
        .collect()
}

/// The runner's maker of each run's strategy for the Python entries `strategies`; a failed
/// call is kept in `failure` (see [`stopped`]).
pub fn strategy_maker<'a>(
    strategies: &'a [Strategy],
    failure: &'a Failure,
) -> impl Fn(&str, u64) -> anyhow::Result<Box<dyn Acquisition>> + Sync + 'a {
    move |name: &str, seed: u64| -> anyhow::Result<Box<dyn Acquisition>> {
        let callable = strategies
            .iter()
            .find(|(entry, _, _)| entry == name)
            .map(|(_, _, callable)| Python::attach(|py| callable.clone_ref(py)))
            .ok_or_else(|| anyhow::anyhow!("no Python strategy for entry '{name}'"))?;
        Ok(Box::new(PythonStrategy::new(
            callable,
            seed,
            failure.clone(),
        )))
    }
}

/// The exception of a stopped comparison: an `ExploreError` caused by the failed Python call
/// if one failed, else the error's own.
pub fn stopped(py: Python<'_>, e: &anyhow::Error, failure: &Failure) -> PyErr {
    match failure.lock().ok().and_then(|mut slot| slot.take()) {
        Some(cause) => {
            let stopped = ExploreError::new_err(format!("{e:#}"));
            stopped.set_cause(py, Some(cause));
            stopped
        }
        None => python_error(e),
    }
}
