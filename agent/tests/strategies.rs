//! Every strategy on hand-built posteriors picks what it must.

use afford_agent::acquisition::{
    Acquisition, BayesUcb, EpsilonGreedy, Greedy, MaxVariance, Random, Thompson, Ucb,
};
use afford_learner::Posterior;
use rand::SeedableRng;
use rand::rngs::ChaCha12Rng;

fn beta(alpha: f64, beta: f64) -> Posterior {
    Posterior::new(alpha, beta)
}

/// Posteriors whose largest mean (index 2) and largest variance (index 0) differ.
fn mixed() -> Vec<Posterior> {
    vec![
        beta(1.0, 1.0),
        beta(3.0, 7.0),
        beta(40.0, 10.0),
        beta(9.0, 11.0),
    ]
}

fn counts(
    strategy: &dyn Acquisition,
    posteriors: &[Posterior],
    draws: usize,
    seed: u64,
) -> Vec<usize> {
    let mut rng = ChaCha12Rng::seed_from_u64(seed);
    let mut counts = vec![0; posteriors.len()];
    for t in 0..draws {
        counts[strategy.choose(posteriors, t, &mut rng).unwrap()] += 1;
    }
    counts
}

#[test]
fn greedy_takes_the_largest_mean() {
    let mut rng = ChaCha12Rng::seed_from_u64(0);
    assert_eq!(Greedy.choose(&mixed(), 0, &mut rng).unwrap(), 2);
}

#[test]
fn max_variance_takes_the_largest_variance() {
    let mut rng = ChaCha12Rng::seed_from_u64(0);
    assert_eq!(MaxVariance.choose(&mixed(), 0, &mut rng).unwrap(), 0);
}

#[test]
fn thompson_takes_the_largest_of_its_samples() {
    let posteriors = mixed();
    for seed in 0..20 {
        let mut rng = ChaCha12Rng::seed_from_u64(seed);
        let chosen = Thompson.choose(&posteriors, 0, &mut rng).unwrap();
        let mut again = ChaCha12Rng::seed_from_u64(seed);
        let samples: Vec<f64> = posteriors.iter().map(|p| p.sample(&mut again)).collect();
        let best = (0..samples.len())
            .max_by(|&a, &b| samples[a].total_cmp(&samples[b]))
            .unwrap();
        assert_eq!(chosen, best, "seed {seed}: samples {samples:?}");
    }
    // P(Beta(2,1) > Beta(1,2)) = 5/6.
    let c = counts(&Thompson, &[beta(2.0, 1.0), beta(1.0, 2.0)], 6000, 3);
    let share = c[0] as f64 / 6000.0;
    assert!((share - 5.0 / 6.0).abs() < 0.02, "share {share}");
}

#[test]
fn random_is_uniform_by_chi_square() {
    let n = 10;
    let draws = 10_000;
    let posteriors = vec![beta(1.0, 1.0); n];
    let c = counts(&Random, &posteriors, draws, 11);
    let expected = draws as f64 / n as f64;
    let chi2: f64 = c
        .iter()
        .map(|&k| (k as f64 - expected).powi(2) / expected)
        .sum();
    // 99.9% quantile of chi-square with 9 degrees of freedom.
    assert!(chi2 < 27.88, "chi2 {chi2}, counts {c:?}");
    // And it ignores the posteriors entirely: a hopeless candidate is drawn as often.
    let skewed = counts(&Random, &[beta(100.0, 1.0), beta(1.0, 100.0)], 4000, 5);
    assert!((1800..2200).contains(&skewed[1]), "{skewed:?}");
}

#[test]
fn ties_are_broken_uniformly_not_by_position() {
    let flat = vec![beta(1.0, 1.0); 4];
    for strategy in [
        &Greedy as &dyn Acquisition,
        &MaxVariance,
        &Ucb { kappa: 2.0 },
        &BayesUcb,
    ] {
        let c = counts(strategy, &flat, 4000, 9);
        assert!(
            c.iter().all(|&k| (850..1150).contains(&k)),
            "{}: {c:?}",
            strategy.name()
        );
    }
}

#[test]
fn ucb_trades_mean_against_spread_through_kappa() {
    // A: mean 0.6, tight; B: mean 0.5, wide.
    let posteriors = [beta(60.0, 40.0), beta(1.0, 1.0)];
    let mut rng = ChaCha12Rng::seed_from_u64(0);
    assert_eq!(
        Ucb { kappa: 0.0 }.choose(&posteriors, 0, &mut rng).unwrap(),
        0
    );
    assert_eq!(
        Ucb { kappa: 2.0 }.choose(&posteriors, 0, &mut rng).unwrap(),
        1
    );
}

#[test]
fn bayes_ucb_starts_at_the_median_and_grows_optimistic() {
    let posteriors = [beta(60.0, 40.0), beta(1.0, 1.0)];
    let mut rng = ChaCha12Rng::seed_from_u64(0);
    assert_eq!(BayesUcb::level(0), 0.5);
    assert_eq!(BayesUcb.choose(&posteriors, 0, &mut rng).unwrap(), 0);
    assert_eq!(BayesUcb.choose(&posteriors, 1000, &mut rng).unwrap(), 1);
}

#[test]
fn epsilon_greedy_explores_a_share_epsilon() {
    let posteriors = mixed();
    let never = counts(&EpsilonGreedy { epsilon: 0.0 }, &posteriors, 500, 1);
    assert_eq!(never[2], 500);
    let always = counts(&EpsilonGreedy { epsilon: 1.0 }, &posteriors, 4000, 1);
    assert!(
        always.iter().all(|&k| (850..1150).contains(&k)),
        "{always:?}"
    );
    // With ε = 0.1 over 4 candidates, a non-greedy pick has probability 0.1 · 3/4.
    let some = counts(&EpsilonGreedy { epsilon: 0.1 }, &posteriors, 20_000, 2);
    let off = (20_000 - some[2]) as f64 / 20_000.0;
    assert!((off - 0.075).abs() < 0.01, "off-greedy share {off}");
}

#[test]
fn every_strategy_refuses_no_candidates() {
    let mut rng = ChaCha12Rng::seed_from_u64(0);
    let all: [&dyn Acquisition; 7] = [
        &Random,
        &Greedy,
        &Thompson,
        &Ucb { kappa: 2.0 },
        &BayesUcb,
        &MaxVariance,
        &EpsilonGreedy { epsilon: 0.1 },
    ];
    for strategy in all {
        assert!(
            strategy.choose(&[], 0, &mut rng).is_err(),
            "{}",
            strategy.name()
        );
    }
}
