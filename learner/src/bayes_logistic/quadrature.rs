//! The predictive moments of a logistic-normal success probability: `E[σ(a)]` and `E[σ(a)²]`
//! for `a ~ N(μ, s²)`, by quadrature accurate to about 1e-9 at every spread.
//!
//! Gauss–Hermite rules converge fast while the sigmoid's poles (at `a = ±iπ`) stay far from
//! the real axis in the rule's variable, that is for small `s`; for wide logits the
//! integrand `σ(a) N(a; μ, s²)` is integrated in `a` itself, by Gauss–Legendre panels no wider
//! than the sigmoid's own scale over `|a| ≤ 40`, and the Gaussian mass beyond +40 (where
//! σ = 1 within 5e-18) added exactly.

use std::sync::OnceLock;

use statrs::function::erf::erfc;

/// Nodes of the Gauss–Hermite rule used for `s ≤ HERMITE_SPREAD`.
const HERMITE_NODES: usize = 64;
/// The widest logit spread integrated by the Hermite rule (its error there is below 1e-9).
const HERMITE_SPREAD: f64 = 2.0;
/// Beyond ±this logit the sigmoid is 0 or 1 to within 5e-18.
const LOGIT_EDGE: f64 = 40.0;
/// Panel width of the Gauss–Legendre rule, in logit units.
const PANEL: f64 = 1.0;

/// Nodes and weights of the 8-point Gauss–Legendre rule on [−1, 1].
const LEGENDRE: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
];

/// The logistic function, without overflow for any finite argument.
pub fn sigmoid(a: f64) -> f64 {
    if a >= 0.0 {
        1.0 / (1.0 + (-a).exp())
    } else {
        let e = a.exp();
        e / (1.0 + e)
    }
}

/// `(E[σ(a)], E[σ(a)²])` for `a ~ N(mu, s²)`.
pub fn logistic_normal_moments(mu: f64, s: f64) -> (f64, f64) {
    if s <= 0.0 {
        let p = sigmoid(mu);
        return (p, p * p);
    }
    if s <= HERMITE_SPREAD {
        let rule = hermite_rule();
        let (mut m1, mut m2) = (0.0, 0.0);
        let scale = std::f64::consts::SQRT_2 * s;
        for &(x, w) in rule {
            let p = sigmoid(mu + scale * x);
            m1 += w * p;
            m2 += w * p * p;
        }
        let norm = std::f64::consts::PI.sqrt();
        return (m1 / norm, m2 / norm);
    }
    let low = (mu - 9.0 * s).max(-LOGIT_EDGE);
    let high = (mu + 9.0 * s).min(LOGIT_EDGE);
    let tail = 0.5 * erfc((LOGIT_EDGE - mu) / (s * std::f64::consts::SQRT_2));
    if low >= high {
        return (tail, tail);
    }
    let panels = ((high - low) / PANEL).ceil().max(1.0) as usize;
    let width = (high - low) / panels as f64;
    let density = 1.0 / (s * (2.0 * std::f64::consts::PI).sqrt());
    let (mut m1, mut m2) = (0.0, 0.0);
    for k in 0..panels {
        let centre = low + (k as f64 + 0.5) * width;
        for &(x, w) in &LEGENDRE {
            let a = centre + 0.5 * width * x;
            let z = (a - mu) / s;
            let g = w * 0.5 * width * density * (-0.5 * z * z).exp();
            let p = sigmoid(a);
            m1 += g * p;
            m2 += g * p * p;
        }
    }
    (m1 + tail, m2 + tail)
}

/// The Gauss–Hermite rule (nodes x, weights w with `Σ w f(x) ≈ ∫ e^{−x²} f(x) dx`), computed
/// once by Newton's method on the orthonormal Hermite recurrence.
fn hermite_rule() -> &'static [(f64, f64)] {
    static RULE: OnceLock<Vec<(f64, f64)>> = OnceLock::new();
    RULE.get_or_init(|| gauss_hermite(HERMITE_NODES))
}

