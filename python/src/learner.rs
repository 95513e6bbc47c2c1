//! The learner and the features for Python: the filter bank on NumPy images and the smoothed
//! Beta model on NumPy descriptors, through the same calls as `afford features` and
//! `afford learner fit` / `predict`, so that the numbers are the CLI's bit for bit.
//!
//! Arrays are read in any memory layout and copied once into the Rust vectors the library
//! takes; long calls (the bank, a fit, many posteriors) release the GIL.

use std::path::PathBuf;

use afford_agent::{FeatureParams, Perception};
use afford_learner::{Dataset, FitParams, Posterior, Prior, SmoothedBeta as Model};
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2};
use numpy::{PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{ToPy, error};

/// The feature names of the channels in `channels` (comma-separated, as `--channels`).
#[pyfunction]
#[pyo3(signature = (channels="saturation"))]
pub fn feature_names(channels: &str) -> PyResult<Vec<String>> {
    Ok(FeatureParams::from_list(channels).to_py()?.feature_names())
}

/// An (H, W, 3) uint8 image as the row-major bytes and the size.
fn rgb_bytes(rgb: &PyReadonlyArray3<u8>) -> PyResult<(Vec<u8>, u32, u32)> {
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

/// The (151, H, W) float32 response maps of the saturation of an (H, W, 3) uint8 image.
#[pyfunction]
pub fn bank<'py>(
    py: Python<'py>,
    rgb: PyReadonlyArray3<'py, u8>,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let (bytes, w, h) = rgb_bytes(&rgb)?;
    let maps = py
        .detach(|| -> anyhow::Result<(usize, Vec<f32>)> {
            let perception = Perception::new(w, h, &FeatureParams::default())?;
            let view = perception.look_at(&bytes, None)?;
            Ok((perception.num_features(), perception.response_maps(&view)?))
        })
        .to_py()?;
    let (d, maps) = maps;
    let array = Array3::from_shape_vec((d, h as usize, w as usize), maps)
        .map_err(|e| error(e.to_string()))?;
    Ok(array.into_pyarray(py))
}

/// The (m, 151) float64 descriptors of an (H, W, 3) uint8 image at (m, 2) pixels `(u, v)`.
#[pyfunction]
pub fn describe<'py>(
    py: Python<'py>,
    rgb: PyReadonlyArray3<'py, u8>,
    pixels: PyReadonlyArray2<'py, i64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (bytes, w, h) = rgb_bytes(&rgb)?;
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
            let perception = Perception::new(w, h, &FeatureParams::default())?;
            let view = perception.look_at(&bytes, None)?;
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
/// `fit`, `add` or `load`.
#[pyclass(module = "afford._native", name = "NativeSmoothedBeta")]
pub struct NativeSmoothedBeta {
    prior: Prior,
    model: Option<Model>,
}

impl NativeSmoothedBeta {
    fn fitted(&self) -> PyResult<&Model> {
        self.model
            .as_ref()
            .ok_or_else(|| error("the model has no data yet: call fit, add or load first"))
    }

    /// A model wrapped for Python.
    pub fn wrap(model: Model) -> Self {
        Self {
            prior: model.prior(),
            model: Some(model),
        }
    }
}

#[pymethods]
impl NativeSmoothedBeta {
    #[new]
    #[pyo3(signature = (alpha=1.0, beta=1.0))]
    fn new(alpha: f64, beta: f64) -> PyResult<Self> {
        Ok(Self {
            prior: Prior::new(alpha, beta).to_py()?,
            model: None,
        })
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
        self.model = Some(fit.model);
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
            let empty = Model::new(Dataset::new(x.len()), vec![0.0; x.len()], self.prior, None);
            self.model = Some(empty.to_py()?);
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
        Ok(Self::wrap(model))
    }
}
