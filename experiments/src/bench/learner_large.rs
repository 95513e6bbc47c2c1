//! The `learner-large` section of `afford bench`, run only when asked (`--only learner-large`:
//! the longest section, 16 s on 2 cores of an AVX-512 Zen 5): the 5-start fit at n = 50,000,
//! d = 151 on the synthetic data (the fit on a held-out sample that
//! [`afford_learner::LooSample::Auto`] picks there), and 10⁵ posterior queries against 20,000
//! points, pruned, on realistic data.
//!
//! The realistic data: the weights and standardizer of a seeded Thompson explorer's own LOO
//! fits (after [`EXPLORE_TRIALS`] trials in the default world), and descriptors at the
//! explorer's candidate pixels of seeded scenes of that world, on the model's active features:
//! 20,000 as training points, with outcomes drawn from the explorer model's posterior mean
//! there, and 10⁵ from other scenes as the queries. An explorer of 20,000 trials would take
//! far longer to run for the same geometry of points.

use afford_agent::acquisition::StrategySpec;
use afford_agent::{CandidateParams, Explorer, ExplorerConfig, World};
use afford_learner::synthetic::three_feature;
use afford_learner::{Dataset, FitParams, SmoothedBeta};
use anyhow::Result;
use rand::rngs::ChaCha12Rng;
use rand::{RngExt, SeedableRng};
use std::hint::black_box;
use std::time::Instant;

use super::{Figure, median_seconds};

/// Seed of the synthetic training data of the fit.
const DATA_SEED: u64 = 1;
/// Trials of the explorer whose fitted weights the queries use.
const EXPLORE_TRIALS: usize = 1000;
/// Seed of that explorer run.
const EXPLORE_SEED: u64 = 3;
/// Training points and queries of the predict figure.
const POINTS: usize = 20_000;
const QUERIES: usize = 100_000;
/// The scene seeds of the descriptors start here.
const SCENES_FROM: u64 = 1 << 40;

/// Measures the large learner figures.
pub fn run() -> Result<Vec<Figure>> {
    let mut figures = predict_figures()?;
    figures.extend(fit_figures()?);
    Ok(figures)
}

/// One 5-start fit at n = 50,000 (one run: it is long) with its loss, active features and
/// held-out sample.
fn fit_figures() -> Result<Vec<Figure>> {
    let data = three_feature(50_000, 151, DATA_SEED);
    let start = Instant::now();
    let fit = FitParams::default().fit(&data)?;
    let seconds = start.elapsed().as_secs_f64();
    let name = |what: &str| format!("learner.fit_{what}_n50000_d151");
    let held_out = fit.loo_sample.map_or(data.n(), |s| s.points);
    Ok(vec![
        Figure::new(&name("s"), seconds, "s", Some("<= 60")),
        Figure::new(&name("loss"), fit.loss, "loss (estimate)", None),
        Figure::new(&name("active"), fit.active.len() as f64, "features", None),
        Figure::new(&name("held_out"), held_out as f64, "points", None),
    ])
}

/// 10⁵ queries against 20,000 points on an explorer's weights and descriptors (median of 3),
/// and the fraction of (query, point) pairs the pruning skips.
fn predict_figures() -> Result<Vec<Figure>> {
    let mut config = ExplorerConfig::new(StrategySpec::Thompson);
    config.trials = EXPLORE_TRIALS;
    config.seed = EXPLORE_SEED;
    let mut explorer = Explorer::builder(config.validate()?).build()?;
    while !explorer.is_done() {
        explorer.step()?;
    }
    explorer.finish()?;
    let afford_learner::Model::SmoothedBeta(fitted) = explorer.model().clone() else {
        anyhow::bail!("the explorer's default model is the smoothed Beta");
    };
    let active = fitted.active_features();
    let a = active.len();
    let world = explorer.world_mut();
    // Scenes the run did not draw its trials from.
    let mut scene = SCENES_FROM;
    let mut describe = |count: usize| -> Result<Vec<f64>> {
        let mut rows = Vec::with_capacity(count * a);
        while rows.len() < count * a {
            world.reset(scene)?;
            scene += 1;
            let pixels = world.candidates(&CandidateParams::default())?;
            rows.extend(world.describe(&pixels, &active)?);
        }
        rows.truncate(count * a);
        Ok(rows)
    };
    let train = describe(POINTS)?;
    let queries = describe(QUERIES)?;
    let mut rng = ChaCha12Rng::seed_from_u64(EXPLORE_SEED);
    let d = fitted.d();
    let mut data = Dataset::new(d);
    let mut x = vec![0.0; d];
    for (row, p) in train.chunks_exact(a).zip(fitted.posteriors_active(&train)) {
        for (&j, &v) in active.iter().zip(row) {
            x[j] = v;
        }
        let success = rng.random::<f64>() < p.mean();
        data.push(
            &x,
            f64::from(u8::from(success)),
            f64::from(u8::from(!success)),
        )?;
    }
    let model = SmoothedBeta::new(
        data,
        fitted.weights().to_vec(),
        fitted.prior(),
        fitted.standardizer().cloned(),
    )?;
    let seconds = median_seconds(3, || {
        black_box(model.posteriors_active(&queries));
    });
    Ok(vec![
        Figure::new(
            "learner.predict_ms_1e5x20000",
            seconds * 1e3,
            "ms",
            Some("<= 800"),
        ),
        Figure::new(
            "learner.predict_pruned_1e5x20000",
            model.pruned_fraction(&queries),
            "of pairs",
            None,
        ),
        Figure::new(
            "learner.predict_active_1e5x20000",
            a as f64,
            "features",
            None,
        ),
    ])
}
