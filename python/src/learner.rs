//! The learner and the features for Python: the filter bank on NumPy images and the smoothed
//! Beta model on NumPy descriptors, through the same calls as `afford features` and
//! `afford learner fit` / `predict`, so that the numbers are the CLI's bit for bit.
//!
//! Arrays are read in any memory layout and copied once into the Rust vectors the library
//! takes; long calls (the bank, a fit, many posteriors) release the GIL.

use std::path::PathBuf;

use afford_agent::{Channel, DepthImage, View};
use afford_agent::{FeatureParams, Perception};
use afford_env::Camera;
use afford_learner::{
    BayesLogistic, BayesLogisticParams, Dataset, FitParams, Posterior, Prior, PriorPrecision,
    SmoothedBeta as Model,
};
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2};
use numpy::{PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::env::DEPTH_FAR;
use crate::errors::{ToPy, error};

/// The feature names of the channels in `channels` (comma-separated, as `--channels`).
#[pyfunction]
#[pyo3(signature = (channels="saturation"))]
pub fn feature_names(channels: &str) -> PyResult<Vec<String>> {
    Ok(FeatureParams::from_list(channels).to_py()?.feature_names())
}

/// An (H, W, 3) uint8 image as the row-major bytes and the size.
pub fn rgb_bytes(rgb: &PyReadonlyArray3<u8>) -> PyResult<(Vec<u8>, u32, u32)> {
    let shape = rgb.shape();
    if shape[2] != 3 {
        return Err(error(format!(
            "rgb: expected shape (H, W, 3), got ({}, {}, {})",
            shape[0], shape[1], shape[2]
        )));
    }
    let bytes: Vec<u8> = rgb.as_array().iter().copied().collect();
    Ok((bytes, shape[1] as u32, shape[0] as u32))
}

/// An (H, W) float32 depth array and a camera's JSON, checked against a `width × height`
/// image: the depth's shape and the camera's size must be the image's, every depth a number
/// (the env's [`DEPTH_FAR`] and beyond read as a miss, `+inf`).
pub fn depth_and_camera(
    depth: &PyReadonlyArray2<f32>,
    camera: &str,
    width: u32,
    height: u32,
) -> PyResult<(Vec<f32>, Camera)> {
    let shape = depth.shape();
    if shape != [height as usize, width as usize] {
        return Err(error(format!(
            "depth: the depth image has shape {shape:?}, the image is {height}×{width} (H×W)"
        )));
    }
    let values: Vec<f32> = depth
        .as_array()
        .iter()
        .map(|&d| if d >= DEPTH_FAR { f32::INFINITY } else { d })
        .collect();
    if values.iter().any(|d| d.is_nan()) {
        return Err(error("depth: every value must be a number, found NaN"));
    }
    let camera: Camera =
        serde_json::from_str(camera).map_err(|e| error(format!("camera: not a camera: {e}")))?;
    if (camera.width, camera.height) != (width, height) {
        return Err(error(format!(
            "camera: the camera is {}×{}, the image {width}×{height}",
            camera.width, camera.height
        )));
    }
    Ok((values, camera))
}

/// An image to describe: its RGB bytes and size, the channels, and for the depth channel the
/// depth image (along the optical axis; the env's [`DEPTH_FAR`] and beyond read as a miss, as
/// `+inf` in `afford render --depth`'s file) with its camera.
struct Image {
    bytes: Vec<u8>,
    width: u32,
    height: u32,
    features: FeatureParams,
    depth: Option<(Vec<f32>, Camera)>,
}

impl Image {
    /// Checks the arrays against each other: the depth's shape and the camera's size must be
    /// the image's, and the depth channel needs both (which are ignored without it).
    fn new(
        rgb: &PyReadonlyArray3<u8>,
        channels: &str,
        depth: Option<PyReadonlyArray2<f32>>,
        camera_json: Option<&str>,
    ) -> PyResult<Self> {
        let (bytes, width, height) = rgb_bytes(rgb)?;
        let features = FeatureParams::from_list(channels).to_py()?;
        let depth = if features.channels.contains(&Channel::Depth) {
            let (Some(depth), Some(camera)) = (depth, camera_json) else {
                return Err(error(
                    "channels: the depth channel needs depth= (an (H, W) float32 array) and \
                     camera= (the camera, as afford render --camera writes it)",
                ));
            };
            Some(depth_and_camera(&depth, camera, width, height)?)
        } else {
            None
        };
        Ok(Self {
            bytes,
            width,
            height,
            features,
            depth,
        })
    }

    /// The perception of the image's size and channels, and the image seen through it.
    fn look(&self) -> anyhow::Result<(Perception, View)> {
        let perception = Perception::new(self.width, self.height, &self.features)?;
        let depth = self
            .depth
            .as_ref()
            .map(|(depth, camera)| DepthImage { depth, camera });
        let view = perception.look_at(&self.bytes, depth)?;
        Ok((perception, view))
    }
}

/// The (151·channels, H, W) float32 response maps of an (H, W, 3) uint8 image.
#[pyfunction]
#[pyo3(signature = (rgb, channels="saturation", depth=None, camera_json=None))]
pub fn bank<'py>(
    py: Python<'py>,
    rgb: PyReadonlyArray3<'py, u8>,
    channels: &str,
    depth: Option<PyReadonlyArray2<'py, f32>>,
    camera_json: Option<&str>,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let image = Image::new(&rgb, channels, depth, camera_json)?;
    let (d, maps) = py
        .detach(|| -> anyhow::Result<(usize, Vec<f32>)> {
            let (perception, view) = image.look()?;
            Ok((perception.num_features(), perception.response_maps(&view)?))
        })
        .to_py()?;
    let (h, w) = (image.height as usize, image.width as usize);
    let array = Array3::from_shape_vec((d, h, w), maps).map_err(|e| error(e.to_string()))?;
    Ok(array.into_pyarray(py))
}

