//! A model of grasp success written in Python, in the explorer's loop in place of the smoothed
//! Beta (`afford_agent::ForeignModel`): any object with `posterior(X) -> (alpha, beta)`,
//! `add(x, s, u)` and optionally `refit()`.
//!
//! `X` is the (m, d) float64 array of the candidates' raw descriptors, `alpha` and `beta` two
//! (m,) arrays of positive shapes (a `Posteriors`, a tuple or anything whose first two items
//! are they); `x` is one (d,) descriptor with `s, u` one success or one failure as floats.
//! Each call takes the GIL; an exception, or a result of the wrong shape, is kept for the
//! explorer to raise, as a strategy's is.

use afford_agent::Result as AgentResult;
use afford_agent::{AgentError, ForeignModel};
use afford_learner::Posterior;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::explore::Failure;

/// A model written in Python; see the module documentation.
pub struct PythonModel {
    object: Py<PyAny>,
    failure: Failure,
}

impl std::fmt::Debug for PythonModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("PythonModel")
    }
}

impl PythonModel {
    /// The model `object`; a failed call's exception goes to `failure`.
    pub fn new(object: Py<PyAny>, failure: Failure) -> Self {
        Self { object, failure }
    }

    /// Runs `call` with the GIL, keeping its exception for the explorer.
    fn attached<T>(
        &self,
        what: &'static str,
        call: impl FnOnce(Python<'_>) -> PyResult<T>,
    ) -> AgentResult<T> {
        Python::attach(call).map_err(|e| {
            let problem = format!("the Python model's {what} failed: {e}");
            if let Ok(mut slot) = self.failure.lock() {
                *slot = Some(e);
            }
            AgentError::BadParameter {
                name: "model",
                problem,
            }
        })
    }
}

/// One of the two arrays a model's `posterior` returns, as m float64 values.
fn shapes(value: &Bound<'_, PyAny>, name: &str, m: usize) -> PyResult<Vec<f64>> {
    let numpy = value.py().import("numpy")?;
    let array = numpy
        .getattr("asarray")?
        .call1((value, numpy.getattr("float64")?))?;
    let array: PyReadonlyArray1<f64> = array.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "posterior: {name} must be a 1-D array of {m} numbers, got shape {}",
            array
                .getattr("shape")
                .map_or("?".to_string(), |s| s.to_string())
        ))
    })?;
    let values = array.as_array().to_vec();
    if values.len() != m {
        return Err(PyValueError::new_err(format!(
            "posterior: {name} has {} values for {m} candidates",
            values.len()
        )));
    }
    if let Some(bad) = values.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
        return Err(PyValueError::new_err(format!(
            "posterior: {name} holds {bad}; Beta shapes must be finite and positive"
        )));
    }
    Ok(values)
}

impl ForeignModel for PythonModel {
    fn posteriors(&self, xs: &[f64], d: usize) -> AgentResult<Vec<Posterior>> {
        let m = xs.len() / d.max(1);
        self.attached("posterior", |py| {
            let x = Array2::from_shape_vec((m, d), xs.to_vec())
                .map_err(|e| PyValueError::new_err(e.to_string()))?
                .into_pyarray(py);
            let returned = self.object.bind(py).call_method1("posterior", (x,))?;
            let alpha = shapes(&returned.get_item(0)?, "alpha", m)?;
            let beta = shapes(&returned.get_item(1)?, "beta", m)?;
            Ok(alpha
                .into_iter()
                .zip(beta)
                .map(|(a, b)| Posterior::new(a, b))
                .collect())
        })
    }

    fn add(&mut self, x: &[f64], success: bool) -> AgentResult<()> {
        let (s, u) = if success { (1.0, 0.0) } else { (0.0, 1.0) };
        self.attached("add", |py| {
            let x = x.to_vec().into_pyarray(py);
            self.object.bind(py).call_method1("add", (x, s, u))?;
            Ok(())
        })
    }

    fn refit(&mut self) -> AgentResult<()> {
        self.attached("refit", |py| {
            let object = self.object.bind(py);
            if object.hasattr("refit")? {
                object.call_method0("refit")?;
            }
            Ok(())
        })
    }
}
