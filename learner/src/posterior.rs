//! The Beta posterior of grasp success at one point: moments, quantiles, seeded samples.

use rand::Rng;
use rand_distr::Distribution;
use serde::{Deserialize, Serialize};
use statrs::distribution::{Beta as StatrsBeta, Continuous, ContinuousCDF};

/// A Beta(α, β) distribution over the success probability p at one point.
///
/// Both shapes are positive: the model's posterior is the prior plus non-negative kernel-weighted
/// counts, so `α ≥ α0 > 0` and `β ≥ β0 > 0` always hold.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Posterior {
    /// First shape: prior successes plus kernel-weighted observed successes.
    pub alpha: f64,
    /// Second shape: prior failures plus kernel-weighted observed failures.
    pub beta: f64,
}

impl Posterior {
    /// The posterior Beta(alpha, beta); both shapes must be positive and finite.
    pub fn new(alpha: f64, beta: f64) -> Self {
        debug_assert!(alpha > 0.0 && beta > 0.0, "Beta shapes must be positive");
        Self { alpha, beta }
    }

    /// Mean `α/(α+β)`: the predicted success probability.
    pub fn mean(&self) -> f64 {
        self.alpha / (self.alpha + self.beta)
    }

    /// Variance `αβ/((α+β)²(α+β+1))`: the model's uncertainty about p.
    pub fn variance(&self) -> f64 {
        let t = self.alpha + self.beta;
        self.alpha * self.beta / (t * t * (t + 1.0))
    }

    /// Standard deviation, the square root of [`Posterior::variance`].
    pub fn std(&self) -> f64 {
        self.variance().sqrt()
    }

    /// The `q`-quantile of Beta(α, β), `q` clamped to [0, 1].
    pub fn quantile(&self, q: f64) -> f64 {
        let q = q.clamp(0.0, 1.0);
        match StatrsBeta::new(self.alpha, self.beta) {
            Ok(dist) => dist.inverse_cdf(q),
            Err(_) => self.mean(),
        }
    }

    /// The density of Beta(α, β) at `p` (0 outside [0, 1]).
    pub fn density(&self, p: f64) -> f64 {
        match StatrsBeta::new(self.alpha, self.beta) {
            Ok(dist) if (0.0..=1.0).contains(&p) => dist.pdf(p),
            _ => 0.0,
        }
    }

    /// One draw of p from Beta(α, β), using `rng`.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        match rand_distr::Beta::new(self.alpha, self.beta) {
            Ok(dist) => dist.sample(rng),
            Err(_) => self.mean(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn moments_of_beta_2_3() {
        let p = Posterior::new(2.0, 3.0);
        assert!((p.mean() - 0.4).abs() < 1e-15);
        assert!((p.variance() - 6.0 / (25.0 * 6.0)).abs() < 1e-15);
    }

    #[test]
    fn quantiles_of_uniform_are_identity() {
        let p = Posterior::new(1.0, 1.0);
        for q in [0.05, 0.25, 0.5, 0.9] {
            assert!((p.quantile(q) - q).abs() < 1e-9, "q = {q}");
        }
    }

    #[test]
    fn quantile_inverts_known_cdf() {
        // Beta(2, 1) has cdf x^2, so its q-quantile is sqrt(q).
        let p = Posterior::new(2.0, 1.0);
        assert!((p.quantile(0.81) - 0.9).abs() < 1e-9);
    }

    #[test]
    fn density_of_beta_2_1_is_2p() {
        let p = Posterior::new(2.0, 1.0);
        assert!((p.density(0.3) - 0.6).abs() < 1e-12);
        assert_eq!(p.density(1.5), 0.0);
    }

    #[test]
    fn samples_average_to_the_mean() {
        let p = Posterior::new(3.0, 7.0);
        let mut rng = rand::rngs::ChaCha12Rng::seed_from_u64(7);
        let n = 20_000;
        let m: f64 = (0..n).map(|_| p.sample(&mut rng)).sum::<f64>() / n as f64;
        assert!((m - 0.3).abs() < 0.01, "sample mean {m}");
    }
}
