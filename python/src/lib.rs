//! `afford._native`: the native half of the Python package `afford` (python/afford/), on the
//! workspace's own crates, so Python drives the same world, bank, model and explorer as the
//! CLI (no re-implementation in Python).
//!
//! The gym contract, the spaces and the keyword arguments live in the pure-Python layer; this
//! module exposes the calls it needs: [`env`] (the world), [`learner`] (the filter bank and
//! the smoothed Beta model), [`explore`] (the explorer, with strategies or models written in
//! Python), [`compare`] (studies with Python entries) and [`sweep`] (a comparison as tasks
//! that carry their inputs, for Ray), and [`cli`] (the `afford` command line itself). Errors are `afford.Error`
//! and its subclasses ([`errors`]) with the CLI's one-line message.

mod bench;
mod cli;
mod compare;
mod env;
mod errors;
mod explore;
mod grasp_log;
mod learner;
mod model;
mod progress;
mod session;
mod sweep;
mod vector;

use pyo3::prelude::*;

/// The module `afford._native`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add("DEPTH_FAR", env::DEPTH_FAR)?;
    m.add("NUM_FEATURES", afford_learner::features::NUM_FEATURES)?;
    m.add_class::<env::NativeEnv>()?;
    m.add_class::<learner::NativeSmoothedBeta>()?;
    m.add_class::<learner::NativeBayesLogistic>()?;
    m.add_class::<vector::NativeVecEnv>()?;
    m.add_function(wrap_pyfunction!(learner::feature_names, m)?)?;
    m.add_function(wrap_pyfunction!(learner::bank, m)?)?;
    m.add_function(wrap_pyfunction!(learner::describe, m)?)?;
    m.add_function(wrap_pyfunction!(compare::compare, m)?)?;
    m.add_class::<compare::NativeCompareOptions>()?;
    m.add_function(wrap_pyfunction!(bench::decision_seconds, m)?)?;
    explore::register(m)?;
    sweep::register(m)?;
    progress::register(m)?;
    cli::register(m)?;
    session::register(m)?;
    grasp_log::register(m)?;
    Ok(())
}
