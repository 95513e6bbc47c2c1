//! Hand-worked cases, brute-force leave-one-out, finite-difference gradients, far queries.

use afford_learner::{
    Dataset, Prior, SmoothedBeta, Standardizer, loo_loss, loo_loss_grad, loo_loss_grad_in_groups,
};

fn dataset(d: usize, rows: &[(&[f64], f64, f64)]) -> Dataset {
    let mut data = Dataset::new(d);
    for (x, s, u) in rows {
        data.push(x, *s, *u).unwrap();
    }
    data
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(1e-300)
}

/// The textbook leave-one-out loss: for each point with trials, a fresh posterior from the
/// other indices, with libm's exp.
fn brute_force_loo(data: &Dataset, w: &[f64], prior: Prior) -> f64 {
    let own: Vec<usize> = (0..data.n()).collect();
    brute_force_loo_in_groups(data, w, prior, &own)
}

/// The leave-one-group-out loss the same way: each point's posterior from the points of the
/// other groups.
fn brute_force_loo_in_groups(data: &Dataset, w: &[f64], prior: Prior, groups: &[usize]) -> f64 {
    let mut loss = 0.0;
    for i in 0..data.n() {
        let n_i = data.trials(i);
        if n_i <= 0.0 {
            continue;
        }
        let (mut a, mut b) = (prior.alpha, prior.beta);
        for j in (0..data.n()).filter(|&j| groups[j] != groups[i]) {
            let d2: f64 = (0..data.d)
                .map(|k| w[k] * (data.row(i)[k] - data.row(j)[k]).powi(2))
                .sum();
            let k = (-0.5 * d2).exp();
            a += k * data.successes[j];
            b += k * data.failures[j];
        }
        loss += (a / (a + b) - data.successes[i] / n_i).powi(2);
    }
    loss
}

#[test]
fn two_points_by_hand() {
    let data = dataset(1, &[(&[0.0], 1.0, 0.0), (&[1.0], 0.0, 1.0)]);
    let w = [2.0];
    let k = (-1.0_f64).exp();
    let model = SmoothedBeta::new(data.clone(), w.to_vec(), Prior::default(), None).unwrap();
    let p = model.posterior(&[0.0]);
    assert!(close(p.alpha, 2.0, 1e-15) && close(p.beta, 1.0 + k, 1e-15));
    let (loss, grad) = loo_loss_grad(&data, &w, Prior::default()).unwrap();
    let r = (1.0 + k) / (2.0 + k);
    assert!(close(loss, 2.0 * r * r, 1e-14), "loss {loss}");
    let expected = -2.0 * (1.0 + k) * k / (2.0 + k).powi(3);
    assert!(
        close(grad[0], expected, 1e-12),
        "grad {} vs {expected}",
        grad[0]
    );
}

#[test]
fn duplicates_count_and_points_without_trials_are_ignored() {
    let prior = Prior::new(2.0, 0.5).unwrap();
    let data = dataset(
        2,
        &[
            (&[0.0, 1.0], 1.0, 0.0),
            (&[0.0, 1.0], 0.0, 2.0),
            (&[3.0, -1.0], 1.5, 0.5),
            (&[0.5, 0.5], 0.0, 0.0),
        ],
    );
    let w = [0.7, 0.0];
    // Point 0 sees its duplicate (K = 1), point 2 at distance 3 in feature 0 and point 3
    // with no counts; feature 1 is ignored (weight 0).
    let k02 = (-0.5 * 0.7 * 9.0_f64).exp();
    let (a0, b0) = (2.0 + k02 * 1.5, 0.5 + 2.0 + k02 * 0.5);
    let (a1, b1) = (2.0 + 1.0 + k02 * 1.5, 0.5 + k02 * 0.5);
    let (a2, b2) = (2.0 + k02, 0.5 + 2.0 * k02);
    let expected =
        (a0 / (a0 + b0) - 1.0).powi(2) + (a1 / (a1 + b1)).powi(2) + (a2 / (a2 + b2) - 0.75).powi(2);
    let loss = loo_loss(&data, &w, prior).unwrap();
    assert!(close(loss, expected, 1e-14), "{loss} vs {expected}");
    assert!(close(loss, brute_force_loo(&data, &w, prior), 1e-14));
}

