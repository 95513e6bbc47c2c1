//! The `agent` section of `afford bench`: the cost of one decision (describe the candidates on
//! the model's active features, posterior at each, choose) on one core; with the hand's yaw,
//! the candidates are pixels × K orientations, each described in its hand's frame. The
//! logistic model is measured on saturation and depth (302 features, every one it reads
//! described at every candidate) with Thompson sampling, its exact path (one weight draw and
//! one logit per candidate, no per-candidate variance), and with UCB, which reads every
//! candidate's full Beta posterior.
//!
//! `agent.explore_trials_per_s_b1` and `_b8` are whole explorer loops on the physics world
//! (reset and render, descriptors, posteriors, Thompson's choice, grasp, update; no refit), one
//! grasp at a time and in rounds of 8 on every core of the pool.

use anyhow::Result;

use afford_agent::acquisition::StrategySpec;
use afford_agent::fixture::DecisionFixture;
use afford_agent::{Explorer, ExplorerConfig, FeatureParams};

use super::{Figure, median_seconds};

/// Candidates per decision, trials in the model and active features of the target.
const CANDIDATES: usize = 200;
const POINTS: usize = 500;
const ACTIVE: usize = 12;
const REPS: usize = 50;
/// Grasps of one measured explorer loop (8 rounds of 8), and its repetitions.
const EXPLORE_TRIALS: usize = 64;
const EXPLORE_REPS: usize = 3;

/// One measured decision setting.
struct Case {
    key: &'static str,
    /// Active features; `None` for all 151 (before the first fit).
    active: Option<usize>,
    strategy: StrategySpec,
    noise_aware: bool,
    /// Hand orientations per candidate pixel.
    yaws: u32,
    target: Option<&'static str>,
    /// A logistic model fitted to the trials on saturation and depth instead of the smoothed
    /// Beta on saturation ([`DecisionFixture::logistic`]); `active` is then unused.
    logistic: bool,
}

/// Measures the agent figures.
pub fn run() -> Result<Vec<Figure>> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let case = |key, active, strategy, noise_aware, yaws, target| Case {
        key,
        active,
        strategy,
        noise_aware,
        yaws,
        target,
        logistic: false,
    };
    let logistic = |key, strategy, target| Case {
        logistic: true,
        ..case(key, None, strategy, false, 8, target)
    };
    let cases = [
        case(
            "agent.decision_ms",
            Some(ACTIVE),
            StrategySpec::Thompson,
            false,
            1,
            Some("<= 2"),
        ),
        case(
            "agent.decision_ms_unfitted",
            None,
            StrategySpec::Thompson,
            false,
            1,
            None,
        ),
        case(
            "agent.decision_ms_bayes_ucb",
            Some(ACTIVE),
            StrategySpec::BayesUcb,
            false,
            1,
            None,
        ),
        case(
            "agent.decision_ms_noise_aware",
            Some(ACTIVE),
            StrategySpec::Thompson,
            true,
            1,
            None,
        ),
        case(
            "agent.decision_ms_k8",
            Some(ACTIVE),
            StrategySpec::Thompson,
            false,
            8,
            Some("<= 10"),
        ),
        logistic(
            "agent.decision_ms_k8_bayes_logistic",
            StrategySpec::Thompson,
            Some("<= 10"),
        ),
        logistic(
            "agent.decision_ms_k8_bayes_logistic_ucb",
            StrategySpec::Ucb {
                kappa: afford_agent::acquisition::DEFAULT_KAPPA,
            },
            None,
        ),
    ];
    let depth = FeatureParams::from_list("saturation,depth")?;
    let mut figures = Vec::new();
    for c in cases {
        let mut fixture = if c.logistic {
            DecisionFixture::logistic(POINTS, CANDIDATES, c.yaws, c.strategy, 1, &depth)?
        } else {
            DecisionFixture::new(POINTS, c.active, CANDIDATES, c.yaws, c.strategy, 1)?
        };
        fixture.noise_aware = c.noise_aware;
        let mut trial = 0;
        let mut failure = None;
        let seconds = median_seconds(REPS, || {
            trial += 1;
            if let Err(e) = pool.install(|| fixture.decide(trial)) {
                failure = Some(e);
            }
        });
        if let Some(e) = failure {
            return Err(e.into());
        }
        figures.push(Figure::new(c.key, seconds * 1e3, "ms", c.target));
    }
    for (batch, target) in [(1, None), (8, Some(">= 1.8 x b1 on 2 cores"))] {
        let per_s = explore_trials_per_s(batch)?;
        let key = format!("agent.explore_trials_per_s_b{batch}");
        figures.push(Figure::new(&key, per_s, "trials/s", target));
    }
    Ok(figures)
}

/// Grasps per second of Thompson sampling on the physics world in rounds of `batch` (median
/// of [`EXPLORE_REPS`] loops of [`EXPLORE_TRIALS`]); the refits are scheduled past the loop.
fn explore_trials_per_s(batch: usize) -> Result<f64> {
    let mut config = ExplorerConfig::new(StrategySpec::Thompson);
    config.trials = EXPLORE_TRIALS;
    config.batch = batch;
    config.refit.first = EXPLORE_TRIALS + 1;
    let config = config.validate()?;
    let mut failure = None;
    let seconds = super::median_seconds_with(
        EXPLORE_REPS,
        || Explorer::builder(config.clone()).build(),
        |explorer| {
            let run = || -> Result<()> {
                let mut explorer = explorer?;
                while !explorer.is_done() {
                    explorer.step()?;
                }
                Ok(())
            };
            if let Err(e) = run() {
                failure = Some(e);
            }
        },
    );
    match failure {
        Some(e) => Err(e),
        None => Ok(EXPLORE_TRIALS as f64 / seconds),
    }
}
