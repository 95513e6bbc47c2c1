//! The `agent` section of `afford bench`: the cost of one decision (describe the candidates on
//! the model's active features, posterior at each, choose) on one core; with the hand's yaw,
//! the candidates are pixels × K orientations, each described in its hand's frame. The
//! logistic model is measured on saturation and depth (302 features, every one it reads
//! described at every candidate) with Thompson sampling, its exact path (one weight draw and
//! one logit per candidate, no per-candidate variance), and with UCB, which reads every
//! candidate's full Beta posterior.

use anyhow::Result;

use afford_agent::fixture::DecisionFixture;
use afford_agent::{FeatureParams, StrategySpec};

use super::{Figure, median_seconds};

/// Candidates per decision, trials in the model and active features of the target.
const CANDIDATES: usize = 200;
const POINTS: usize = 500;
const ACTIVE: usize = 12;
const REPS: usize = 50;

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
    Ok(figures)
}
