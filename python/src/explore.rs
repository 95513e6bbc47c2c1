//! The explorer for Python: the agent's own loop (`afford_agent::Explorer`), choosing with a
//! built-in strategy or with a Python callable, in memory trial by trial, or into the run
//! folder `afford explore` writes.
//!
//! The keyword options arrive typed, as [`NativeExploreOptions`], the study library's
//! `ExploreOptions` that `afford explore`'s flags fill too: an option means what the flag means
//! and a bad one is refused with the same line.
//!
//! A Python strategy is called as `strategy(posteriors, candidates, trial, rng)` with a fresh
//! `numpy.random.Generator` per trial, seeded from the trial's own branch of the seed tree
//! (`afford_agent::seeds::foreign_strategy_seed`), so its run is as reproducible as a built-in
//! one. The GIL is released while the world and the model work and taken back for the call.
//! A failing call (an exception, a non-integer, an index out of range) ends `step` with that
//! Python exception; the trials before it stay in the explorer.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use afford_agent::Result as AgentResult;
use afford_agent::acquisition::Acquisition;
use afford_agent::seeds::foreign_strategy_seed;
use afford_agent::{AgentError, Explorer, GraspWorld};
use afford_env::Action;
use afford_experiments::explore_options::ExploreOptions;
use afford_experiments::explore_run::{self, Bars, ForeignStrategy};
use afford_experiments::progress::{EVERY, Progress, Sink};
use afford_learner::Posterior;
use indicatif::ProgressBar;
use numpy::IntoPyArray;
use numpy::ndarray::Array2;
use pyo3::exceptions::{PyIndexError, PyTypeError};
use pyo3::prelude::*;
use rand::Rng;

use crate::errors::{ToPy, error, python_error};
use crate::learner::{NativeBayesLogistic, NativeSmoothedBeta, posterior_arrays};
use crate::model::PythonModel;
use crate::progress::python_lines;

/// The Python exception of the last failed call, kept for `step` to raise.
pub type Failure = Arc<Mutex<Option<PyErr>>>;

/// The Python exception kept in `failure`, if a call failed, else the exception of `e`.
pub fn raised(failure: &Failure, e: impl Into<anyhow::Error>) -> PyErr {
    match failure.lock().ok().and_then(|mut slot| slot.take()) {
        Some(failed_call) => failed_call,
        None => python_error(&e.into()),
    }
}

/// A strategy written in Python; see the module documentation.
pub struct PythonStrategy {
    callable: Py<PyAny>,
    run_seed: u64,
    failure: Failure,
}

impl std::fmt::Debug for PythonStrategy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("PythonStrategy")
    }
}

impl PythonStrategy {
    /// The strategy calling `callable` in a run seeded with `run_seed`; a failed call's
    /// exception goes to `failure`.
    pub fn new(callable: Py<PyAny>, run_seed: u64, failure: Failure) -> Self {
        Self {
            callable,
            run_seed,
            failure,
        }
    }

    /// One call of the callable, and its index checked.
    fn call(
        &self,
        py: Python<'_>,
        posteriors: &[Posterior],
        candidates: &[Action],
        trial: usize,
    ) -> PyResult<usize> {
        let (alpha, beta, mean, var) = posterior_arrays(py, posteriors);
        let posteriors_tuple = py
            .import("afford.learner")?
            .getattr("Posteriors")?
            .call1((alpha, beta, mean, var))?;
        let pixels = candidate_array(py, candidates)?;
        let rng = py
            .import("numpy.random")?
            .getattr("default_rng")?
            .call1((foreign_strategy_seed(self.run_seed, trial),))?;
        let chosen = self
            .callable
            .bind(py)
            .call1((posteriors_tuple, pixels, trial, rng))?;
        let index = if chosen.is_instance_of::<pyo3::types::PyBool>() {
            None
        } else {
            chosen
                .call_method0("__index__")
                .ok()
                .and_then(|i| i.extract::<i64>().ok())
        };
        let Some(index) = index else {
            return Err(PyTypeError::new_err(format!(
                "the strategy returned {}, not an integer index",
                chosen.repr()?
            )));
        };
        let m = posteriors.len();
        usize::try_from(index)
            .ok()
            .filter(|&i| i < m)
            .ok_or_else(|| {
                PyIndexError::new_err(format!(
                    "the strategy returned index {index}, outside 0..{m} (the candidates)"
                ))
            })
    }
}

