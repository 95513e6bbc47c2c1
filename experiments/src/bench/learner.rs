//! The `learner` section of `afford bench`: the 5-start fit at n = 2000, d = 151 and 302, whether fits
//! at n = 550 find the three relevant features, and 20,000 posterior queries against 2000
//! points with 12 active features, on the synthetic data (x ~ N(0, I_d), three
//! relevant features, one trial per point); and the Bayesian logistic model's per-trial update
//! at n = 200 and its evidence fit at n = 2000, both at d = 302, on the same data.

use afford_learner::synthetic::{relevant_features, three_feature};
use afford_learner::{BayesLogisticParams, FitParams, Prior, SmoothedBeta};
use anyhow::Result;
use std::hint::black_box;

use super::{Figure, median_seconds, median_seconds_with};

/// Seed of the training data of both measurements.
const DATA_SEED: u64 = 1;

/// Measures the learner figures.
pub fn run() -> Result<Vec<Figure>> {
    let mut figures = fit_figures()?;
    figures.push(relevant_features_figure()?);
    figures.push(predict_figure()?);
    figures.push(logistic_update_figure()?);
    figures.extend(logistic_fit_figures()?);
    Ok(figures)
}

/// Descriptor width of the logistic figures: saturation and depth, 151 each.
const LOGISTIC_D: usize = 302;

/// One trial's [`afford_learner::BayesLogistic::add`] (the rank-one update of the factor and
/// two Newton steps) on a model fitted by the evidence to n = 200 points: the median of 50,
/// each adding the next of 51 new points to a fresh copy of the fitted model (the copy is not
/// timed).
fn logistic_update_figure() -> Result<Figure> {
    const REPS: usize = 50;
    let model = BayesLogisticParams::default().fit(&three_feature(200, LOGISTIC_D, DATA_SEED))?;
    let new = three_feature(REPS + 1, LOGISTIC_D, DATA_SEED + 2);
    let mut next = 0;
    let mut failure = None;
    let seconds = median_seconds_with(
        REPS,
        || {
            let i = next % new.n();
            next += 1;
            (model.clone(), i)
        },
        |(mut m, i)| {
            if let Err(e) = m.add(new.row(i), new.successes[i], new.failures[i]) {
                failure = Some(e);
            }
            m
        },
    );
    if let Some(e) = failure {
        return Err(e.into());
    }
    Ok(Figure::new(
        "learner.bayes_logistic_update_ms_d302",
        seconds * 1e3,
        "ms",
        Some("<= 2"),
    ))
}

/// A full logistic fit at n = 2000, d = 302 with λ by the evidence (standardisation, the
/// evidence's fixed point with its Newton modes, the factor): the median of 3 after a
/// warm-up, with its Newton steps and the λ it chose, so a faster fit is seen to be the same
/// fit.
fn logistic_fit_figures() -> Result<Vec<Figure>> {
    let data = three_feature(2000, LOGISTIC_D, DATA_SEED);
    let params = BayesLogisticParams::default();
    let model = params.fit(&data)?;
    let seconds = median_seconds(3, || {
        black_box(params.fit(&data).ok());
    });
    let name = |what: &str| format!("learner.bayes_logistic_fit_{what}_n2000_d{LOGISTIC_D}");
    let iterations = model.fit_report().map_or(0, |r| r.iterations);
    Ok(vec![
        Figure::new(&name("s"), seconds, "s", Some("<= 1")),
        Figure::new(&name("iterations"), iterations as f64, "iterations", None),
        Figure::new(
            &name("precision"),
            model.prior_precision(),
            "prior precision",
            None,
        ),
    ])
}

/// Of 6 data seeds at n = 550, d = 151, how many fits keep all three relevant features active
/// (the issue: the two strong ones always, all three in most seeds; a SciPy L-BFGS-B fit of the
/// same loss keeps all three in 5 of 6).
fn relevant_features_figure() -> Result<Figure> {
    let d = 151;
    let relevant = relevant_features(d);
    let mut found = 0;
    for seed in 0..6 {
        let fit = FitParams::default().fit(&three_feature(550, d, seed))?;
        found += usize::from(relevant.iter().all(|j| fit.active.contains(j)));
    }
    Ok(Figure::new(
        "learner.fit_all_three_found_n550_d151",
        found as f64,
        "of 6 seeds",
        Some(">= 4"),
    ))
}

/// The fit time at n = 2000 (median of 3 after a warm-up) with the fit's loss, iterations and
/// number of active features, so that a faster fit is seen to be the same fit: at d = 151 (one
/// descriptor channel) and d = 302 (saturation and depth).
fn fit_figures() -> Result<Vec<Figure>> {
    let mut figures = fit_figures_at(151, "<= 2")?;
    figures.extend(fit_figures_at(302, "<= 4")?);
    Ok(figures)
}

/// The fit figures at n = 2000 and `d` features, the time against `target`.
fn fit_figures_at(d: usize, target: &'static str) -> Result<Vec<Figure>> {
    let data = three_feature(2000, d, DATA_SEED);
    let params = FitParams::default();
    let fit = params.fit(&data)?;
    let seconds = median_seconds(3, || {
        black_box(params.fit(&data).ok());
    });
    let name = |what: &str| format!("learner.fit_{what}_n2000_d{d}");
    Ok(vec![
        Figure::new(&name("s"), seconds, "s", Some(target)),
        Figure::new(&name("loss"), fit.loss, "loss", None),
        Figure::new(
            &name("iterations"),
            fit.iterations as f64,
            "iterations",
            None,
        ),
        Figure::new(&name("active"), fit.active.len() as f64, "features", None),
    ])
}

/// 20,000 queries of d = 151 raw features against n = 2000 points, 12 features active.
fn predict_figure() -> Result<Figure> {
    let d = 151;
    let data = three_feature(2000, d, DATA_SEED);
    let weights: Vec<f64> = (0..d)
        .map(|j| if j % 13 == 0 { 0.5 } else { 0.0 })
        .collect();
    let model = SmoothedBeta::new(data, weights, Prior::default(), None)?;
    let queries = three_feature(20_000, d, DATA_SEED + 1).x;
    let seconds = median_seconds(7, || {
        black_box(model.posteriors(&queries));
    });
    Ok(Figure::new(
        "learner.predict_ms_20000x2000",
        seconds * 1e3,
        "ms",
        Some("<= 40"),
    ))
}