fn random_data(n: usize, d: usize, seed: u64) -> Dataset {
    // A small LCG keeps the test independent of the crate's own generators.
    let mut state = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut next = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut data = Dataset::new(d);
    for _ in 0..n {
        let x: Vec<f64> = (0..d).map(|_| 4.0 * next() - 2.0).collect();
        let s = (3.0 * next()).floor();
        let u = if next() < 0.2 { 0.0 } else { 2.5 * next() };
        data.push(&x, s, u).unwrap();
    }
    data
}

#[test]
fn loo_equals_brute_force_remove_one() {
    for seed in 0..5 {
        let data = random_data(40, 4, seed);
        let w = [0.8, 0.0, 2.5, 0.1];
        let prior = Prior::new(1.5, 0.7).unwrap();
        let (loss, _) = loo_loss_grad(&data, &w, prior).unwrap();
        let brute = brute_force_loo(&data, &w, prior);
        assert!(close(loss, brute, 1e-12), "seed {seed}: {loss} vs {brute}");
        // The same through the public model: refit without index i and query at x_i.
        let mut via_model = 0.0;
        for i in (0..data.n()).filter(|&i| data.trials(i) > 0.0) {
            let mut rest = Dataset::new(data.d);
            for j in (0..data.n()).filter(|&j| j != i) {
                rest.push(data.row(j), data.successes[j], data.failures[j])
                    .unwrap();
            }
            let model = SmoothedBeta::new(rest, w.to_vec(), prior, None).unwrap();
            let mean = model.posterior(data.row(i)).mean();
            via_model += (mean - data.successes[i] / data.trials(i)).powi(2);
        }
        assert!(close(loss, via_model, 1e-12));
    }
}

#[test]
fn many_active_features_take_the_product_path_and_agree() {
    // 30 active features: distances come from a matrix product inside the crate.
    let data = random_data(70, 30, 21);
    let w: Vec<f64> = (0..30).map(|k| 0.02 + 0.01 * k as f64).collect();
    let prior = Prior::default();
    let (loss, grad) = loo_loss_grad(&data, &w, prior).unwrap();
    assert!(close(loss, brute_force_loo(&data, &w, prior), 1e-11));
    let h = 1e-6;
    for k in [0, 17, 29] {
        let mut up = w.clone();
        let mut down = w.clone();
        up[k] += h;
        down[k] -= h;
        let fd = (loo_loss(&data, &up, prior).unwrap() - loo_loss(&data, &down, prior).unwrap())
            / (2.0 * h);
        assert!(
            (grad[k] - fd).abs() <= 1e-5 * grad[k].abs().max(1e-2),
            "{k}"
        );
    }
}

/// Checks `grad` against central differences of `loss` at `w` (one-sided, second order, at a
/// zero weight, which sits on the bound), relative to the largest component.
fn assert_gradient_is_finite_differences(
    w: &[f64],
    grad: &[f64],
    loss: impl Fn(&[f64]) -> f64,
    seed: u64,
) {
    let h = 1e-5;
    let scale = grad.iter().fold(0.0_f64, |m, g| m.max(g.abs()));
    for k in 0..w.len() {
        let at = |delta: f64| {
            let mut moved = w.to_vec();
            moved[k] += delta;
            loss(&moved)
        };
        let fd = if w[k] == 0.0 {
            // (−3f(0) + 4f(h) − f(2h)) / 2h.
            (-3.0 * at(0.0) + 4.0 * at(h) - at(2.0 * h)) / (2.0 * h)
        } else {
            (at(h) - at(-h)) / (2.0 * h)
        };
        assert!(
            (grad[k] - fd).abs() <= 1e-6 * scale.max(1e-3),
            "seed {seed} feature {k}: analytic {} vs fd {fd}",
            grad[k]
        );
    }
}

