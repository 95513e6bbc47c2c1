//! The learner at scale on tiny budgets: the fit on a held-out sample against the exact fit,
//! and pruned posterior queries against the direct kernel sums.

use afford_learner::synthetic::{relevant_features, three_feature};
use afford_learner::{Dataset, FitParams, LooSample, PRUNE_ABOVE, Prior, SmoothedBeta, loo_loss};
use rand::rngs::ChaCha12Rng;
use rand::{RngExt, SeedableRng};

#[test]
fn the_sampled_fit_is_deterministic_and_close_to_the_exact_optimum() {
    let d = 12;
    let data = three_feature(1200, d, 5);
    let exact = FitParams::default().restarts(3).fit(&data).unwrap();
    let sampled_with = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                FitParams::default()
                    .restarts(3)
                    .loo_sample(LooSample::Points(600))
                    .fit(&data)
                    .unwrap()
            })
    };
    let (sampled, again) = (sampled_with(2), sampled_with(1));
    assert_eq!(sampled.model.weights(), again.model.weights());
    assert_eq!(sampled.loss.to_bits(), again.loss.to_bits());
    // The pilot's three starts, then the refinement on all points, which is the result.
    assert_eq!((sampled.starts.len(), sampled.best), (4, 3));
    let used = sampled.loo_sample.expect("a sample was used");
    assert_eq!((used.points, used.of, used.seed), (600, 1200, 0));
    assert_eq!(sampled.model.loo_sample(), Some(used));
    // Its weights on the full objective: within 1% of the exact fit's optimum.
    let full = loo_loss(&data, sampled.model.weights(), Prior::default()).unwrap();
    assert!(
        full <= 1.01 * exact.loss,
        "sampled weights {full} vs exact optimum {}",
        exact.loss
    );
    let [a, b, _] = relevant_features(d);
    for fit in [&exact, &sampled] {
        assert!(
            fit.active.contains(&a) && fit.active.contains(&b),
            "{:?}",
            fit.active
        );
    }
    // Another seed, another sample.
    let other = FitParams::default()
        .restarts(3)
        .seed(1)
        .loo_sample(LooSample::Points(600))
        .fit(&data)
        .unwrap();
    assert_ne!(other.model.weights(), sampled.model.weights());
}

#[test]
fn the_model_file_records_a_sample_only_when_one_was_used() {
    let data = three_feature(300, 4, 2);
    let exact = FitParams::default().restarts(1).fit(&data).unwrap();
    assert!(exact.loo_sample.is_none());
    let json = serde_json::to_string(&exact.model).unwrap();
    assert!(!json.contains("loo_sample"));
    let sampled = FitParams::default()
        .restarts(1)
        .loo_sample(LooSample::Points(100))
        .fit(&data)
        .unwrap();
    let json = serde_json::to_string(&sampled.model).unwrap();
    assert!(json.contains("\"loo_sample\":{\"points\":100,\"of\":300,\"seed\":0}"));
    let back: SmoothedBeta = serde_json::from_str(&json).unwrap();
    assert_eq!(back.loo_sample(), sampled.loo_sample);
    // Auto is exact at this size; a sample of 0 is refused.
    let auto = FitParams::default().restarts(1).loo_sample(LooSample::Auto);
    assert!(auto.fit(&data).unwrap().loo_sample.is_none());
    let none = FitParams::default().loo_sample(LooSample::Points(0));
    assert!(none.fit(&data).is_err());
}

/// Above the pruning threshold: a model over clustered points with a few planted far away,
/// its posteriors against the direct sums of `exp(−½ Σ w Δ²)` (to 1e-9 of α and β, with the
/// kernel's own rounding on top), and most pairs skipped.
#[test]
fn pruned_posteriors_agree_with_the_direct_sums() {
    let (n, d) = (PRUNE_ABOVE + 300, 3);
    let mut rng = ChaCha12Rng::seed_from_u64(4);
    let mut data = Dataset::new(d);
    for i in 0..n {
        let centre = if i % 50 == 0 {
            40.0
        } else {
            (i % 4) as f64 * 10.0
        };
        let x: Vec<f64> = (0..d)
            .map(|_| centre + rng.random_range(-1.0..1.0))
            .collect();
        let success = rng.random::<f64>() < 0.3;
        data.push(
            &x,
            f64::from(u8::from(success)),
            f64::from(u8::from(!success)),
        )
        .unwrap();
    }
    let weights = vec![4.0, 0.0, 9.0];
    let prior = Prior::new(2.0, 0.5).unwrap();
    let model = SmoothedBeta::new(data.clone(), weights.clone(), prior, None).unwrap();
    let queries: Vec<f64> = (0..60 * d)
        .map(|i| (i / d % 6) as f64 * 8.0 + rng.random_range(-2.0..2.0))
        .collect();
    let posteriors = model.posteriors(&queries);
    for (q, p) in queries.chunks_exact(d).zip(&posteriors) {
        let (mut alpha, mut beta) = (prior.alpha, prior.beta);
        for i in 0..n {
            let x = data.row(i);
            let t: f64 = (0..d).map(|k| weights[k] * (q[k] - x[k]).powi(2)).sum();
            let k = (-0.5 * t).exp();
            alpha += k * data.successes[i];
            beta += k * data.failures[i];
        }
        assert!((p.alpha - alpha).abs() <= 1e-9 * alpha + 1e-12 * (alpha - prior.alpha));
        assert!((p.beta - beta).abs() <= 1e-9 * beta + 1e-12 * (beta - prior.beta));
        assert_eq!(model.posterior(q), *p);
    }
    let active: Vec<f64> = queries.chunks_exact(d).flat_map(|q| [q[0], q[2]]).collect();
    assert_eq!(model.posteriors_active(&active), posteriors);
    let fraction = model.pruned_fraction(&active);
    assert!(fraction > 0.5, "pruned fraction {fraction}");
    // Below the threshold nothing is pruned.
    let small = SmoothedBeta::new(data.subset(&[0, 1, 2]), weights, prior, None).unwrap();
    assert_eq!(small.pruned_fraction(&active), 0.0);
}

#[test]
fn the_sampled_objective_is_the_fit_s_and_exact_with_every_point() {
    let data = afford_learner::synthetic::three_feature(300, 4, 9);
    let w = [0.7, 0.0, 1.3, 0.2];
    let prior = Prior::default();
    let exact = afford_learner::loo_loss_grad(&data, &w, prior).expect("valid");
    let all = afford_learner::loo_loss_grad_sampled(&data, &w, prior, LooSample::Points(300), 5)
        .expect("valid");
    assert_eq!(all, exact);
    let sampled = |seed| {
        afford_learner::loo_loss_grad_sampled(&data, &w, prior, LooSample::Points(60), seed)
            .expect("valid")
    };
    assert_eq!(sampled(5), sampled(5));
    assert_ne!(sampled(5).0, sampled(6).0);
    // An estimate of the full loss, not a fraction of it.
    assert!((sampled(5).0 / exact.0 - 1.0).abs() < 0.5);
    assert!(
        afford_learner::loo_loss_grad_sampled(&data, &w, prior, LooSample::Points(0), 5).is_err()
    );
}
