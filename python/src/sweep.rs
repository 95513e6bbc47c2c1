//! The native half of `afford.sweep`: a comparison cut into tasks that carry their inputs, for
//! a scheduler without a shared file system (Ray).
//!
//! The driver resolves the configuration once ([`SweepPlan`]); a task receives the resolved
//! configuration as the TOML text a comparison folder's `config.toml` holds (paths already
//! absolute), so every task resolves exactly the comparison the driver did, and the bytes of
//! every file that configuration makes a world read (catalogue files, their meshes and
//! material libraries), shipped for the task's duration under the driver's paths
//! (`afford_env::ship`), so a task needs no shared file system. A battery is built as shards
//! of its scenes ([`sweep_battery_scenes`]) joined into its cache-file bytes
//! ([`sweep_battery`]); a run task ([`sweep_unit`]) returns the files of one run unit given
//! its world's batteries' bytes; the driver alone writes the comparison folder: it
//! stores each result as it arrives ([`SweepFolder`], so a killed driver resumes with what it
//! had) and then finishes the folder as `afford compare` does ([`SweepFolder::finish`]). Each
//! call runs with the GIL released on a rayon pool of the threads it is given: the CPUs its
//! task asked for, so tasks never oversubscribe a node.

use std::path::PathBuf;

use afford_experiments::compare::battery::{self, Battery, BatterySpec, Cached, Scene};
use afford_experiments::compare::config::{Comparison, Overrides, resolve_source};
use afford_experiments::compare::runner::{
    self, CHECKPOINTS_FILE, COMMAND, Options, UnitFiles, pool, run_unit_files, unit_world,
};
use afford_experiments::compare::units::{RunUnit, run_units, scene_units};
use afford_experiments::io::run_folder::RunFolder;
use afford_experiments::toml_config::Source;
use anyhow::{Result, anyhow, bail};
use indicatif::ProgressBar;
use pyo3::prelude::*;
use pyo3::pybacked::PyBackedBytes;
use pyo3::types::PyBytes;

use crate::compare::{Strategy, resolve_config, stopped, strategy_maker};
use crate::errors::{ToPy, error};
use crate::explore::Failure;

/// The name a task's configuration text carries in error messages.
const TASK_CONFIG: &str = "sweep config.toml";

/// A resolved comparison, as the driver of a sweep sees it: the configuration text every task
/// receives, the run units and the batteries of every world.
#[pyclass(frozen, module = "afford._native")]
pub struct SweepPlan {
    comparison: Comparison,
    /// The resolved configuration as TOML (what `config.toml` holds).
    #[pyo3(get)]
    config: String,
    /// Every run unit, in the comparison's order: `(id, world)`, the world being the index of
    /// the batteries it is scored on.
    #[pyo3(get)]
    units: Vec<(String, usize)>,
    /// Every battery: `(world, index within the world, name, cache key, scenes)`.
    #[pyo3(get)]
    batteries: Vec<(usize, usize, String, String, usize)>,
    /// The files the configuration makes a world read (catalogue files, their meshes and
    /// material libraries), which every task is shipped.
    #[pyo3(get)]
    files: Vec<String>,
    /// The Python strategies the configuration names (entries of kind `python`).
    #[pyo3(get)]
    python: Vec<String>,
}

#[pymethods]
impl SweepPlan {
    /// The resolved comparison of `config_json` (a dict's JSON, relative paths relative to the
    /// working directory), `config_path` (a TOML file) or neither (the embedded default), with
    /// the Python entries `strategies` as `afford.compare` takes them.
    #[new]
    #[pyo3(signature = (config_json=None, config_path=None, strategies=Vec::new()))]
    fn new(
        config_json: Option<&str>,
        config_path: Option<PathBuf>,
        strategies: Vec<Strategy>,
    ) -> PyResult<Self> {
        let comparison = resolve_config(config_json, config_path.as_deref(), &strategies)?;
        let value = toml::Value::try_from(&*comparison).to_py()?;
        let config = toml::to_string_pretty(&value).to_py()?;
        let units = run_units(&comparison)
            .into_iter()
            .map(|u| {
                let world = unit_world(&comparison, u.entry);
                (u.id, world)
            })
            .collect();
        let mut batteries = Vec::new();
        for (w, world) in comparison.worlds().iter().enumerate() {
            for (i, spec) in world.specs.iter().enumerate() {
                let (key, _) = spec.key().to_py()?;
                let scenes = scene_units(&spec.battery).len();
                batteries.push((w, i, spec.battery.name.clone(), key, scenes));
            }
        }
        let mut catalogues = Vec::new();
        named_files(&value, &mut catalogues);
        let mut files: Vec<String> = Vec::new();
        for catalogue in catalogues {
            for file in afford_env::input_files(catalogue.as_ref()).to_py()? {
                let file = file.display().to_string();
                if !files.contains(&file) {
                    files.push(file);
                }
            }
        }
        let python = comparison
            .strategies
            .iter()
            .filter(|e| e.is_python())
            .map(|e| e.name.clone())
            .collect();
        Ok(Self {
            comparison,
            config,
            units,
            batteries,
            files,
            python,
        })
    }

