//! The one exception type of the native module, `afford.Error`, a `ValueError`: its message is
//! the one line the CLI prints after `afford: error: ` for the same bad input.

use std::fmt::Display;

use pyo3::PyErr;
use pyo3::exceptions::PyValueError;

pyo3::create_exception!(
    afford,
    Error,
    PyValueError,
    "Bad input to afford (a config, an array, an action, a file): the CLI's one-line message."
);

/// An [`Error`] with `message`.
pub fn error(message: impl Into<String>) -> PyErr {
    Error::new_err(message.into())
}

/// Turns a Rust error into an [`Error`] carrying its whole chain on one line, as the CLI
/// prints it (`{:#}`).
pub trait ToPy<T> {
    /// The value, or the error as an [`Error`].
    fn to_py(self) -> Result<T, PyErr>;
}

impl<T, E: Display> ToPy<T> for Result<T, E> {
    fn to_py(self) -> Result<T, PyErr> {
        self.map_err(|e| error(format!("{e:#}")))
    }
}
