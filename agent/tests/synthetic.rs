//! The exploration loop on the synthetic Bernoulli world: strategies that use the posterior beat
//! random, noise-aware choice, determinism, exact resume, invalid trials.

use afford_agent::acquisition::Greedy;
use afford_agent::acquisition::StrategySpec;
use afford_agent::decide;
use afford_agent::{
    Explorer, ExplorerConfig, Reason, SyntheticParams, SyntheticWorld, TrialRecord,
    ValidExplorerConfig, World,
};
use afford_learner::{Dataset, Prior, SmoothedBeta};
use rand::SeedableRng;
use rand::rngs::ChaCha12Rng;

fn config(strategy: StrategySpec, trials: usize, seed: u64) -> ValidExplorerConfig {
    let mut config = ExplorerConfig::new(strategy);
    config.trials = trials;
    config.seed = seed;
    config.validate().unwrap()
}

fn world(params: SyntheticParams) -> SyntheticWorld {
    SyntheticWorld::new(params).unwrap()
}

fn run(config: ValidExplorerConfig, params: SyntheticParams) -> Explorer<SyntheticWorld> {
    let mut explorer = Explorer::builder(config)
        .world(world(params))
        .build()
        .unwrap();
    while !explorer.is_done() {
        explorer.step().unwrap();
    }
    explorer
}

fn successes(strategy: StrategySpec, seeds: std::ops::Range<u64>) -> usize {
    seeds
        .map(|seed| {
            let e = run(config(strategy, 200, seed), SyntheticParams::default());
            e.trials().iter().filter(|r| r.success).count()
        })
        .sum()
}

#[test]
fn greedy_and_thompson_collect_more_successes_than_random() {
    let random = successes(StrategySpec::Random, 0..3);
    let greedy = successes(StrategySpec::Greedy, 0..3);
    let thompson = successes(StrategySpec::Thompson, 0..3);
    // Random grasps land on the disc uniformly, where the mean success is about 0.22.
    assert!(random < 200, "random {random}");
    assert!(
        greedy as f64 > 1.5 * random as f64,
        "greedy {greedy} vs random {random}"
    );
    assert!(
        thompson as f64 > 1.3 * random as f64,
        "thompson {thompson} vs random {random}"
    );
}

#[test]
fn same_seed_same_records_and_another_seed_other_records() {
    let params = SyntheticParams {
        noise: 0.005,
        ..Default::default()
    };
    let lines = |seed| -> Vec<String> {
        run(config(StrategySpec::Thompson, 40, seed), params)
            .trials()
            .iter()
            .map(|r| serde_json::to_string(r).unwrap())
            .collect()
    };
    assert_eq!(lines(4), lines(4));
    assert_ne!(lines(4), lines(5));
}

#[test]
fn scenes_are_common_to_every_strategy_of_a_seed() {
    let a = run(
        config(StrategySpec::Greedy, 10, 8),
        SyntheticParams::default(),
    );
    let b = run(
        config(StrategySpec::MaxVariance, 10, 8),
        SyntheticParams::default(),
    );
    let seeds = |e: &Explorer<SyntheticWorld>| -> Vec<u64> {
        e.trials().iter().map(|r| r.scene_seed).collect()
    };
    assert_eq!(seeds(&a), seeds(&b));
}

#[test]
fn resume_from_a_log_prefix_continues_exactly() {
    let params = SyntheticParams {
        noise: 0.004,
        invalid_rate: 0.1,
        ..Default::default()
    };
    let strategy = StrategySpec::EpsilonGreedy { epsilon: 0.2 };
    let whole = run(config(strategy, 70, 2), params);
    let logged: Vec<TrialRecord> = whole.trials()[..37].to_vec();
    let mut resumed = Explorer::builder(config(strategy, 70, 2))
        .world(world(params))
        .resume_from(logged)
        .build()
        .unwrap();
    assert_eq!(resumed.trials().len(), 37);
    while !resumed.is_done() {
        resumed.step().unwrap();
    }
    assert_eq!(resumed.trials(), whole.trials());
    assert_eq!(resumed.fits(), whole.fits());
    assert_eq!(
        resumed.model().as_smoothed_beta().unwrap().weights(),
        whole.model().as_smoothed_beta().unwrap().weights()
    );
}

#[test]
fn replay_refuses_a_log_of_another_run() {
    let whole = run(
        config(StrategySpec::Greedy, 3, 1),
        SyntheticParams::default(),
    );
    let records = whole.trials().to_vec();
    let other_seed = Explorer::builder(config(StrategySpec::Greedy, 3, 2))
        .world(world(SyntheticParams::default()))
        .resume_from(records.clone())
        .build();
    assert!(other_seed.is_err());
    let skipped = Explorer::builder(config(StrategySpec::Greedy, 3, 1))
        .world(world(SyntheticParams::default()))
        .resume_from(records[1..].to_vec())
        .build();
    assert!(skipped.is_err());
}