#[test]
fn gradient_equals_finite_differences() {
    for seed in 0..4 {
        let data = random_data(60, 5, 10 + seed);
        let prior = Prior::default();
        let w = [0.6, 0.0, 1.7, 0.05, 0.0];
        let (_, grad) = loo_loss_grad(&data, &w, prior).unwrap();
        assert_gradient_is_finite_differences(
            &w,
            &grad,
            |w| loo_loss(&data, w, prior).unwrap(),
            seed,
        );
    }
}

#[test]
fn the_grouped_loss_equals_brute_force_and_its_gradient_finite_differences() {
    for seed in 0..3 {
        let data = random_data(60, 5, 20 + seed);
        let groups: Vec<usize> = (0..60).map(|i| (i * 7 + seed as usize) % 6).collect();
        let prior = Prior::new(0.7, 1.3).unwrap();
        let w = [0.6, 0.0, 1.7, 0.05, 0.3];
        let (loss, grad) = loo_loss_grad_in_groups(&data, &w, prior, &groups).unwrap();
        let brute = brute_force_loo_in_groups(&data, &w, prior, &groups);
        assert!(close(loss, brute, 1e-10), "seed {seed}: {loss} vs {brute}");
        assert!(
            loss != loo_loss(&data, &w, prior).unwrap(),
            "the groups change the loss"
        );
        assert_gradient_is_finite_differences(
            &w,
            &grad,
            |w| loo_loss_grad_in_groups(&data, w, prior, &groups).unwrap().0,
            seed,
        );
    }
}

#[test]
fn one_group_per_point_is_the_plain_loss_bit_for_bit_and_a_wrong_count_is_refused() {
    let data = random_data(40, 3, 7);
    let w = [0.9, 0.2, 0.0];
    let own: Vec<usize> = (0..40).collect();
    assert_eq!(
        loo_loss_grad_in_groups(&data, &w, Prior::default(), &own).unwrap(),
        loo_loss_grad(&data, &w, Prior::default()).unwrap()
    );
    let short = loo_loss_grad_in_groups(&data, &w, Prior::default(), &own[..39]).unwrap_err();
    assert!(
        short.to_string().contains("39 labels for 40 points"),
        "{short}"
    );
}

#[test]
fn far_query_returns_the_prior() {
    let data = random_data(30, 3, 3);
    let prior = Prior::new(2.0, 3.0).unwrap();
    let model = SmoothedBeta::new(data, vec![1.0, 0.5, 0.0], prior, None).unwrap();
    let p = model.posterior(&[1e6, -1e6, 0.0]);
    assert_eq!((p.alpha, p.beta), (2.0, 3.0));
}

#[test]
fn zero_weights_see_every_point_fully() {
    let data = random_data(20, 3, 4);
    let model = SmoothedBeta::new(data.clone(), vec![0.0; 3], Prior::default(), None).unwrap();
    let p = model.posterior(&[100.0, 100.0, 100.0]);
    let s: f64 = data.successes.iter().sum();
    let u: f64 = data.failures.iter().sum();
    assert!(close(p.alpha, 1.0 + s, 1e-14) && close(p.beta, 1.0 + u, 1e-14));
    assert!(model.active_features().is_empty());
    assert_eq!(model.posteriors(&[0.0; 6]).len(), 2);
}

#[test]
fn active_paths_agree_with_full_queries() {
    let data = random_data(50, 6, 5);
    let w = vec![0.0, 1.2, 0.0, 0.3, 0.0, 2.0];
    let model = SmoothedBeta::new(data.clone(), w, Prior::default(), None).unwrap();
    assert_eq!(model.active_features(), vec![1, 3, 5]);
    let queries: Vec<f64> = data.x.iter().map(|v| v * 0.9 + 0.1).collect();
    let full = model.posteriors(&queries);
    let active: Vec<f64> = queries
        .chunks_exact(6)
        .flat_map(|q| [q[1], q[3], q[5]])
        .collect();
    assert_eq!(model.posteriors_active(&active), full);
    for (q, p) in queries.chunks_exact(6).zip(&full) {
        assert_eq!(model.posterior(q), *p);
        assert_eq!(model.posterior_active(&[q[1], q[3], q[5]]), *p);
    }
}

