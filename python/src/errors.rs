//! The exceptions of the native module, each message the one line the CLI prints after
//! `afford: error: ` for the same bad input: `afford.Error` (a `ValueError`, for bad arrays
//! and actions), and under it `afford.ConfigError` (a bad option or configuration),
//! `afford.FileError` (also an `OSError`: a file that cannot be read or written) and
//! `afford.ExploreError` (a run stopped by a failing Python strategy or model).
//! [`python_error`] is the one place that sorts a Rust error into them.

use pyo3::exceptions::PyOSError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

pyo3::create_exception!(
    afford,
    Error,
    pyo3::exceptions::PyValueError,
    "Bad input to afford (a config, an array, an action, a file): the CLI's one-line message."
);

pyo3::create_exception!(
    afford,
    ConfigError,
    Error,
    "A bad option or configuration value: the CLI's one-line message, naming the key."
);

pyo3::create_exception!(
    afford,
    ExploreError,
    Error,
    "A run stopped by a failing Python strategy or model; `trial` and `trials` (set by the \
     Python layer) say where."
);

/// `afford.FileError`, built at first use: a class with two bases (`Error` and `OSError`),
/// which `create_exception!` cannot make.
static FILE_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// The class `afford.FileError`.
pub fn file_error_type(py: Python<'_>) -> PyResult<&Bound<'_, PyType>> {
    FILE_ERROR
        .get_or_try_init(py, || {
            let bases = PyTuple::new(py, [py.get_type::<Error>(), py.get_type::<PyOSError>()])?;
            let namespace = PyDict::new(py);
            namespace.set_item("__module__", "afford")?;
            namespace.set_item(
                "__doc__",
                "A file that cannot be read or written: the CLI's one-line message, naming it.",
            )?;
            let class = py
                .get_type::<PyType>()
                .call1(("FileError", bases, namespace))?;
            Ok(class.cast_into::<PyType>()?.unbind())
        })
        .map(|class| class.bind(py))
}

/// Adds the exception classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("ExploreError", py.get_type::<ExploreError>())?;
    m.add("FileError", file_error_type(py)?)?;
    Ok(())
}

/// An [`Error`] with `message`.
pub fn error(message: impl Into<String>) -> PyErr {
    Error::new_err(message.into())
}

/// The Python exception of a Rust error, its whole chain on one line as the CLI prints it
/// (`{:#}`): a `FileError` when an I/O error is among its causes, else a `ConfigError`.
pub fn python_error(e: &anyhow::Error) -> PyErr {
    let message = format!("{e:#}");
    let is_file = e.chain().any(|cause| cause.is::<std::io::Error>());
    if !is_file {
        return ConfigError::new_err(message);
    }
    Python::attach(|py| match file_error_type(py) {
        Ok(class) => PyErr::from_type(class.clone(), message),
        Err(failed) => failed,
    })
}

/// Turns a Rust error into its Python exception ([`python_error`]).
pub trait ToPy<T> {
    /// The value, or the error as a Python exception.
    fn to_py(self) -> Result<T, PyErr>;
}

impl<T, E: Into<anyhow::Error>> ToPy<T> for Result<T, E> {
    fn to_py(self) -> Result<T, PyErr> {
        self.map_err(|e| python_error(&e.into()))
    }
}