    /// The bytes of every file of `files`, read from the driver's disk, for the tasks.
    fn file_bytes<'py>(&self, py: Python<'py>) -> PyResult<Vec<(String, Bound<'py, PyBytes>)>> {
        self.files
            .iter()
            .map(|file| {
                let bytes = std::fs::read(file)
                    .map_err(|e| error(format!("{file}: cannot read the file: {e}")))?;
                Ok((file.clone(), PyBytes::new(py, &bytes)))
            })
            .collect()
    }

    /// The cache-file bytes of battery `index` of world `world` if `cache` holds it, sound and
    /// made from the same material (then no task needs to build it), else `None`.
    fn cached<'py>(
        &self,
        py: Python<'py>,
        cache: PathBuf,
        world: usize,
        index: usize,
    ) -> PyResult<Option<Bound<'py, PyBytes>>> {
        let spec = spec_of(&self.comparison, world, index).to_py()?;
        let (key, material) = spec.key().to_py()?;
        if !matches!(
            battery::load_cached(&cache, &key, &material).to_py()?,
            Cached::Valid(_)
        ) {
            return Ok(None);
        }
        let bytes = std::fs::read(battery::cache_path(&cache, &key)).to_py()?;
        Ok(Some(PyBytes::new(py, &bytes)))
    }
}

/// Collects every string value under a key `catalogue` in `value`.
fn named_files(value: &toml::Value, files: &mut Vec<String>) {
    match value {
        toml::Value::Table(table) => {
            for (key, item) in table {
                match item {
                    toml::Value::String(path) if key == "catalogue" => files.push(path.clone()),
                    other => named_files(other, files),
                }
            }
        }
        toml::Value::Array(items) => items.iter().for_each(|item| named_files(item, files)),
        _ => {}
    }
}

/// The comparison of a task's configuration text (a [`SweepPlan`]'s `config`).
fn task_comparison(config: &str) -> Result<Comparison> {
    let source = Source::embedded(TASK_CONFIG, config);
    Ok(resolve_source(Some(source), None, &Overrides::default())?.0)
}

/// Battery `index` of world `world`.
fn spec_of(comparison: &Comparison, world: usize, index: usize) -> Result<&BatterySpec> {
    comparison
        .worlds()
        .get(world)
        .and_then(|w| w.specs.get(index))
        .ok_or_else(|| anyhow!("battery {index} of world {world}: no such battery"))
}

/// The files a task is shipped (`SweepPlan::file_bytes`), for [`afford_env::ship`].
type ShippedFiles = Vec<(PathBuf, PyBackedBytes)>;

/// Ships `files` to this process while `work` runs.
fn with_files<T>(files: &ShippedFiles, work: impl FnOnce() -> Result<T>) -> Result<T> {
    let shipped = files
        .iter()
        .map(|(path, bytes)| (path.clone(), bytes.to_vec()))
        .collect();
    let _shipped = afford_env::ship(shipped);
    work()
}

/// A battery task's bytes: `work` on battery `index` of world `world` of the comparison
/// `config`, with `files` shipped and the GIL released.
fn battery_task<'py>(
    py: Python<'py>,
    config: &str,
    world: usize,
    index: usize,
    files: &ShippedFiles,
    work: impl FnOnce(&BatterySpec) -> Result<Vec<u8>> + Send,
) -> PyResult<Bound<'py, PyBytes>> {
    let bytes = py
        .detach(|| {
            with_files(files, || {
                let comparison = task_comparison(config)?;
                work(spec_of(&comparison, world, index)?)
            })
        })
        .to_py()?;
    Ok(PyBytes::new(py, &bytes))
}

