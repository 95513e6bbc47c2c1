//! The bandwidth fit: it lowers the loss, lands useless weights on zero, finds the relevant
//! features, and is deterministic whatever the thread count.

use afford_learner::synthetic::{relevant_features, sinus, three_feature};
use afford_learner::{FitParams, Prior, loo_loss, loo_loss_grad};

#[test]
fn sinus_fit_lowers_the_loss_below_every_start() {
    let data = sinus(300, 1);
    let fit = FitParams::default().fit(&data).unwrap();
    assert_eq!(fit.starts.len(), 5);
    assert_eq!(fit.active, vec![0]);
    let w = fit.model.weights()[0];
    assert!(w > 0.5 && w < 500.0, "weight {w}");
    let loss = loo_loss(&data, fit.model.weights(), Prior::default()).unwrap();
    assert_eq!(loss, fit.loss);
    for start in &fit.starts {
        assert!(fit.loss <= start.loss);
    }
    // At the optimum of an unconstrained weight the gradient vanishes.
    let (_, grad) = loo_loss_grad(&data, fit.model.weights(), Prior::default()).unwrap();
    assert!(grad[0].abs() * w < 1e-3, "gradient {}", grad[0]);
}

#[test]
fn relevant_features_are_found_and_noise_lands_on_zero() {
    let d = 12;
    let data = three_feature(400, d, 5);
    let fit = FitParams::default().fit(&data).unwrap();
    let [a, b, _] = relevant_features(d);
    assert!(
        fit.active.contains(&a) && fit.active.contains(&b),
        "{:?}",
        fit.active
    );
    let zeros = fit.model.weights().iter().filter(|&&w| w == 0.0).count();
    assert!(
        zeros >= d / 2,
        "only {zeros} weights exactly zero: {:?}",
        fit.model.weights()
    );
}

/// The quality target at its scale: on n = 550, d = 151 the two strong features are
/// always active and the third in most seeds.
#[test]
fn the_relevant_features_of_151_are_found_at_550_trials() {
    let d = 151;
    let [a, b, c] = relevant_features(d);
    let mut with_c = 0;
    for seed in 0..3 {
        let fit = FitParams::default()
            .fit(&three_feature(550, d, seed))
            .unwrap();
        assert!(
            fit.active.contains(&a) && fit.active.contains(&b),
            "seed {seed}: {:?}",
            fit.active
        );
        with_c += usize::from(fit.active.contains(&c));
    }
    assert!(
        with_c >= 2,
        "the third feature active in {with_c} of 3 seeds"
    );
}

#[test]
fn fit_is_deterministic_across_thread_counts() {
    let data = three_feature(150, 6, 9);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| FitParams::default().restarts(3).seed(4).fit(&data).unwrap())
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one.model.weights(), two.model.weights());
    assert_eq!(one.loss.to_bits(), two.loss.to_bits());
    let other_seed = FitParams::default().restarts(3).seed(5).fit(&data).unwrap();
    assert_ne!(one.starts[0].weights, other_seed.starts[0].weights);
}

#[test]
fn warm_start_alone_and_with_restarts() {
    let data = three_feature(150, 6, 2);
    let cold = FitParams::default().restarts(2).fit(&data).unwrap();
    let warm = FitParams::default()
        .restarts(0)
        .fit_from(&data, cold.model.weights())
        .unwrap();
    assert_eq!(warm.starts.len(), 1);
    assert!(warm.loss <= cold.loss);
    let both = FitParams::default()
        .restarts(2)
        .fit_from(&data, &[0.1; 6])
        .unwrap();
    assert_eq!(both.starts.len(), 3);
    assert_eq!(both.starts[1].weights, cold.starts[0].weights);
    assert!(FitParams::default().fit_from(&data, &[0.1; 5]).is_err());
    assert!(FitParams::default().restarts(0).fit(&data).is_err());
}

#[test]
fn a_fit_in_groups_of_one_is_the_plain_fit_and_groups_move_it() {
    let data = three_feature(120, 6, 5);
    let params = FitParams::default().restarts(2).max_iter(60);
    let own: Vec<usize> = (0..data.n()).collect();
    let plain = params.fit(&data).unwrap();
    let singletons = params.fit_in_groups(&data, None, &own).unwrap();
    assert_eq!(singletons.model.weights(), plain.model.weights());
    let warm = params.fit_from(&data, &[0.1; 6]).unwrap();
    let warm_singletons = params.fit_in_groups(&data, Some(&[0.1; 6]), &own).unwrap();
    assert_eq!(warm_singletons.model.weights(), warm.model.weights());
    let pairs: Vec<usize> = (0..data.n()).map(|i| i / 2).collect();
    let grouped = params.fit_in_groups(&data, None, &pairs).unwrap();
    assert_ne!(grouped.loss, plain.loss);
    assert!(params.fit_in_groups(&data, None, &pairs[1..]).is_err());
    assert!(params.restarts(0).fit_in_groups(&data, None, &own).is_err());
}

#[test]
fn standardized_fit_stores_the_standardizer() {
    let mut data = sinus(200, 3);
    for x in &mut data.x {
        *x = *x * 1000.0 + 5.0;
    }
    let fit = FitParams::default()
        .standardize(true)
        .restarts(2)
        .fit(&data)
        .unwrap();
    let z = fit.model.standardizer().expect("standardizer stored");
    assert!((z.std[0] - 1000.0 * 4.0 / 12f64.sqrt()).abs() < 100.0);
    // The model takes raw features: a far raw query gives the prior, a near one does not.
    assert_eq!(fit.model.posterior(&[1e9]).alpha, 1.0);
    assert!(fit.model.posterior(&[1005.0]).alpha > 2.0);
}

#[test]
fn constant_features_stay_at_zero() {
    let mut data = three_feature(100, 4, 1);
    for row in data.x.chunks_exact_mut(4) {
        row[3] = 2.5;
    }
    let fit = FitParams::default().restarts(2).fit(&data).unwrap();
    assert_eq!(fit.model.weights()[3], 0.0);
}
