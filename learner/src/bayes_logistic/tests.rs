//! The Laplace posterior against direct computations, exact Thompson draws, sparse data.

#![allow(clippy::needless_range_loop)] // small dense matrices read clearest by index

use rand::SeedableRng;
use rand::rngs::ChaCha12Rng;

use super::*;

/// A small planted dataset: `d` features, success probability `σ(1.5 x0 − x1)`.
fn planted(n: usize, d: usize, seed: u64) -> Dataset {
    let mut rng = ChaCha12Rng::seed_from_u64(seed);
    let mut data = Dataset::new(d);
    for _ in 0..n {
        let x: Vec<f64> = (0..d)
            .map(|j| {
                let noise: f64 = StandardNormal.sample(&mut rng);
                2.0 * j as f64 + noise * (1.0 + j as f64)
            })
            .collect();
        let z0 = x[0];
        let z1 = if d > 1 { (x[1] - 2.0) / 2.0 } else { 0.0 };
        let p = sigmoid(1.5 * z0 - z1);
        let u: f64 = rand::RngExt::random(&mut rng);
        let success = u < p;
        data.push(
            &x,
            f64::from(u8::from(success)),
            f64::from(u8::from(!success)),
        )
        .unwrap();
    }
    data
}

/// `E(w)` written out directly on the raw data and the model's standardisation.
fn objective(model: &BayesLogistic, data: &Dataset, w: &[f64], lambda: f64) -> f64 {
    let mut e = 0.5 * INTERCEPT_PRECISION * w[0] * w[0]
        + 0.5 * lambda * w[1..].iter().map(|v| v * v).sum::<f64>();
    for i in 0..data.n() {
        let x = data.row(i);
        let mut a = w[0];
        for (k, &j) in model.active.iter().enumerate() {
            a += w[k + 1] * (x[j] - model.standardizer.mean[j]) / model.standardizer.std[j];
        }
        let p = 1.0 / (1.0 + (-a).exp());
        e -= data.successes[i] * p.ln() + data.failures[i] * (1.0 - p).ln();
    }
    e
}

fn numeric_gradient(f: &dyn Fn(&[f64]) -> f64, w: &[f64], h: f64) -> Vec<f64> {
    (0..w.len())
        .map(|j| {
            let mut a = w.to_vec();
            let mut b = w.to_vec();
            a[j] += h;
            b[j] -= h;
            (f(&a) - f(&b)) / (2.0 * h)
        })
        .collect()
}