/// The (m, 151·channels) float64 descriptors of an (H, W, 3) uint8 image at (m, 2) pixels
/// `(u, v)`.
#[pyfunction]
#[pyo3(signature = (rgb, pixels, channels="saturation", depth=None, camera_json=None))]
pub fn describe<'py>(
    py: Python<'py>,
    rgb: PyReadonlyArray3<'py, u8>,
    pixels: PyReadonlyArray2<'py, i64>,
    channels: &str,
    depth: Option<PyReadonlyArray2<'py, f32>>,
    camera_json: Option<&str>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let image = Image::new(&rgb, channels, depth, camera_json)?;
    let (w, h) = (image.width, image.height);
    let shape = pixels.shape();
    if shape[1] != 2 {
        return Err(error(format!(
            "pixels: expected shape (m, 2), got ({}, {})",
            shape[0], shape[1]
        )));
    }
    let mut list = Vec::with_capacity(shape[0]);
    for row in pixels.as_array().rows() {
        let (u, v) = (row[0], row[1]);
        if u < 0 || v < 0 || u >= i64::from(w) || v >= i64::from(h) {
            return Err(error(format!(
                "pixels: pixel [{u}, {v}] is outside the {w}x{h} image"
            )));
        }
        list.push([u as u32, v as u32]);
    }
    let values = py
        .detach(|| -> anyhow::Result<(usize, Vec<f64>)> {
            let (perception, view) = image.look()?;
            let all: Vec<usize> = (0..perception.num_features()).collect();
            Ok((all.len(), perception.describe(&view, &list, &all)?))
        })
        .to_py()?;
    let (d, values) = values;
    let array =
        Array2::from_shape_vec((list.len(), d), values).map_err(|e| error(e.to_string()))?;
    Ok(array.into_pyarray(py))
}

/// A 2-D float64 array as row-major values and the column count.
pub fn rows(name: &str, x: &PyReadonlyArray2<f64>) -> PyResult<(Vec<f64>, usize)> {
    let values: Vec<f64> = x.as_array().iter().copied().collect();
    if let Some(bad) = values.iter().find(|v| !v.is_finite()) {
        return Err(error(format!(
            "{name}: every value must be finite, found {bad}"
        )));
    }
    Ok((values, x.shape()[1]))
}

/// Posteriors as four float64 arrays `(alpha, beta, mean, var)`.
pub type PosteriorArrays<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

/// The posteriors as four float64 arrays `(alpha, beta, mean, var)`.
pub fn posterior_arrays<'py>(py: Python<'py>, posteriors: &[Posterior]) -> PosteriorArrays<'py> {
    let column = |f: &dyn Fn(&Posterior) -> f64| -> Vec<f64> { posteriors.iter().map(f).collect() };
    (
        column(&|p| p.alpha).into_pyarray(py),
        column(&|p| p.beta).into_pyarray(py),
        column(&|p| p.mean()).into_pyarray(py),
        column(&|p| p.variance()).into_pyarray(py),
    )
}

/// The smoothed Beta model (native half of `afford.SmoothedBeta`): no model until the first
/// `fit`, `add` or `load`. Descriptors are any numbers, unless the model is given the
/// perception's channels: then they fix the descriptor length, and `model.json` records them
/// as the explorer records them (nothing for saturation alone).
#[pyclass(module = "afford._native", name = "NativeSmoothedBeta")]
pub struct NativeSmoothedBeta {
    prior: Prior,
    features: Option<FeatureParams>,
    model: Option<Model>,
}

impl NativeSmoothedBeta {
    fn fitted(&self) -> PyResult<&Model> {
        self.model
            .as_ref()
            .ok_or_else(|| error("the model has no data yet: call fit, add or load first"))
    }

