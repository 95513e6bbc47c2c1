//! Noise-aware choice (the paper's Fig. 8, "the best grasping point taking into account the
//! control error"): score a candidate by the posterior expected where the hand really lands.
//!
//! The hand aims at the point under the chosen pixel plus Gaussian noise of σ metres on the
//! table plane. The success probability of *choosing* pixel c is then the posterior averaged
//! over that noise, `p̄(c) = E_ε[p(c + ε)]`. It is estimated with a fixed 3×3 Gauss–Hermite
//! rule for the 2-D normal (nodes 0, ±√3 σ per axis, weights 2/3, 1/6, 1/6; exact for
//! polynomials up to degree 5 in each axis): no random draws, so it adds no noise to the
//! choice and costs nine posteriors per candidate, fewer where nodes fall on the same pixel.
//! The world maps each offset in metres to a pixel through its camera and the depth under the
//! candidate, so the same σ covers fewer pixels on far parts of the table.
//!
//! The nine posteriors form a mixture of Betas; it is summarised by the Beta with the
//! mixture's mean and variance (moment matching), so every strategy — including Thompson's
//! samples and Bayes-UCB's quantiles — works on it unchanged. Its mean is exactly the
//! noise-averaged success probability; its variance also counts the spread of p over the
//! noise. When σ = 0, or when every node lands on the candidate's own pixel, the candidate's
//! own posterior is used as it is, so the choice is identical to the plain one.

use afford_learner::Posterior;

/// The 2-D Gauss–Hermite nodes (in units of σ) and weights of the noise average.
pub fn quadrature() -> [([f64; 2], f64); 9] {
    let a = 3f64.sqrt();
    let axis = [(0.0, 2.0 / 3.0), (-a, 1.0 / 6.0), (a, 1.0 / 6.0)];
    let mut nodes = [([0.0; 2], 0.0); 9];
    for (i, &(x, wx)) in axis.iter().enumerate() {
        for (j, &(y, wy)) in axis.iter().enumerate() {
            nodes[3 * i + j] = ([x, y], wx * wy);
        }
    }
    nodes
}

/// The Beta with the mean and variance of the mixture `Σ w_k Beta(α_k, β_k)` (weights summing
/// to 1).
pub fn moment_matched(components: &[(Posterior, f64)]) -> Posterior {
    let mean: f64 = components.iter().map(|(p, w)| w * p.mean()).sum();
    let second: f64 = components
        .iter()
        .map(|(p, w)| w * (p.variance() + p.mean() * p.mean()))
        .sum();
    let var = (second - mean * mean).max(f64::MIN_POSITIVE);
    // For any distribution on [0, 1], var ≤ mean(1 − mean); a mixture of Betas with positive
    // shapes stays strictly below it, so the total concentration is positive. The floor only
    // guards rounding.
    let concentration = (mean * (1.0 - mean) / var - 1.0).max(1e-9);
    let mean = mean.clamp(1e-12, 1.0 - 1e-12);
    Posterior::new(mean * concentration, (1.0 - mean) * concentration)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quadrature_has_the_moments_of_a_standard_normal() {
        let q = quadrature();
        let sum: f64 = q.iter().map(|(_, w)| w).sum();
        let var_x: f64 = q.iter().map(|(n, w)| w * n[0] * n[0]).sum();
        let kurt_y: f64 = q.iter().map(|(n, w)| w * n[1].powi(4)).sum();
        let cross: f64 = q.iter().map(|(n, w)| w * n[0] * n[1]).sum();
        assert!((sum - 1.0).abs() < 1e-15);
        assert!((var_x - 1.0).abs() < 1e-14);
        assert!((kurt_y - 3.0).abs() < 1e-13);
        assert!(cross.abs() < 1e-15);
    }

    #[test]
    fn mixture_of_one_is_itself_and_mixture_is_wider() {
        let p = Posterior::new(3.0, 5.0);
        let same = moment_matched(&[(p, 0.5), (p, 0.5)]);
        assert!((same.alpha - 3.0).abs() < 1e-9 && (same.beta - 5.0).abs() < 1e-9);
        let q = Posterior::new(5.0, 3.0);
        let mix = moment_matched(&[(p, 0.5), (q, 0.5)]);
        assert!((mix.mean() - 0.5).abs() < 1e-12);
        assert!(mix.variance() > p.variance());
    }
}