/// Solves `a x = b` for a small dense `a` by Gaussian elimination with pivoting.
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .unwrap();
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..n {
            let f = a[r][c] / a[c][c];
            for k in c..n {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    x
}

fn inverse(a: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let n = a.len();
    let columns: Vec<Vec<f64>> = (0..n)
        .map(|j| {
            solve(
                a.to_vec(),
                (0..n).map(|i| f64::from(u8::from(i == j))).collect(),
            )
        })
        .collect();
    (0..n)
        .map(|i| (0..n).map(|j| columns[j][i]).collect())
        .collect()
}

fn covariance(model: &BayesLogistic) -> Vec<Vec<f64>> {
    let dim = model.dim();
    let s = &model.factor;
    (0..dim)
        .map(|i| {
            (0..dim)
                .map(|j| (0..dim).map(|k| s[i * dim + k] * s[j * dim + k]).sum())
                .collect()
        })
        .collect()
}

#[test]
fn the_laplace_posterior_matches_a_direct_computation() {
    let data = planted(60, 3, 1);
    let lambda = 0.7;
    let model = BayesLogisticParams::default()
        .prior_precision(PriorPrecision::Fixed(lambda))
        .fit(&data)
        .unwrap();
    let f = |w: &[f64]| objective(&model, &data, w, lambda);
    // The mode by a brute-force Newton iteration on finite differences.
    let mut w = vec![0.0; 4];
    for _ in 0..30 {
        let g = numeric_gradient(&f, &w, 1e-5);
        let h: Vec<Vec<f64>> = (0..4)
            .map(|j| {
                numeric_gradient(
                    &|v: &[f64]| {
                        let mut a = v.to_vec();
                        let mut b = v.to_vec();
                        a[j] += 1e-4;
                        b[j] -= 1e-4;
                        (f(&a) - f(&b)) / 2e-4
                    },
                    &w,
                    1e-4,
                )
            })
            .collect();
        let step = solve(h, g);
        for (v, s) in w.iter_mut().zip(step) {
            *v -= s;
        }
    }
    for (a, b) in model.mode().iter().zip(&w) {
        assert!(
            (a - b).abs() < 1e-6,
            "mode {:?} against {w:?}",
            model.mode()
        );
    }
    // The Hessian at the mode by finite differences of the analytic... of E itself.
    let hessian: Vec<Vec<f64>> = (0..4)
        .map(|i| {
            (0..4)
                .map(|j| {
                    let e = 1e-4;
                    let at = |di: f64, dj: f64| {
                        let mut v = w.clone();
                        v[i] += di;
                        v[j] += dj;
                        f(&v)
                    };
                    (at(e, e) - at(e, -e) - at(-e, e) + at(-e, -e)) / (4.0 * e * e)
                })
                .collect()
        })
        .collect();
    let direct = inverse(&hessian);
    let kept = covariance(&model);
    for i in 0..4 {
        for j in 0..4 {
            assert!(
                (direct[i][j] - kept[i][j]).abs() < 1e-6 * (1.0 + direct[i][j].abs()),
                "covariance [{i}][{j}]: {} against {}",
                kept[i][j],
                direct[i][j]
            );
        }
    }
    // The predictive moments at a query by a direct Simpson integration of σ over the logit.
    let query = [0.3, 1.1, 4.0];
    let posterior = model.posterior(&query);
    let mut phi = Vec::new();
    model.phi_row(&query, &mut phi);
    let mu: f64 = phi.iter().zip(&w).map(|(a, b)| a * b).sum();
    let var: f64 = (0..4)
        .map(|i| (0..4).map(|j| phi[i] * direct[i][j] * phi[j]).sum::<f64>())
        .sum();
    let s = var.sqrt();
    let steps = 100_000;
    let h = 24.0 * s / steps as f64;
    let (mut m1, mut m2) = (0.0, 0.0);
    for k in 0..=steps {
        let a = mu - 12.0 * s + k as f64 * h;
        let c = if k == 0 || k == steps {
            1.0
        } else if k % 2 == 1 {
            4.0
        } else {
            2.0
        };
        let z = (a - mu) / s;
        let g = c * (-0.5 * z * z).exp() / (s * (2.0 * std::f64::consts::PI).sqrt());
        let p = 1.0 / (1.0 + (-a).exp());
        m1 += g * p;
        m2 += g * p * p;
    }
    let (m1, m2) = (m1 * h / 3.0, m2 * h / 3.0);
    assert!(
        (posterior.mean() - m1).abs() < 1e-6,
        "{} against {m1}",
        posterior.mean()
    );
    assert!(
        (posterior.variance() - (m2 - m1 * m1)).abs() < 1e-6,
        "{} against {}",
        posterior.variance(),
        m2 - m1 * m1
    );
}

#[test]
fn the_evidence_precision_is_a_fixed_point_of_mackays_update() {
    let data = planted(80, 5, 2);
    let model = BayesLogisticParams::default().fit(&data).unwrap();
    let lambda = model.prior_precision();
    assert!(
        lambda > PRECISION_RANGE.0 && lambda < PRECISION_RANGE.1,
        "{lambda}"
    );
    let sigma = covariance(&model);
    let gamma: f64 = (1..model.dim()).map(|j| 1.0 - lambda * sigma[j][j]).sum();
    let norm: f64 = model.mode()[1..].iter().map(|v| v * v).sum();
    assert!(
        (gamma / norm / lambda - 1.0).abs() < 1e-3,
        "{} against {lambda}",
        gamma / norm
    );
}

#[test]
fn thompson_draws_have_the_posteriors_mean_and_covariance() {
    let data = planted(40, 2, 3);
    let model = BayesLogisticParams::default()
        .prior_precision(PriorPrecision::Fixed(1.0))
        .fit(&data)
        .unwrap();
    let mut rng = ChaCha12Rng::seed_from_u64(9);
    let draws = 40_000;
    let dim = model.dim();
    let mut mean = vec![0.0; dim];
    let mut second = vec![vec![0.0; dim]; dim];
    for _ in 0..draws {
        let w = model.draw_weights(&mut rng);
        for i in 0..dim {
            mean[i] += w[i] / draws as f64;
            for j in 0..dim {
                second[i][j] += w[i] * w[j] / draws as f64;
            }
        }
    }
    let sigma = covariance(&model);
    for i in 0..dim {
        let se = (sigma[i][i] / draws as f64).sqrt();
        assert!((mean[i] - model.mode()[i]).abs() < 5.0 * se, "mean {i}");
        for j in 0..dim {
            let c = second[i][j] - mean[i] * mean[j];
            let scale = (sigma[i][i] * sigma[j][j]).sqrt();
            assert!(
                (c - sigma[i][j]).abs() < 0.03 * scale,
                "covariance [{i}][{j}]: {c} against {}",
                sigma[i][j]
            );
        }
    }
}

#[test]
fn sparse_data_give_finite_posteriors() {
    // All successes, a constant column, more features than points.
    let mut data = Dataset::new(12);
    for i in 0..5 {
        let x: Vec<f64> = (0..12)
            .map(|j| if j == 3 { 7.0 } else { (i * j) as f64 * 0.1 })
            .collect();
        data.push(&x, 1.0, 0.0).unwrap();
    }
    let model = BayesLogisticParams::default().fit(&data).unwrap();
    assert!(!model.active_features().contains(&3));
    let p = model.posterior(&[0.5; 12]);
    assert!(p.alpha.is_finite() && p.beta.is_finite() && p.alpha > 0.0 && p.beta > 0.0);
    assert!(p.mean() > 0.5, "all successes: {}", p.mean());
    // One point, and no successes at all.
    let mut one = Dataset::new(4);
    one.push(&[1.0, 2.0, 3.0, 4.0], 0.0, 1.0).unwrap();
    let model = BayesLogisticParams::default().fit(&one).unwrap();
    assert!(model.active_features().is_empty());
    let p = model.posterior(&[0.0; 4]);
    assert!(p.mean() < 0.5 && p.alpha > 0.0 && p.beta > 0.0);
    assert_eq!(model.posteriors_active(&[]).len(), 1);
}

#[test]
fn an_added_trial_moves_the_mode_near_the_refit_at_the_same_prior() {
    let data = planted(120, 3, 4);
    let lambda = 2.0;
    let params = BayesLogisticParams::default().prior_precision(PriorPrecision::Fixed(lambda));
    let mut head = Dataset::new(3);
    for i in 0..100 {
        head.push(data.row(i), data.successes[i], data.failures[i])
            .unwrap();
    }
    let mut model = params.fit(&head).unwrap();
    for i in 100..120 {
        model
            .add(data.row(i), data.successes[i], data.failures[i])
            .unwrap();
    }
    // The exact mode on all 120 points under the same standardisation and prior.
    let design = model.design();
    let exact = design
        .mode(
            &vec![0.0; model.dim()],
            &precisions(model.dim(), lambda),
            MAX_NEWTON_ITER,
        )
        .unwrap();
    for (a, b) in model.mode().iter().zip(&exact.weights) {
        assert!(
            (a - b).abs() < 1e-3,
            "{:?} against {:?}",
            model.mode(),
            exact.weights
        );
    }
}

#[test]
fn a_saved_model_reads_back_with_the_same_posteriors() {
    let data = planted(30, 3, 5);
    let mut model = BayesLogisticParams::default()
        .fit(&data)
        .unwrap()
        .with_channels(vec!["depth".into()]);
    model.add(&[0.1, 2.0, 3.0], 1.0, 0.0).unwrap();
    let text = serde_json::to_string(&model).unwrap();
    let back: BayesLogistic = serde_json::from_str(&text).unwrap();
    let query = [0.5, 1.0, 2.0, -1.0, 3.0, 4.0];
    assert_eq!(model.posteriors(&query), back.posteriors(&query));
    assert_eq!(back.channels(), ["depth"]);
    assert_eq!(serde_json::to_string(&back).unwrap(), text);
    let other = text.replace("afford-bayes-logistic/1", "afford-smoothed-beta/1");
    assert!(serde_json::from_str::<BayesLogistic>(&other).is_err());
}