#[test]
fn adding_a_trial_equals_rebuilding() {
    let data = random_data(25, 3, 6);
    let w = vec![0.5, 0.0, 1.5];
    let mut model = SmoothedBeta::new(data.clone(), w.clone(), Prior::default(), None).unwrap();
    model.add(&[0.1, 0.2, 0.3], 1.0, 0.0).unwrap();
    model.add(&[-1.0, 0.0, 0.5], 0.0, 1.0).unwrap();
    let mut grown = data;
    grown.push(&[0.1, 0.2, 0.3], 1.0, 0.0).unwrap();
    grown.push(&[-1.0, 0.0, 0.5], 0.0, 1.0).unwrap();
    let rebuilt = SmoothedBeta::new(grown, w, Prior::default(), None).unwrap();
    for q in [[0.0, 0.0, 0.0], [0.1, 5.0, 0.3], [-1.0, 1.0, 0.4]] {
        assert_eq!(model.posterior(&q), rebuilt.posterior(&q));
    }
    assert!(model.add(&[0.0, f64::NAN, 0.0], 1.0, 0.0).is_err());
    assert!(model.add(&[0.0, 0.0], 1.0, 0.0).is_err());
    assert!(model.add(&[0.0, 0.0, 0.0], -1.0, 0.0).is_err());
    assert_eq!(model.n(), 27);
}

#[test]
fn standardized_model_takes_raw_features() {
    let mut data = random_data(30, 2, 7);
    for row in data.x.chunks_exact_mut(2) {
        row[0] = row[0] * 100.0 + 50.0;
    }
    let z = Standardizer::fit(&data);
    let zdata = z.apply_dataset(&data);
    let w = vec![0.8, 1.3];
    let raw =
        SmoothedBeta::new(data.clone(), w.clone(), Prior::default(), Some(z.clone())).unwrap();
    let plain = SmoothedBeta::new(zdata, w, Prior::default(), None).unwrap();
    for q in data.x.chunks_exact(2) {
        let (a, b) = (raw.posterior(q), plain.posterior(&z.apply(q)));
        assert!(close(a.alpha, b.alpha, 1e-12) && close(a.beta, b.beta, 1e-12));
    }
}

#[test]
fn model_json_round_trips_and_is_checked() {
    let data = random_data(10, 2, 8);
    let model =
        SmoothedBeta::new(data, vec![0.3, 0.0], Prior::new(1.0, 2.0).unwrap(), None).unwrap();
    let text = serde_json::to_string(&model).unwrap();
    let back: SmoothedBeta = serde_json::from_str(&text).unwrap();
    assert_eq!(back.weights(), model.weights());
    assert_eq!(back.data(), model.data());
    assert_eq!(back.posterior(&[0.1, 0.2]), model.posterior(&[0.1, 0.2]));
    let bad = text.replace("0.3", "-0.3");
    assert!(serde_json::from_str::<SmoothedBeta>(&bad).is_err());
}

#[test]
fn bad_inputs_are_errors() {
    let data = random_data(5, 2, 9);
    assert!(loo_loss_grad(&data, &[1.0], Prior::default()).is_err());
    assert!(loo_loss_grad(&data, &[1.0, -1.0], Prior::default()).is_err());
    assert!(loo_loss_grad(&data, &[1.0, f64::NAN], Prior::default()).is_err());
    let bad_prior = Prior {
        alpha: 0.0,
        beta: 1.0,
    };
    assert!(loo_loss_grad(&data, &[1.0, 1.0], bad_prior).is_err());
    assert!(SmoothedBeta::new(data, vec![1.0, 1.0], bad_prior, None).is_err());
}
