//! Noise-aware choice (the paper's Fig. 8, "the best grasping point taking into account the
//! control error"): score a candidate by the posterior expected where the hand really lands.
//!
//! The hand aims at the point under the chosen pixel plus Gaussian noise of σ metres on the
//! table plane. The success probability of *choosing* pixel c is then the posterior averaged
//! over that noise, `p̄(c) = E_ε[p(c + ε)]`. It is estimated on a fixed, equally weighted set of
//! [`RINGS`] × [`SPOKES`] offsets: rings at the mid-quantiles of the Rayleigh distribution of
//! the noise's radius (scaled so that the set's covariance is exactly σ²I), spokes evenly
//! spaced, every other ring turned by half a spoke. No point has more weight than another —
//! a rule with a heavy centre node (a 3-point Gauss–Hermite product gives the aimed pixel 44 %)
//! would keep a peak much narrower than σ looking good — and no random draw is involved, so
//! the score adds no noise to the choice. The world maps each offset in metres to a pixel
//! through its camera and the depth under the candidate; the explorer snaps landing pixels to
//! the candidates' grid and offsets that land on the same pixel share one posterior
//! ([`crate::explorer::noisy_posteriors`]).
//!
//! The offsets' posteriors form a mixture of Betas; it is summarised by the Beta with the
//! mixture's mean and variance (moment matching), so every strategy — including Thompson's
//! samples and Bayes-UCB's quantiles — works on it unchanged. Its mean is the noise-averaged
//! success probability; its variance also counts the spread of p over the noise. When σ = 0,
//! or when every offset lands on the candidate's own pixel, the candidate's own posterior is
//! used as it is, so the choice is identical to the plain one.

use afford_learner::Posterior;

/// Rings of the noise offsets.
pub const RINGS: usize = 4;
/// Offsets per ring.
pub const SPOKES: usize = 8;

/// The noise offsets in units of σ (each with weight `1 / (RINGS · SPOKES)`).
pub fn offsets() -> Vec<[f64; 2]> {
    // Mid-quantiles of the Rayleigh radius: F(r) = 1 − exp(−r²/2).
    let radii: Vec<f64> = (0..RINGS)
        .map(|i| {
            let q = (i as f64 + 0.5) / RINGS as f64;
            (-2.0 * (1.0 - q).ln()).sqrt()
        })
        .collect();
    // E[r²] of a 2-D standard normal is 2; rescale so the set matches it exactly.
    let mean_sq = radii.iter().map(|r| r * r).sum::<f64>() / RINGS as f64;
    let scale = (2.0 / mean_sq).sqrt();
    radii
        .iter()
        .enumerate()
        .flat_map(|(i, &r)| {
            let turn = if i % 2 == 0 { 0.0 } else { 0.5 };
            (0..SPOKES).map(move |j| {
                let angle = std::f64::consts::TAU * (j as f64 + turn) / SPOKES as f64;
                [scale * r * angle.cos(), scale * r * angle.sin()]
            })
        })
        .collect()
}

/// The Beta with the mean and variance of the equally weighted mixture of `components`.
pub fn moment_matched(components: &[Posterior]) -> Posterior {
    let k = components.len().max(1) as f64;
    let mean: f64 = components.iter().map(Posterior::mean).sum::<f64>() / k;
    let second: f64 = components
        .iter()
        .map(|p| p.variance() + p.mean() * p.mean())
        .sum::<f64>()
        / k;
    let var = (second - mean * mean).max(f64::MIN_POSITIVE);
    // For any distribution on [0, 1], var ≤ mean(1 − mean); a mixture of Betas with positive
    // shapes stays strictly below it, so the total concentration is positive. The floors only
    // guard rounding.
    let concentration = (mean * (1.0 - mean) / var - 1.0).max(1e-9);
    let mean = mean.clamp(1e-12, 1.0 - 1e-12);
    Posterior::new(mean * concentration, (1.0 - mean) * concentration)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_have_the_moments_of_a_standard_normal() {
        let o = offsets();
        let k = o.len() as f64;
        let mean = |f: &dyn Fn(&[f64; 2]) -> f64| o.iter().map(f).sum::<f64>() / k;
        assert_eq!(o.len(), RINGS * SPOKES);
        assert!(mean(&|p| p[0]).abs() < 1e-12 && mean(&|p| p[1]).abs() < 1e-12);
        assert!((mean(&|p| p[0] * p[0]) - 1.0).abs() < 1e-12);
        assert!((mean(&|p| p[1] * p[1]) - 1.0).abs() < 1e-12);
        assert!(mean(&|p| p[0] * p[1]).abs() < 1e-12);
    }

    #[test]
    fn mixture_of_one_is_itself_and_mixture_is_wider() {
        let p = Posterior::new(3.0, 5.0);
        let same = moment_matched(&[p, p]);
        assert!((same.alpha - 3.0).abs() < 1e-9 && (same.beta - 5.0).abs() < 1e-9);
        let q = Posterior::new(5.0, 3.0);
        let mix = moment_matched(&[p, q]);
        assert!((mix.mean() - 0.5).abs() < 1e-12);
        assert!(mix.variance() > p.variance());
    }
}