/// The candidates as a Python strategy sees them: the (m, 2) int64 pixels `(u, v)` when the
/// hand keeps the paper's orientation (every yaw 0), else (m, 3) float64 rows `(u, v, yaw)`,
/// the yaw in radians.
fn candidate_array<'py>(py: Python<'py>, candidates: &[Action]) -> PyResult<Bound<'py, PyAny>> {
    let m = candidates.len();
    let shaped = |e: numpy::ndarray::ShapeError| error(e.to_string());
    if candidates.iter().all(|a| a.yaw == 0.0) {
        let pixels: Vec<i64> = candidates
            .iter()
            .flat_map(|a| a.pixel.map(i64::from))
            .collect();
        let array = Array2::from_shape_vec((m, 2), pixels).map_err(shaped)?;
        return Ok(array.into_pyarray(py).into_any());
    }
    let rows: Vec<f64> = candidates
        .iter()
        .flat_map(|a| [f64::from(a.pixel[0]), f64::from(a.pixel[1]), a.yaw])
        .collect();
    let array = Array2::from_shape_vec((m, 3), rows).map_err(shaped)?;
    Ok(array.into_pyarray(py).into_any())
}

impl Acquisition for PythonStrategy {
    fn name(&self) -> &'static str {
        afford_agent::seeds::FOREIGN_STRATEGY_LABEL
    }

    fn choose(&self, _: &[Posterior], _: usize, _: &mut dyn Rng) -> AgentResult<usize> {
        Err(AgentError::BadParameter {
            name: "strategy",
            problem: "a Python strategy chooses among candidates (choose_at)".to_string(),
        })
    }

    fn choose_at(
        &self,
        posteriors: &[Posterior],
        candidates: &[Action],
        trial: usize,
        _: &mut dyn Rng,
    ) -> AgentResult<usize> {
        Python::attach(|py| self.call(py, posteriors, candidates, trial)).map_err(|e| {
            let problem = format!("the Python strategy failed at trial {trial}: {e}");
            if let Ok(mut slot) = self.failure.lock() {
                *slot = Some(e);
            }
            AgentError::BadParameter {
                name: "strategy",
                problem,
            }
        })
    }
}

/// An explorer of the physics world, stepped from Python (see the module documentation).
#[pyclass(module = "afford._native", unsendable)]
pub struct NativeExplorer {
    explorer: Explorer<GraspWorld>,
    failure: Failure,
}

#[pymethods]
impl NativeExplorer {
    /// An explorer configured by `options`, choosing with `strategy` when it is a Python
    /// callable (else with the configured strategy), and learning with `model` when it is a
    /// Python model (else with the configured family).
    #[new]
    #[pyo3(signature = (options, strategy=None, model=None))]
    fn new(
        py: Python<'_>,
        options: &NativeExploreOptions,
        strategy: Option<Py<PyAny>>,
        model: Option<Py<PyAny>>,
    ) -> PyResult<Self> {
        let config = options.0.resolve().to_py()?;
        let failure = Failure::default();
        let strategy: Box<dyn Acquisition> = match strategy {
            Some(callable) => Box::new(PythonStrategy::new(callable, config.seed, failure.clone())),
            None => config.strategy.build().to_py()?,
        };
        let model = model.map(|object| PythonModel::new(object, failure.clone()));
        let explorer = py
            .detach(|| {
                let builder = Explorer::builder(config).strategy(strategy);
                match model {
                    Some(model) => builder.model(Box::new(model)).build(),
                    None => builder.build(),
                }
            })
            .map_err(|e| raised(&failure, e))?;
        Ok(Self { explorer, failure })
    }

    /// Runs the next trial; returns its record as the JSON line of `trials.jsonl`.
    fn step(&mut self, py: Python<'_>) -> PyResult<String> {
        let explorer = &mut self.explorer;
        match py.detach(|| explorer.step()) {
            Ok(record) => serde_json::to_string(&record).map_err(|e| error(e.to_string())),
            Err(e) => Err(raised(&self.failure, e)),
        }
    }

    /// Whether the configured number of trials has been made.
    fn is_done(&self) -> bool {
        self.explorer.is_done()
    }

    /// Trials made.
    fn trials(&self) -> usize {
        self.explorer.trials().len()
    }

    /// Trials the run makes in all.
    fn total_trials(&self) -> usize {
        self.explorer.config().trials
    }

    /// Ends the run with the schedule's final refit, if due.
    fn finish(&mut self, py: Python<'_>) -> PyResult<()> {
        let explorer = &mut self.explorer;
        py.detach(|| explorer.finish().map(|_| ())).to_py()
    }

