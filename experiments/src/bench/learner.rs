//! The `learner` section of `afford bench`: the 5-start fit at n = 2000, d = 151 and 302, whether fits
//! at n = 550 find the three relevant features, and 20,000 posterior queries against 2000
//! points with 12 active features, on the synthetic data (x ~ N(0, I_d), three
//! relevant features, one trial per point).

use afford_learner::synthetic::{relevant_features, three_feature};
use afford_learner::{FitParams, Prior, SmoothedBeta};
use anyhow::Result;
use std::hint::black_box;

use super::{Figure, median_seconds};

/// Seed of the training data of both measurements.
const DATA_SEED: u64 = 1;

/// Measures the learner figures.
pub fn run() -> Result<Vec<Figure>> {
    let mut figures = fit_figures()?;
    figures.push(relevant_features_figure()?);
    figures.push(predict_figure()?);
    Ok(figures)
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