    /// A model wrapped for Python.
    pub fn wrap(model: Model) -> PyResult<Self> {
        Ok(Self {
            prior: model.prior(),
            features: match model.channels() {
                [] => None,
                names => Some(FeatureParams::from_recorded(names).to_py()?),
            },
            model: Some(model),
        })
    }

    /// Refuses descriptors of `d` features that the channels do not give.
    fn check_length(&self, name: &str, d: usize) -> PyResult<()> {
        let Some(features) = &self.features else {
            return Ok(());
        };
        let expected = features.num_features();
        if d == expected {
            return Ok(());
        }
        Err(error(format!(
            "{name}: {d} features per row, the channels {} give {expected}",
            self.channels().unwrap_or_default().join(",")
        )))
    }

    /// The channels' names, if the model has channels.
    fn channels(&self) -> Option<Vec<String>> {
        let features = self.features.as_ref()?;
        Some(
            features
                .channels
                .iter()
                .map(|c| c.name().to_string())
                .collect(),
        )
    }

    /// What `model.json` records: the explorer's form of the channels.
    fn recorded(&self) -> Vec<String> {
        self.features
            .as_ref()
            .map_or_else(Vec::new, FeatureParams::recorded)
    }
}

#[pymethods]
impl NativeSmoothedBeta {
    #[new]
    #[pyo3(signature = (alpha=1.0, beta=1.0, channels=None))]
    fn new(alpha: f64, beta: f64, channels: Option<&str>) -> PyResult<Self> {
        Ok(Self {
            prior: Prior::new(alpha, beta).to_py()?,
            features: channels.map(FeatureParams::from_list).transpose().to_py()?,
            model: None,
        })
    }

    /// The descriptor channels in descriptor order, or `None` for descriptors of any kind.
    #[getter]
    #[pyo3(name = "channels")]
    fn channel_names(&self) -> Option<Vec<String>> {
        self.channels()
    }

    /// Fits the kernel weights by minimising the leave-one-out loss (`afford learner fit`).
    #[pyo3(signature = (x, successes, failures, restarts=5, seed=0, standardize=false, max_iter=None))]
    #[allow(clippy::too_many_arguments)]
    fn fit<'py>(
        &mut self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
        successes: PyReadonlyArray1<'py, f64>,
        failures: PyReadonlyArray1<'py, f64>,
        restarts: usize,
        seed: u64,
        standardize: bool,
        max_iter: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (values, d) = rows("X", &x)?;
        self.check_length("X", d)?;
        let s = successes.as_array().to_vec();
        let u = failures.as_array().to_vec();
        let data = Dataset::from_parts(d, values, s, u).to_py()?;
        let params = FitParams::default()
            .prior(self.prior)
            .restarts(restarts)
            .seed(seed)
            .standardize(standardize)
            .max_iter(max_iter.unwrap_or(FitParams::default().max_iter));
        let fit = py.detach(|| params.fit(&data)).to_py()?;
        let summary = PyDict::new(py);
        summary.set_item("loss", fit.loss)?;
        summary.set_item("active", fit.active.clone())?;
        summary.set_item("iterations", fit.iterations)?;
        summary.set_item("best_start", fit.best)?;
        summary.set_item("standardize", standardize)?;
        self.model = Some(fit.model.with_channels(self.recorded()));
        Ok(summary)
    }

    /// The kernel weights (z-score units when standardised).
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(self.fitted()?.weights().to_vec().into_pyarray(py))
    }

    /// The features with a non-zero weight, increasing.
    #[getter]
    fn active_features(&self) -> PyResult<Vec<usize>> {
        Ok(self.fitted()?.active_features())
    }

    /// The prior `(alpha, beta)`.
    #[getter]
    fn prior(&self) -> (f64, f64) {
        (self.prior.alpha, self.prior.beta)
    }

    /// Training points.
    #[getter]
    fn n(&self) -> usize {
        self.model.as_ref().map_or(0, Model::n)
    }

    /// The posteriors at the rows of `x` (raw features): `(alpha, beta, mean, var)`.
    fn posterior<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<PosteriorArrays<'py>> {
        let model = self.fitted()?;
        let (values, d) = rows("X", &x)?;
        if d != model.d() {
            return Err(error(format!(
                "X: {d} features per row, the model has {}",
                model.d()
            )));
        }
        let posteriors = py.detach(|| model.posteriors(&values));
        Ok(posterior_arrays(py, &posteriors))
    }

    /// Adds one trial: raw features `x` with `s` successes and `u` failures, in O(d); the
    /// first addition to an empty model starts one with zero weights.
    fn add(&mut self, x: PyReadonlyArray1<'_, f64>, s: f64, u: f64) -> PyResult<()> {
        let x = x.as_array().to_vec();
        if self.model.is_none() {
            self.check_length("x", x.len())?;
            let empty = Model::new(Dataset::new(x.len()), vec![0.0; x.len()], self.prior, None);
            self.model = Some(empty.to_py()?.with_channels(self.recorded()));
        }
        let model = self.model.as_mut().expect("set above");
        model.add(&x, s, u).to_py()
    }

    /// Writes the model as the CLI's `model.json`.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        afford_experiments::io::write_json_atomic(&path, self.fitted()?).to_py()
    }

    /// Reads a `model.json` (from `afford learner fit`, `afford explore`, or `save`).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let model: Model = afford_experiments::io::read_json(&path, "model").to_py()?;
        Self::wrap(model)
    }
}

