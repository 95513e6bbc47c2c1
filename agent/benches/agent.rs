//! Criterion benchmarks of one decision: describe the candidates on the active features,
//! posterior at each, choose; and the logistic model's at K = 8 on saturation and depth, with
//! Thompson sampling (one weight draw) and with UCB (every candidate's Beta posterior), as
//! `afford bench --only agent`.

use afford_agent::FeatureParams;
use afford_agent::acquisition::StrategySpec;
use afford_agent::fixture::DecisionFixture;
use criterion::{Criterion, criterion_group, criterion_main};

fn decisions(c: &mut Criterion) {
    let cases = [
        (
            "decision_500_trials_12_active_thompson",
            Some(12),
            StrategySpec::Thompson,
            false,
        ),
        (
            "decision_500_trials_12_active_greedy",
            Some(12),
            StrategySpec::Greedy,
            false,
        ),
        (
            "decision_500_trials_12_active_bayes_ucb",
            Some(12),
            StrategySpec::BayesUcb,
            false,
        ),
        (
            "decision_500_trials_12_active_noise_aware",
            Some(12),
            StrategySpec::Thompson,
            true,
        ),
        (
            "decision_500_trials_unfitted_151",
            None,
            StrategySpec::Thompson,
            false,
        ),
    ];
    // The target is for one core: keep the posterior queries off rayon's other threads.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("thread pool");
    for (name, active, strategy, noise_aware) in cases {
        let mut fixture = DecisionFixture::new(500, active, 200, 1, strategy, 1).expect("fixture");
        fixture.noise_aware = noise_aware;
        let mut trial = 0;
        c.bench_function(name, |b| {
            b.iter(|| {
                trial += 1;
                pool.install(|| fixture.decide(trial).expect("decision"))
            })
        });
    }
    let depth = FeatureParams::from_list("saturation,depth").expect("channels");
    let logistic = [
        (
            "decision_k8_bayes_logistic_thompson",
            StrategySpec::Thompson,
        ),
        (
            "decision_k8_bayes_logistic_ucb",
            StrategySpec::Ucb {
                kappa: afford_agent::acquisition::DEFAULT_KAPPA,
            },
        ),
    ];
    for (name, strategy) in logistic {
        let fixture = DecisionFixture::logistic(500, 200, 8, strategy, 1, &depth).expect("fixture");
        let mut trial = 0;
        c.bench_function(name, |b| {
            b.iter(|| {
                trial += 1;
                pool.install(|| fixture.decide(trial).expect("decision"))
            })
        });
    }
}

criterion_group!(benches, decisions);
criterion_main!(benches);
