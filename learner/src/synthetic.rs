//! Seeded synthetic datasets: the three-relevant-features benchmark and the paper's sinus.

use rand::rngs::ChaCha12Rng;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;

use crate::dataset::Dataset;

/// The relevant features `(a, b, c) = (0, ⌊d/3⌋, ⌊2d/3⌋)` of [`three_feature`].
pub fn relevant_features(d: usize) -> [usize; 3] {
    [0, d / 3, 2 * d / 3]
}

/// The success probability of [`three_feature`] at `x`:
/// `logistic(1.5 sin(1.5 x_a) + x_b + 0.8 (1 − x_c²))`.
pub fn three_feature_probability(x: &[f64]) -> f64 {
    let [a, b, c] = relevant_features(x.len());
    let z = 1.5 * (1.5 * x[a]).sin() + x[b] + 0.8 * (1.0 - x[c] * x[c]);
    1.0 / (1.0 + (-z).exp())
}

/// n points with `x ~ N(0, I_d)` and one Bernoulli trial each with
/// [`three_feature_probability`]: only three of d features matter.
pub fn three_feature(n: usize, d: usize, seed: u64) -> Dataset {
    let mut rng = ChaCha12Rng::seed_from_u64(seed);
    let mut data = Dataset::new(d);
    for _ in 0..n {
        let x: Vec<f64> = (0..d).map(|_| rng.sample(StandardNormal)).collect();
        let success = rng.random::<f64>() < three_feature_probability(&x);
        data.x.extend_from_slice(&x);
        data.successes.push(if success { 1.0 } else { 0.0 });
        data.failures.push(if success { 0.0 } else { 1.0 });
    }
    data
}

/// The paper's Fig. 3 probability `p(x) = 0.5 + 0.4 sin(2x)`.
pub fn sinus_probability(x: f64) -> f64 {
    0.5 + 0.4 * (2.0 * x).sin()
}

/// n points with x uniform on [-1, 3] and one Bernoulli trial each with
/// [`sinus_probability`] (the paper's Fig. 3).
pub fn sinus(n: usize, seed: u64) -> Dataset {
    let mut rng = ChaCha12Rng::seed_from_u64(seed);
    let mut data = Dataset::new(1);
    for _ in 0..n {
        let x: f64 = rng.random_range(-1.0..3.0);
        let success = rng.random::<f64>() < sinus_probability(x);
        data.x.push(x);
        data.successes.push(if success { 1.0 } else { 0.0 });
        data.failures.push(if success { 0.0 } else { 1.0 });
    }
    data
}
