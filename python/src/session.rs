//! Ask/tell sessions for Python: the study library's [`Session`] (the explorer's halves on
//! the caller's images), so `afford.Session` writes the folder `afford session` writes.
//!
//! The options are `afford explore`'s, mapped onto [`ExploreOptions`] as the CLI's are; the
//! images arrive as NumPy arrays (the Python layer reads files into them). Every refusal is an
//! `afford.Error` with the CLI's line, the folder left as it was. The GIL is released while
//! the model works.

use std::path::PathBuf;

use afford_agent::{Outcome, SceneImage, TrialRecord};
use afford_env::{Action, Randomization};
use afford_experiments::explore_options::ExploreOptions;
use afford_experiments::session::{Session, images, parse_reason};
use numpy::ndarray::{Array2, Array3};
use numpy::{
    IntoPyArray, PyArray2, PyArray3, PyReadonlyArray2, PyReadonlyArray3, PyUntypedArrayMethods,
};
use pyo3::prelude::*;

use crate::errors::{ToPy, error};
use crate::learner::{depth_and_camera, rgb_bytes};

/// An open session (see the module documentation).
#[pyclass(module = "afford._native", unsendable)]
pub struct NativeSession {
    session: Session,
}

#[pymethods]
impl NativeSession {
    /// A new session in `out` with the options of `afford explore` (`None` leaves the config
    /// file's value or the default); with `resume`, the session already in `out`, whose
    /// `config.toml` then holds the options (none may be given), or a new one where `out`
    /// holds none.
    #[new]
    #[pyo3(signature = (
        out, resume=false, strategy=None, seed=None, trials=None, yaws=None, stride=None,
        noise=None, noise_aware=false, use_mask=false, kappa=None, epsilon=None, model=None,
        channels=None, config=None,
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        out: PathBuf,
        resume: bool,
        strategy: Option<String>,
        seed: Option<u64>,
        trials: Option<usize>,
        yaws: Option<u32>,
        stride: Option<u32>,
        noise: Option<f64>,
        noise_aware: bool,
        use_mask: bool,
        kappa: Option<f64>,
        epsilon: Option<f64>,
        model: Option<String>,
        channels: Option<String>,
        config: Option<PathBuf>,
    ) -> PyResult<Self> {
        let options = ExploreOptions {
            strategy,
            seed,
            trials,
            yaws,
            stride,
            noise,
            noise_aware,
            use_mask,
            kappa,
            epsilon,
            model,
            channels,
            config,
            ..ExploreOptions::default()
        };
        let session = if resume && out.join("config.toml").is_file() {
            py.detach(|| Session::open(&out)).to_py()?
        } else {
            let config = options.resolve().to_py()?;
            Session::create(&out, &config).to_py()?
        };
        Ok(Self { session })
    }

    /// The next decision on an (H, W, 3) uint8 image, with its (H, W) float32 depth and the
    /// camera's JSON (both or neither) and its (H, W) bool object mask: the ask as JSON and the
    /// candidates as (m, 3) float64 rows `(u, v, yaw)`.
    #[pyo3(signature = (rgb, depth=None, camera_json=None, mask=None))]
    fn ask<'py>(
        &mut self,
        py: Python<'py>,
        rgb: PyReadonlyArray3<'py, u8>,
        depth: Option<PyReadonlyArray2<'py, f32>>,
        camera_json: Option<&str>,
        mask: Option<PyReadonlyArray2<'py, bool>>,
    ) -> PyResult<(String, Bound<'py, PyArray2<f64>>)> {
        let (rgb, width, height) = rgb_bytes(&rgb)?;
        let depth = match (depth, camera_json) {
            (Some(depth), Some(camera)) => Some(depth_and_camera(&depth, camera, width, height)?),
            (None, None) => None,
            (Some(_), None) => {
                return Err(error(
                    "depth: needs camera= (the camera, as afford render --camera writes it), \
                     which turns depth into height",
                ));
            }
            (None, Some(_)) => return Err(error("camera: goes with depth=")),
        };
        let mask = match mask {
            Some(mask) => {
                let shape = mask.shape();
                if shape != [height as usize, width as usize] {
                    return Err(error(format!(
                        "mask: the mask has shape {shape:?}, the image is {height}×{width} (H×W)"
                    )));
                }
                Some(mask.as_array().iter().copied().collect())
            }
            None => None,
        };
        let image = SceneImage {
            width,
            height,
            rgb,
            depth,
            mask,
        };
        let session = &mut self.session;
        let (ask, candidates) = py.detach(|| session.ask(image)).to_py()?;
        let ask = serde_json::to_string(&ask).map_err(json_error)?;
        Ok((ask, candidate_rows(py, &candidates)?))
    }

    /// The outcome of the pending grasp: `success` 1 or 0, `reason` by its log name. With
    /// `object` or `actual_pixel`, `lift` and `randomization_json`, the full outcome a
    /// simulator reports (see `Session::tell_outcome`); else the asked pixel reached. Returns
    /// the trial's record as the JSON line of `trials.jsonl`.
    #[pyo3(signature = (success, reason=None, object=None, actual_pixel=None, lift=None,
                        randomization_json=None))]
    #[allow(clippy::too_many_arguments)]
    fn tell(
        &mut self,
        py: Python<'_>,
        success: i64,
        reason: Option<&str>,
        object: Option<String>,
        actual_pixel: Option<(u32, u32)>,
        lift: Option<f64>,
        randomization_json: Option<&str>,
    ) -> PyResult<String> {
        let success = match success {
            1 => true,
            0 => false,
            other => {
                return Err(error(format!(
                    "success={other}: must be 1 (held) or 0 (not held)"
                )));
            }
        };
        let reason = reason.map(parse_reason).transpose().to_py()?;
        let session = &mut self.session;
        let full = object.is_some() || lift.is_some() || randomization_json.is_some();
        let record: TrialRecord = if full {
            let Some(reason) = reason else {
                return Err(error("reason: a full outcome names its reason"));
            };
            let randomization = randomization_json
                .map(serde_json::from_str::<Randomization>)
                .transpose()
                .map_err(|e| error(format!("randomization: {e}")))?;
            let outcome = Outcome {
                success,
                reason,
                actual_pixel: actual_pixel.map(|(u, v)| [u, v]),
                lift: lift.unwrap_or(0.0),
                randomization,
            };
            let object = object.unwrap_or_default();
            py.detach(|| session.tell_outcome(object, outcome))
                .to_py()?
        } else {
            py.detach(|| session.tell(success, reason)).to_py()?
        };
        serde_json::to_string(&record).map_err(json_error)
    }

    /// The decision asked for and not yet told, as JSON, if any.
    fn pending(&self) -> PyResult<Option<String>> {
        self.session
            .pending()
            .map(|ask| serde_json::to_string(ask).map_err(json_error))
            .transpose()
    }

    /// Outcomes told so far.
    fn told(&self) -> usize {
        self.session.trials().len()
    }

    /// Trials the session makes in all.
    fn total_trials(&self) -> usize {
        self.session.config().trials
    }

    /// Whether every configured trial has been told.
    fn is_done(&self) -> bool {
        self.session.is_done()
    }

    /// The session's seed.
    fn seed(&self) -> u64 {
        self.session.config().seed
    }

    /// The session's resolved configuration, as the TOML of its `config.toml`.
    fn config_toml(&self) -> PyResult<String> {
        toml::to_string(&**self.session.config()).map_err(|e| error(e.to_string()))
    }

    /// The physics world's configuration (`ENV.toml`'s keys) as JSON: the world afford's own
    /// env builds to drive the session as `afford explore` explores.
    fn env_config_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.session.config().env).map_err(json_error)
    }

    /// Warnings raised while resuming.
    fn warnings(&self) -> Vec<String> {
        self.session.warnings().to_vec()
    }

    /// The folder.
    fn dir(&self) -> PathBuf {
        self.session.dir().to_path_buf()
    }
}

