//! Studies from Python: `afford compare` run by the CLI's own code
//! (`afford_experiments::compare`), with entries whose strategies are Python callables beside
//! the built-in ones.
//!
//! The configuration is a path (as `--config`), a JSON text (a Python dict, its relative paths
//! relative to the working directory) or none (the embedded default); each Python strategy is
//! an entry of kind `python` that `config.toml` records with the callable's qualified name.
//! The comparison runs with the GIL released; each decision of a Python entry takes it back
//! for the call, from whichever worker thread runs that entry's run. A failed call stops the
//! comparison with an `afford.Error` naming the run and the trial, caused by (`__cause__`) the
//! call's own exception; finished runs and logged trials are kept, and a resume from Python
//! continues them.

use std::path::{Path, PathBuf};

use afford_agent::Acquisition;
use afford_experiments::compare::config::{Comparison, Overrides, resolve, resolve_source};
use afford_experiments::compare::runner::{self, Options};
use afford_experiments::compare::units::run_units;
use afford_experiments::progress::{EVERY, Progress, Sink};
use afford_experiments::toml_config::Source;
use pyo3::prelude::*;

use crate::errors::{ToPy, error};
use crate::explore::{Failure, PythonStrategy};
use crate::progress::python_lines;

/// Runs (or with `resume` continues) a comparison into `out` and returns the summary
/// `afford compare` prints. `strategies` are `(entry name, qualified name, callable)`;
/// `progress`, if given, is called with a progress line every few seconds and once more at
/// the end of a success.
#[pyfunction]
#[pyo3(signature = (out, config_json=None, config_path=None, strategies=Vec::new(), resume=false, jobs=None, cache=None, progress=None))]
#[allow(clippy::too_many_arguments)]
pub fn compare(
    py: Python<'_>,
    out: PathBuf,
    config_json: Option<&str>,
    config_path: Option<PathBuf>,
    strategies: Vec<Strategy>,
    resume: bool,
    jobs: Option<usize>,
    cache: Option<PathBuf>,
    progress: Option<Py<PyAny>>,
) -> PyResult<String> {
    let config = resolve_config(config_json, config_path.as_deref(), &strategies)?;
    let jobs = match jobs {
        Some(0) => return Err(error("jobs 0: must be at least 1")),
        Some(j) => j,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let cache = cache.unwrap_or_else(|| PathBuf::from("runs").join(".cache"));
    afford_experiments::io::derived_store::keep_in(&cache).to_py()?;
    let failure = Failure::default();
    let make = strategy_maker(&strategies, &failure);
    let options = Options {
        out: &out,
        cache: &cache,
        resume,
        jobs,
        python: Some(&make),
    };
    let units = run_units(&config).into_iter().map(|u| u.id).collect();
    let lines = python_lines(progress);
    let lines = lines.as_ref().map(|sink| sink as Sink);
    py.detach(|| {
        Progress::runs("compare", &out, units)
            .report(lines, EVERY, || runner::run(&config, &options))
    })
    .map_err(|e| stopped(py, &e, &failure))
}

/// A Python strategy given to the runner: `(entry name, qualified name, callable)`.
pub type Strategy = (String, String, Py<PyAny>);

/// The comparison of `config_json` (a dict's JSON, relative paths relative to the working
/// directory), `config_path` (a TOML file) or neither (the embedded default), with the Python
/// entries `strategies`.
pub fn resolve_config(
    config_json: Option<&str>,
    config_path: Option<&Path>,
    strategies: &[Strategy],
) -> PyResult<Comparison> {
    let overrides = python_overrides(strategies);
    let (config, _) = match (config_json, config_path) {
        (Some(json), _) => resolve_source(
            Some(Source::from_json("config", json).to_py()?),
            Some(Path::new("")),
            &overrides,
        ),
        (None, path) => resolve(path, &overrides),
    }
    .to_py()?;
    Ok(config)
}

/// The overrides that add or complete the entries of `strategies` (kind `python`).
fn python_overrides(strategies: &[Strategy]) -> Overrides {
    Overrides {
        python: strategies
            .iter()
            .map(|(name, callable, _)| (name.clone(), callable.clone()))
            .collect(),
        ..Overrides::default()
    }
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

/// The `afford.Error` of a stopped comparison, caused by the failed Python call if any.
pub fn stopped(py: Python<'_>, e: &anyhow::Error, failure: &Failure) -> PyErr {
    let stopped = error(format!("{e:#}"));
    if let Some(cause) = failure.lock().ok().and_then(|mut slot| slot.take()) {
        stopped.set_cause(py, Some(cause));
    }
    stopped
}
