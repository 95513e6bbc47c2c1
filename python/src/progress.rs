//! Progress lines for Python (`progress=` of `afford.compare` and `afford.explore`): the
//! CLI's plain lines (`afford_experiments::progress`), handed to a Python callable.

use std::time::Duration;

use afford_experiments::progress;
use pyo3::prelude::*;

/// The sink of `callable`, if given: it calls `callable(line)` with the GIL taken (from
/// whichever thread reports); an exception the callable raises is reported as unraisable and
/// the work goes on.
pub fn python_lines(callable: Option<Py<PyAny>>) -> Option<impl Fn(&str) + Sync> {
    callable.map(|callable| {
        move |line: &str| {
            Python::attach(|py| {
                if let Err(e) = callable.call1(py, (line,)) {
                    e.write_unraisable(py, None);
                }
            })
        }
    })
}

/// The line `afford_experiments::progress` prints: `afford: <what>: <done>/<total> <unit>
/// done, <s> s elapsed, ETA <s> s`.
#[pyfunction]
pub fn progress_line(what: &str, unit: &str, done: u64, total: u64, elapsed: f64) -> String {
    progress::line(
        what,
        unit,
        done,
        total,
        Duration::from_secs_f64(elapsed.max(0.0)),
    )
}

/// Adds the progress constants and functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("PROGRESS_EVERY", progress::EVERY.as_secs_f64())?;
    m.add_function(wrap_pyfunction!(progress_line, m)?)?;
    Ok(())
}