#[test]
fn invalid_trials_are_logged_and_not_fed_to_the_model() {
    let params = SyntheticParams {
        invalid_rate: 0.3,
        ..Default::default()
    };
    let e = run(config(StrategySpec::Random, 60, 3), params);
    let invalid: Vec<&TrialRecord> = e
        .trials()
        .iter()
        .filter(|r| r.reason == Reason::Invalid)
        .collect();
    assert!(!invalid.is_empty());
    assert!(invalid.iter().all(|r| !r.success && r.descriptor.is_none()));
    assert_eq!(e.model().n(), 60 - invalid.len());
    assert_eq!(e.fits()[0].points, 25);
}

/// The chosen pixels of `strategy` on scenes 100.. with and without noise-aware scoring, by a
/// model trained for 60 greedy trials, in a world without control noise.
fn choices_without_noise(strategy: StrategySpec) -> (Vec<[u32; 2]>, Vec<[u32; 2]>) {
    let mut e = run(
        config(StrategySpec::Greedy, 60, 6),
        SyntheticParams::default(),
    );
    let chooser = strategy.build().unwrap();
    let (mut plain, mut aware) = (Vec::new(), Vec::new());
    for scene in 100..120 {
        e.world_mut().reset(scene).unwrap();
        let candidates = e.world().candidate_actions(&e.config().candidates).unwrap();
        let grid = Some(e.config().candidates.stride);
        for (noise_aware, out) in [(None, &mut plain), (grid, &mut aware)] {
            let mut rng = ChaCha12Rng::seed_from_u64(scene);
            let d = decide(
                e.world(),
                e.model(),
                chooser.as_ref(),
                noise_aware,
                &candidates,
                60,
                &mut rng,
            )
            .unwrap();
            out.push(d.pixel);
        }
    }
    (plain, aware)
}

#[test]
fn noise_aware_choice_is_the_plain_choice_without_noise() {
    for strategy in [
        StrategySpec::Greedy,
        StrategySpec::Thompson,
        StrategySpec::BayesUcb,
    ] {
        let (plain, aware) = choices_without_noise(strategy);
        assert_eq!(plain, aware, "{}", strategy.name());
    }
}

/// A hand-built model on the horizontal offset `dx` (feature 1, in disc radii) alone: a broad
/// hill of p ≈ 0.7 over dx in [−0.6, 0.2] and a narrow peak of p ≈ 0.95 at dx = 0.6.
fn hill_and_peak() -> SmoothedBeta {
    let d = afford_agent::SYNTHETIC_FEATURES;
    let mut data = Dataset::new(d);
    let row = |dx: f64| {
        let mut x = vec![0.0; d];
        x[1] = dx;
        x
    };
    for k in 0..=16 {
        data.push(&row(-0.6 + 0.05 * f64::from(k)), 7.0, 3.0)
            .unwrap();
    }
    data.push(&row(0.6), 40.0, 0.0).unwrap();
    let mut weights = vec![0.0; d];
    weights[1] = 200.0;
    SmoothedBeta::new(data, weights, Prior::default(), None).unwrap()
}

#[test]
fn noise_aware_choice_leaves_a_peak_narrower_than_the_noise() {
    let model = hill_and_peak();
    let candidates_params = afford_agent::CandidateParams {
        stride: 1,
        ..Default::default()
    };
    for (noise, expect_peak) in [(0.0, true), (0.02, false)] {
        let mut world = world(SyntheticParams {
            width: 80,
            height: 60,
            noise,
            ..Default::default()
        });
        for scene in 0..5 {
            world.reset(scene).unwrap();
            let candidates = world.candidate_actions(&candidates_params).unwrap();
            let mut rng = ChaCha12Rng::seed_from_u64(scene);
            let model = afford_learner::Model::from(model.clone());
            let d = decide(&world, &model, &Greedy, Some(1), &candidates, 0, &mut rng).unwrap();
            let dx = world.describe(&[d.pixel], &[1]).unwrap()[0];
            if expect_peak {
                assert!(
                    (dx - 0.6).abs() < 0.1,
                    "noise {noise}, scene {scene}: dx {dx}"
                );
            } else {
                // Off the peak, towards the hill: the best point once the noise is counted.
                assert!(dx < 0.5, "noise {noise}, scene {scene}: dx {dx}");
            }
        }
    }
}