/// Task: builds the scenes `scenes` (indices in the battery's scene order) of battery
/// `index` of world `world` of the comparison `config` with `threads` threads; returns them
/// as JSON, for [`sweep_battery`].
#[pyfunction]
#[pyo3(signature = (config, world, index, scenes, threads, files=Vec::new()))]
pub fn sweep_battery_scenes<'py>(
    py: Python<'py>,
    config: &str,
    world: usize,
    index: usize,
    scenes: Vec<usize>,
    threads: usize,
    files: ShippedFiles,
) -> PyResult<Bound<'py, PyBytes>> {
    battery_task(py, config, world, index, &files, |spec| {
        let built =
            pool(threads)?.install(|| spec.build_scenes(&scenes, &ProgressBar::hidden()))?;
        Ok(serde_json::to_vec(&built)?)
    })
}

/// Task: the cache-file bytes of battery `index` of world `world` of the comparison `config`
/// from its scene shards `parts` ([`sweep_battery_scenes`]' results, in scene order): the
/// battery one machine builds, byte for byte.
#[pyfunction]
#[pyo3(signature = (config, world, index, parts, files=Vec::new()))]
pub fn sweep_battery<'py>(
    py: Python<'py>,
    config: &str,
    world: usize,
    index: usize,
    parts: Vec<PyBackedBytes>,
    files: ShippedFiles,
) -> PyResult<Bound<'py, PyBytes>> {
    battery_task(py, config, world, index, &files, |spec| {
        let (key, material) = spec.key()?;
        let mut scenes: Vec<Scene> = Vec::new();
        for part in &parts {
            scenes.extend(serde_json::from_slice::<Vec<Scene>>(part)?);
        }
        battery::cache_bytes(&spec.assemble(&key, &material, scenes)?)
    })
}

/// Task: runs the run unit `id` of the comparison `config`, scored on `batteries` (the
/// cache-file bytes of its world's batteries, in order), with `threads` threads and the
/// Python entries' `strategies`; returns its files as `(path relative to runs/<id>/, bytes)`,
/// sorted. A failed Python call is the error's cause, as in `afford.compare`.
#[pyfunction]
#[pyo3(signature = (config, id, batteries, threads, strategies=Vec::new(), files=Vec::new()))]
pub fn sweep_unit<'py>(
    py: Python<'py>,
    config: &str,
    id: &str,
    batteries: Vec<PyBackedBytes>,
    threads: usize,
    strategies: Vec<Strategy>,
    files: ShippedFiles,
) -> PyResult<Vec<(String, Bound<'py, PyBytes>)>> {
    let failure = Failure::default();
    let make = strategy_maker(&strategies, &failure);
    let unit = py
        .detach(|| {
            with_files(&files, || -> Result<UnitFiles> {
                let comparison = task_comparison(config)?;
                let unit = find_unit(&comparison, id)?;
                let world = unit_world(&comparison, unit.entry);
                let specs = &comparison.worlds()[world].specs;
                if specs.len() != batteries.len() {
                    bail!(
                        "unit {id}: {} batteries given, its world has {}",
                        batteries.len(),
                        specs.len()
                    );
                }
                let loaded = specs
                    .iter()
                    .zip(&batteries)
                    .map(|(spec, bytes)| shipped_battery(spec, bytes))
                    .collect::<Result<Vec<_>>>()?;
                pool(threads)?.install(|| run_unit_files(&comparison, id, &loaded, Some(&make)))
            })
        })
        .map_err(|e| stopped(py, &e, &failure))?;
    Ok(unit
        .files
        .iter()
        .map(|(path, bytes)| (path.display().to_string(), PyBytes::new(py, bytes)))
        .collect())
}

/// The run unit `id` of `comparison`.
fn find_unit(comparison: &Comparison, id: &str) -> Result<RunUnit> {
    run_units(comparison)
        .into_iter()
        .find(|u| u.id == id)
        .ok_or_else(|| anyhow!("unit {id}: not a run of this comparison"))
}

