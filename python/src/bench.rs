//! The cost of a decision by a Python strategy beside a built-in one's, for
//! `python -m afford.bench`: the same synthetic posteriors and candidates, each strategy
//! called through the explorer's own interface (`Acquisition::choose_at`, from a thread that
//! released the GIL, as the explorer calls it), with each decision's generator made as in a run.
//! Timing the decision alone, without the physics around it, is what makes a difference of a
//! fraction of a millisecond measurable.

use std::time::Instant;

use afford_agent::acquisition::{Acquisition, StrategySpec};
use afford_agent::seeds::{self, Stream};
use afford_env::Action;
use afford_learner::Posterior;
use pyo3::prelude::*;

use crate::errors::ToPy;
use crate::explore::{Failure, PythonStrategy, raised};

/// Seconds per decision of `strategy` (a Python callable) and of the built-in `greedy`, each
/// over `decisions` decisions among `candidates` candidates, interleaved in blocks of ten so
/// that both see the same machine load.
#[pyfunction]
#[pyo3(signature = (strategy, candidates=1000, decisions=1000))]
pub fn decision_seconds(
    py: Python<'_>,
    strategy: Py<PyAny>,
    candidates: usize,
    decisions: usize,
) -> PyResult<(f64, f64)> {
    let failure = Failure::default();
    let python = PythonStrategy::new(strategy, 0, failure.clone());
    let greedy = StrategySpec::Greedy.build().to_py()?;
    let posteriors: Vec<Posterior> = (0..candidates)
        .map(|i| Posterior::new(1.0 + (i % 7) as f64, 1.0 + (i % 5) as f64))
        .collect();
    let pixels: Vec<Action> = (0..candidates as u32)
        .map(|i| Action::at([i % 160, i / 160]))
        .collect();
    let timed = |strategy: &dyn Acquisition, trial: usize| -> anyhow::Result<f64> {
        let start = Instant::now();
        for t in trial..trial + 10 {
            let mut rng = seeds::rng(0, t, Stream::Choice);
            strategy.choose_at(&posteriors, &pixels, t, &mut rng)?;
        }
        Ok(start.elapsed().as_secs_f64())
    };
    let (python_s, greedy_s) = py
        .detach(|| -> anyhow::Result<(f64, f64)> {
            let (mut python_s, mut greedy_s) = (0.0, 0.0);
            for block in (0..decisions.div_ceil(10)).map(|b| b * 10) {
                python_s += timed(&python, block)?;
                greedy_s += timed(greedy.as_ref(), block)?;
            }
            Ok((python_s, greedy_s))
        })
        .map_err(|e| raised(&failure, e))?;
    let n = (decisions.div_ceil(10) * 10) as f64;
    Ok((python_s / n, greedy_s / n))
}