    /// A copy of the current model: a `NativeSmoothedBeta` or a `NativeBayesLogistic`.
    fn model(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let channels = self.explorer.config().features.recorded();
        match self.explorer.model() {
            afford_learner::Model::SmoothedBeta(model) => Ok(Py::new(
                py,
                NativeSmoothedBeta::wrap(model.clone().with_channels(channels))?,
            )?
            .into_any()),
            afford_learner::Model::BayesLogistic(model) => Ok(Py::new(
                py,
                NativeBayesLogistic::wrap(model.clone().with_channels(channels)),
            )?
            .into_any()),
        }
    }
}

/// Runs (or with `resume` continues) `afford explore` with `options` into the run folder `out`,
/// the GIL released; returns the summary `afford explore` prints, as JSON. With `strategy`, a
/// Python callable whose qualified name is `callable_name`, the run chooses with it and
/// `config.toml` records it as a Python strategy; a failed call raises its exception, the
/// trials before it on disk. `progress`, if given, is called with a progress line every few
/// seconds and once more at the end of a success.
#[pyfunction]
#[pyo3(signature = (options, out, resume=false, strategy=None, callable_name=None, progress=None))]
fn explore_folder(
    py: Python<'_>,
    options: &NativeExploreOptions,
    out: std::path::PathBuf,
    resume: bool,
    strategy: Option<Py<PyAny>>,
    callable_name: Option<String>,
    progress: Option<Py<PyAny>>,
) -> PyResult<String> {
    let config = options.0.resolve().to_py()?;
    let failure = Failure::default();
    let foreign = strategy.map(|callable| ForeignStrategy {
        strategy: Box::new(PythonStrategy::new(callable, config.seed, failure.clone())),
        callable: callable_name.unwrap_or_else(|| "?".to_string()),
    });
    let lines = python_lines(progress);
    let lines = lines.as_ref().map(|sink| sink as Sink);
    let summary = py
        .detach(|| {
            let bar = ProgressBar::hidden();
            let bars = Bars::single(&bar);
            Progress::trials("explore", &bar).report(lines, EVERY, || match foreign {
                Some(foreign) => {
                    explore_run::run_foreign(&out, &config, foreign, resume, bars, &mut |_| Ok(()))
                }
                None => explore_run::run(&out, &config, resume, bars, &mut |_| Ok(())),
            })
        })
        .map_err(|e| raised(&failure, e))?;
    serde_json::to_string(&summary).map_err(|e| error(e.to_string()))
}

/// The study library's `ExploreOptions`, typed from Python's keywords (their Python names
/// are the flags' without `--`); `None` (or `False`) leaves the config file's value or the
/// default. A value of the wrong type is a `TypeError` naming the argument.
#[pyclass(module = "afford._native", name = "ExploreOptions", frozen)]
pub struct NativeExploreOptions(ExploreOptions);

#[pymethods]
impl NativeExploreOptions {
    #[new]
    #[pyo3(signature = (*, strategy=None, trials=None, seed=None, objects=None, catalogue=None,
        kappa=None, epsilon=None, noise_aware=false, batch=None, noise=None, stride=None, yaws=None,
        use_mask=false, channels=None, model=None, config=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        strategy: Option<String>,
        trials: Option<usize>,
        seed: Option<u64>,
        objects: Option<String>,
        catalogue: Option<PathBuf>,
        kappa: Option<f64>,
        epsilon: Option<f64>,
        noise_aware: bool,
        batch: Option<usize>,
        noise: Option<f64>,
        stride: Option<u32>,
        yaws: Option<u32>,
        use_mask: bool,
        channels: Option<String>,
        model: Option<String>,
        config: Option<PathBuf>,
    ) -> Self {
        Self(ExploreOptions {
            strategy,
            trials,
            seed,
            objects,
            catalogue,
            kappa,
            epsilon,
            noise_aware,
            batch,
            noise,
            stride,
            yaws,
            use_mask,
            channels,
            model,
            config,
        })
    }

    /// The options' run configuration, resolved and checked, as the TOML of a run folder's
    /// `config.toml`.
    fn config_toml(&self) -> PyResult<String> {
        let config = self.0.resolve().to_py()?;
        toml::to_string_pretty(&*config).to_py()
    }
}

/// Adds the explorer's class and functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativeExplorer>()?;
    m.add_class::<NativeExploreOptions>()?;
    m.add_function(wrap_pyfunction!(explore_folder, m)?)?;
    Ok(())
}