fn gauss_hermite(n: usize) -> Vec<(f64, f64)> {
    let pi_m4 = std::f64::consts::PI.powf(-0.25);
    let nf = n as f64;
    let mut nodes = vec![(0.0, 0.0); n];
    let mut z: f64 = 0.0;
    for i in 0..n.div_ceil(2) {
        z = match i {
            0 => (2.0 * nf + 1.0).sqrt() - 1.855_75 * (2.0 * nf + 1.0).powf(-1.0 / 6.0),
            1 => z - 1.14 * nf.powf(0.426) / z,
            2 => 1.86 * z - 0.86 * nodes[0].0,
            3 => 1.91 * z - 0.91 * nodes[1].0,
            _ => 2.0 * z - nodes[i - 2].0,
        };
        let mut derivative = 1.0;
        for _ in 0..100 {
            let (mut p1, mut p2) = (pi_m4, 0.0);
            for j in 0..n {
                let p3 = p2;
                p2 = p1;
                let jf = j as f64;
                p1 = z * (2.0 / (jf + 1.0)).sqrt() * p2 - (jf / (jf + 1.0)).sqrt() * p3;
            }
            derivative = (2.0 * nf).sqrt() * p2;
            let step = p1 / derivative;
            z -= step;
            if step.abs() <= 1e-15 * z.abs().max(1.0) {
                break;
            }
        }
        let weight = 2.0 / (derivative * derivative);
        nodes[i] = (z, weight);
        nodes[n - 1 - i] = (-z, weight);
    }
    nodes
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The moments by a fine composite Simpson rule over μ ± 12 s.
    fn simpson(mu: f64, s: f64) -> (f64, f64) {
        let steps = 200_000;
        let (a, b) = (mu - 12.0 * s, mu + 12.0 * s);
        let h = (b - a) / steps as f64;
        let (mut m1, mut m2) = (0.0, 0.0);
        for k in 0..=steps {
            let x = a + k as f64 * h;
            let c = if k == 0 || k == steps {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let z = (x - mu) / s;
            let g = c * (-0.5 * z * z).exp() / (s * (2.0 * std::f64::consts::PI).sqrt());
            let p = sigmoid(x);
            m1 += g * p;
            m2 += g * p * p;
        }
        (m1 * h / 3.0, m2 * h / 3.0)
    }

    #[test]
    fn the_hermite_rule_integrates_polynomials_and_the_gaussian_mass() {
        let rule = gauss_hermite(HERMITE_NODES);
        let pi = std::f64::consts::PI;
        let mass: f64 = rule.iter().map(|(_, w)| w).sum();
        assert!((mass - pi.sqrt()).abs() < 1e-13, "{mass}");
        let second: f64 = rule.iter().map(|(x, w)| w * x * x).sum();
        assert!((second - pi.sqrt() / 2.0).abs() < 1e-13, "{second}");
        let fourth: f64 = rule.iter().map(|(x, w)| w * x.powi(4)).sum();
        assert!((fourth - 3.0 * pi.sqrt() / 4.0).abs() < 1e-12, "{fourth}");
    }

    #[test]
    fn moments_match_a_fine_simpson_rule_at_every_spread() {
        for &(mu, s) in &[
            (0.0, 0.1),
            (1.3, 0.7),
            (-2.5, 1.9),
            (0.4, 2.0),
            (0.4, 2.1),
            (3.0, 5.0),
            (-8.0, 12.0),
            (30.0, 20.0),
            (0.0, 60.0),
        ] {
            let (m1, m2) = logistic_normal_moments(mu, s);
            let (r1, r2) = simpson(mu, s);
            assert!(
                (m1 - r1).abs() < 1e-9,
                "mean at ({mu}, {s}): {m1} against {r1}"
            );
            assert!(
                (m2 - r2).abs() < 1e-9,
                "second moment at ({mu}, {s}): {m2} against {r2}"
            );
        }
    }

    #[test]
    fn the_sigmoid_is_finite_at_extreme_logits() {
        assert_eq!(sigmoid(-1e6), 0.0);
        assert_eq!(sigmoid(1e6), 1.0);
        assert_eq!(sigmoid(0.0), 0.5);
    }
}