/// A value that could not be written as JSON, as an `afford.Error`.
fn json_error(e: serde_json::Error) -> PyErr {
    error(e.to_string())
}

/// The candidates as (m, 3) float64 rows `(u, v, yaw)`.
fn candidate_rows<'py>(
    py: Python<'py>,
    candidates: &[Action],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let rows: Vec<f64> = candidates
        .iter()
        .flat_map(|a| [f64::from(a.pixel[0]), f64::from(a.pixel[1]), a.yaw])
        .collect();
    let array =
        Array2::from_shape_vec((candidates.len(), 3), rows).map_err(|e| error(e.to_string()))?;
    Ok(array.into_pyarray(py))
}

/// The (H, W, 3) uint8 image of a file, as `afford session ask --image` reads it.
#[pyfunction]
fn read_rgb(py: Python<'_>, path: PathBuf) -> PyResult<Bound<'_, PyArray3<u8>>> {
    let (bytes, width, height) = images::read_rgb(&path).to_py()?;
    let array = Array3::from_shape_vec((height as usize, width as usize, 3), bytes)
        .map_err(|e| error(e.to_string()))?;
    Ok(array.into_pyarray(py))
}

/// The (H, W) bool mask of a `width × height` image's mask file (not 0 is object).
#[pyfunction]
fn read_mask(
    py: Python<'_>,
    path: PathBuf,
    width: u32,
    height: u32,
) -> PyResult<Bound<'_, PyArray2<bool>>> {
    let mask = images::read_mask(&path, width, height).to_py()?;
    let array = Array2::from_shape_vec((height as usize, width as usize), mask)
        .map_err(|e| error(e.to_string()))?;
    Ok(array.into_pyarray(py))
}

/// The scene seed of `trial` in a run seeded with `seed`: the scene `afford explore` shows
/// at that trial.
#[pyfunction]
fn scene_seed(seed: u64, trial: usize) -> u64 {
    afford_agent::seeds::scene_seed(seed, trial)
}

/// Adds the session's class and functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativeSession>()?;
    m.add_function(wrap_pyfunction!(read_rgb, m)?)?;
    m.add_function(wrap_pyfunction!(read_mask, m)?)?;
    m.add_function(wrap_pyfunction!(scene_seed, m)?)?;
    Ok(())
}
