//! A grasp log of your own for Python (`afford.learn`): the study library's reading of it
//! ([`afford_experiments::grasp_log`]), so the descriptors are `afford learn`'s.

use std::path::PathBuf;

use afford_agent::FeatureParams;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::errors::{ToPy, error};

/// The descriptors and counts of a log's rows.
type Training<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

/// The (n, d) descriptors of the grasp log at `log` (its files relative to `images`) through
/// `channels`, and each row's successes and failures (1, 0 or 0, 1).
#[pyfunction]
#[pyo3(signature = (log, images, channels="saturation"))]
fn grasp_log<'py>(
    py: Python<'py>,
    log: PathBuf,
    images: PathBuf,
    channels: &str,
) -> PyResult<Training<'py>> {
    let features = FeatureParams::from_list(channels).to_py()?;
    let data = py
        .detach(|| afford_experiments::grasp_log::read(&log, &images, &features))
        .to_py()?;
    let (n, d) = (data.n(), data.d);
    let x = Array2::from_shape_vec((n, d), data.x).map_err(|e| error(e.to_string()))?;
    Ok((
        x.into_pyarray(py),
        numpy::ndarray::Array1::from(data.successes).into_pyarray(py),
        numpy::ndarray::Array1::from(data.failures).into_pyarray(py),
    ))
}

/// Adds the grasp log's function to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(grasp_log, m)?)
}
