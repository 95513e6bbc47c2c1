//! Criterion benchmarks of the learner on the synthetic data: one loss+gradient
//! evaluation, the 5-start fit at n = 2000, d = 151, and 20,000 posterior queries; and at
//! scale, one evaluation of the sampled fit's objective (2048 held-out points against
//! 50,000) and 10⁴ pruned posterior queries against 20,000 points; the Bayesian logistic
//! model's per-trial update at n = 200 and its evidence fit at n = 2000, both at d = 302 (as
//! `afford bench --only learner`).

use afford_learner::synthetic::{relevant_features, three_feature};
use afford_learner::{
    BayesLogisticParams, DEFAULT_LOO_SAMPLE, FitParams, LooSample, PRUNE_ABOVE, Prior,
    SmoothedBeta, loo_loss_grad, loo_loss_grad_sampled,
};
use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn gradient(c: &mut Criterion) {
    let data = three_feature(2000, 151, 1);
    let w = vec![1.0 / 151.0; 151];
    c.bench_function("loo_loss_grad n2000 d151 all active", |b| {
        b.iter(|| loo_loss_grad(black_box(&data), &w, Prior::default()))
    });
}

fn fit(c: &mut Criterion) {
    let data = three_feature(2000, 151, 1);
    let mut group = c.benchmark_group("fit");
    group.sample_size(10);
    group.bench_function("fit 5 restarts n2000 d151", |b| {
        b.iter(|| FitParams::default().fit(black_box(&data)))
    });
    group.finish();
}

fn predict(c: &mut Criterion) {
    let d = 151;
    let data = three_feature(2000, d, 2);
    let mut w = vec![0.0; d];
    for j in (0..d).step_by(13) {
        w[j] = 0.5;
    }
    let model = SmoothedBeta::new(data, w, Prior::default(), None).expect("valid model");
    assert_eq!(model.active_features().len(), 12);
    let queries = three_feature(20_000, d, 3).x;
    c.bench_function("posteriors 20000 x 2000, 12 active", |b| {
        b.iter(|| model.posteriors(black_box(&queries)))
    });
}

/// The weights of the three relevant features (kernel width 1/√2 in their units) and none
/// of the others.
fn relevant_weights(d: usize) -> Vec<f64> {
    let mut w = vec![0.0; d];
    for j in relevant_features(d) {
        w[j] = 2.0;
    }
    w
}

fn sampled_gradient(c: &mut Criterion) {
    let d = 3;
    let data = three_feature(50_000, d, 4);
    let w = relevant_weights(d);
    let sample = LooSample::Points(DEFAULT_LOO_SAMPLE);
    let mut group = c.benchmark_group("scale");
    group.sample_size(10);
    group.bench_function("sampled loo_loss_grad 2048 of n50000 d3", |b| {
        b.iter(|| loo_loss_grad_sampled(black_box(&data), &w, Prior::default(), sample, 1))
    });
    group.finish();
}

fn pruned_predict(c: &mut Criterion) {
    let d = 3;
    let data = three_feature(20_000, d, 5);
    assert!(data.n() > PRUNE_ABOVE);
    let model =
        SmoothedBeta::new(data, relevant_weights(d), Prior::default(), None).expect("valid model");
    let queries = three_feature(10_000, d, 6).x;
    let mut group = c.benchmark_group("scale");
    group.sample_size(10);
    group.bench_function("pruned posteriors 10000 x 20000, 3 active", |b| {
        b.iter(|| model.posteriors_active(black_box(&queries)))
    });
    group.finish();
}

fn logistic(c: &mut Criterion) {
    let d = 302;
    let model = BayesLogisticParams::default()
        .fit(&three_feature(200, d, 1))
        .expect("logistic fit");
    let new = three_feature(1, d, 3);
    c.bench_function("bayes_logistic add n200 d302", |b| {
        b.iter_batched(
            || model.clone(),
            |mut m| {
                m.add(new.row(0), new.successes[0], new.failures[0])
                    .expect("update");
                m
            },
            BatchSize::LargeInput,
        )
    });
    let data = three_feature(2000, d, 1);
    let mut group = c.benchmark_group("fit");
    group.sample_size(10);
    group.bench_function("bayes_logistic evidence fit n2000 d302", |b| {
        b.iter(|| BayesLogisticParams::default().fit(black_box(&data)))
    });
    group.finish();
}

criterion_group!(
    benches,
    logistic,
    gradient,
    predict,
    fit,
    sampled_gradient,
    pruned_predict
);
criterion_main!(benches);