/// The Bayesian logistic model (native half of `afford.BayesLogistic`), always fitted: built
/// by `fit`, `load`, or an explorer's `model()`.
#[pyclass(module = "afford._native", name = "NativeBayesLogistic")]
pub struct NativeBayesLogistic {
    model: BayesLogistic,
}

impl NativeBayesLogistic {
    /// A model wrapped for Python.
    pub fn wrap(model: BayesLogistic) -> Self {
        Self { model }
    }
}

#[pymethods]
impl NativeBayesLogistic {
    /// Fits the model to raw features `x` (n, d) with per-point counts; `prior_precision`
    /// `None` lets the evidence choose it; `channels` (comma-separated), if given, are
    /// recorded as the descriptors' channels.
    #[staticmethod]
    #[pyo3(signature = (x, successes, failures, prior_precision=None, channels=None))]
    fn fit<'py>(
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
        successes: PyReadonlyArray1<'py, f64>,
        failures: PyReadonlyArray1<'py, f64>,
        prior_precision: Option<f64>,
        channels: Option<&str>,
    ) -> PyResult<Self> {
        let recorded = match channels {
            Some(list) => FeatureParams::from_list(list).to_py()?.recorded(),
            None => Vec::new(),
        };
        let (values, d) = rows("X", &x)?;
        let data = Dataset::from_parts(
            d,
            values,
            successes.as_array().to_vec(),
            failures.as_array().to_vec(),
        )
        .to_py()?;
        let precision = prior_precision.map_or(PriorPrecision::Evidence, PriorPrecision::Fixed);
        let params = BayesLogisticParams::default().prior_precision(precision);
        let model = py.detach(|| params.fit(&data)).to_py()?;
        Ok(Self {
            model: model.with_channels(recorded),
        })
    }

    /// The weights' prior precision λ of the last fit.
    #[getter]
    fn prior_precision(&self) -> f64 {
        self.model.prior_precision()
    }

    /// The features the model reads (those of nonzero spread), increasing.
    #[getter]
    fn active_features(&self) -> Vec<usize> {
        self.model.active_features()
    }

    /// The descriptor channels recorded, or `None`.
    #[getter]
    fn channels(&self) -> Option<Vec<String>> {
        match self.model.channels() {
            [] => None,
            names => Some(names.to_vec()),
        }
    }

    /// Training points.
    #[getter]
    fn n(&self) -> usize {
        self.model.n()
    }

    /// The posteriors at the rows of `x` (raw features): `(alpha, beta, mean, var)`, the Beta
    /// of each query's predictive mean and variance.
    fn posterior<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<PosteriorArrays<'py>> {
        let (values, d) = rows("X", &x)?;
        if d != self.model.d() {
            return Err(error(format!(
                "X: {d} features per row, the model has {}",
                self.model.d()
            )));
        }
        let posteriors = py.detach(|| self.model.posteriors(&values));
        Ok(posterior_arrays(py, &posteriors))
    }

    /// Adds one trial and updates the posterior (a rank-one update and two Newton steps).
    fn add(&mut self, x: PyReadonlyArray1<'_, f64>, s: f64, u: f64) -> PyResult<()> {
        let x = x.as_array().to_vec();
        if x.len() != self.model.d() {
            return Err(error(format!(
                "x: {} features, the model has {}",
                x.len(),
                self.model.d()
            )));
        }
        self.model.add(&x, s, u).to_py()
    }

    /// Writes the model as the CLI's `model.json`.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        afford_experiments::io::write_json_atomic(&path, &self.model).to_py()
    }

    /// Reads a logistic `model.json` (from `afford learner fit --model bayes-logistic`,
    /// `afford explore`, or `save`).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let model: BayesLogistic = afford_experiments::io::read_json(&path, "model").to_py()?;
        Ok(Self { model })
    }

    /// The family a `model.json` holds: "smoothed-beta" or "bayes-logistic".
    #[staticmethod]
    fn family(path: PathBuf) -> PyResult<&'static str> {
        Ok(afford_experiments::io::read_model(&path)
            .to_py()?
            .kind()
            .name())
    }
}
