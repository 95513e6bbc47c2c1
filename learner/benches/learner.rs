//! Criterion benchmarks of the learner on the synthetic data: one loss+gradient
//! evaluation, the 5-start fit at n = 2000, d = 151, and 20,000 posterior queries.

use afford_learner::synthetic::three_feature;
use afford_learner::{FitParams, Prior, SmoothedBeta, loo_loss_grad};
use criterion::{Criterion, criterion_group, criterion_main};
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

criterion_group!(benches, gradient, predict, fit);
criterion_main!(benches);