/// The battery of `spec` from cache-file bytes shipped to a task or back to the driver.
fn shipped_battery(spec: &BatterySpec, bytes: &[u8]) -> Result<Battery> {
    let (key, material) = spec.key()?;
    match battery::from_cache_bytes(bytes, &material, &format!("battery {}", spec.battery.name))? {
        Cached::Valid(battery) => Ok(battery),
        Cached::Absent => bail!(
            "battery {} ({key}): bytes of another battery",
            spec.battery.name
        ),
        Cached::Rejected(why) => bail!("{why}"),
    }
}

/// The comparison folder of a sweep, held (locked) by the driver while results arrive.
#[pyclass(module = "afford._native")]
pub struct SweepFolder {
    comparison: Comparison,
    folder: Option<RunFolder>,
    out: PathBuf,
}

#[pymethods]
impl SweepFolder {
    /// Opens `out` for the comparison of `plan` (refused if it holds a run, unless `resume`
    /// and its `config.toml` is the plan's).
    #[new]
    #[pyo3(signature = (plan, out, resume=false))]
    fn new(plan: &SweepPlan, out: PathBuf, resume: bool) -> PyResult<Self> {
        let folder = RunFolder::open(&out, COMMAND, &*plan.comparison, resume).to_py()?;
        Ok(Self {
            comparison: plan.comparison.clone(),
            folder: Some(folder),
            out,
        })
    }

    /// The ids of the run units already finished in the folder (kept by a resume).
    fn finished(&self) -> Vec<String> {
        run_units(&self.comparison)
            .into_iter()
            .filter(|u| {
                self.out
                    .join("runs")
                    .join(&u.id)
                    .join(CHECKPOINTS_FILE)
                    .exists()
            })
            .map(|u| u.id)
            .collect()
    }

    /// Stores the files of finished run unit `id` into `runs/<id>/` (its `checkpoints.csv`
    /// last), checked first.
    fn store(
        &self,
        py: Python<'_>,
        id: String,
        files: Vec<(PathBuf, PyBackedBytes)>,
    ) -> PyResult<()> {
        let files = files
            .into_iter()
            .map(|(path, bytes)| (path, bytes.to_vec()))
            .collect();
        let result = UnitFiles { id, files };
        let units = run_units(&self.comparison);
        py.detach(|| result.store(&self.out, &units)).to_py()
    }

    /// Stores the cache-file bytes of every battery (as the plan lists them) into `cache`,
    /// releases the folder, and finishes it as `afford compare` does with `jobs` threads:
    /// `metrics.csv` and the report, from the stored units (a unit missing is run here).
    /// Returns the summary `afford compare` prints. `strategies` are the Python entries' (for
    /// a unit missing, never the case after a sweep).
    #[pyo3(signature = (batteries, cache, jobs, strategies=Vec::new()))]
    fn finish(
        &mut self,
        py: Python<'_>,
        batteries: Vec<PyBackedBytes>,
        cache: PathBuf,
        jobs: usize,
        strategies: Vec<Strategy>,
    ) -> PyResult<String> {
        if self.folder.take().is_none() {
            return Err(error(format!("{}: already finished", self.out.display())));
        }
        let comparison = &self.comparison;
        let out = &self.out;
        let failure = Failure::default();
        let make = strategy_maker(&strategies, &failure);
        py.detach(|| -> Result<String> {
            let specs: Vec<&BatterySpec> =
                comparison.worlds().iter().flat_map(|w| &w.specs).collect();
            if specs.len() != batteries.len() {
                bail!(
                    "{} batteries given, the comparison has {}",
                    batteries.len(),
                    specs.len()
                );
            }
            afford_experiments::io::derived_store::keep_in(&cache)?;
            for (spec, bytes) in specs.into_iter().zip(&batteries) {
                let (key, material) = spec.key()?;
                if !matches!(
                    battery::load_cached(&cache, &key, &material)?,
                    Cached::Valid(_)
                ) {
                    battery::store(&cache, &shipped_battery(spec, bytes)?)?;
                }
            }
            let options = Options {
                out,
                cache: &cache,
                resume: true,
                jobs,
                python: Some(&make),
            };
            runner::run(comparison, &options)
        })
        .map_err(|e| stopped(py, &e, &failure))
    }
}

/// Registers the sweep's classes and functions in `m`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<SweepPlan>()?;
    m.add_class::<SweepFolder>()?;
    m.add_function(wrap_pyfunction!(sweep_battery_scenes, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_battery, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_unit, m)?)?;
    Ok(())
}
