//! Statistics across seeds, as rliable recommends: mean, interquartile mean, seeded percentile-bootstrap intervals, probability of improvement; the sign-flip test of paired differences and its power.
//!
//! Every interval is a percentile bootstrap over seeds: the seeds are resampled with
//! replacement, the statistic is recomputed on each resample, and the interval is the central
//! `confidence` share of those values (linear interpolation between order statistics, as
//! numpy's default `percentile`). The resampling RNG is seeded from the caller's seed, so the
//! same data give the same interval on any machine and thread count.
//!
//! p-values of paired differences are not the bootstrap's: a percentile bootstrap of n pairs
//! that all differ in one direction never crosses zero, whatever n, so its p-value is 0 even at
//! n = 2. They come from the sign-flip permutation test ([`sign_flip_p`]), exact up to
//! [`EXACT_SIGN_FLIP_PAIRS`] pairs, whose smallest attainable p ([`smallest_sign_flip_p`]) says
//! honestly how little a few seeds can show.

use afford_seeds::Seed;
use rand::rngs::ChaCha12Rng;
use rand::{RngExt, SeedableRng};

use super::config::AnalysisConfig;

/// Up to this many pairs the sign-flip test enumerates all 2^n sign patterns.
pub const EXACT_SIGN_FLIP_PAIRS: usize = 16;

/// Sign patterns the sign-flip test draws beyond [`EXACT_SIGN_FLIP_PAIRS`] pairs.
pub const SIGN_FLIP_DRAWS: usize = 20_000;

/// Relative tolerance (of Σ|d|) under which a pattern's |Σ ± d| ties with the observed one:
/// sums of the same numbers with other signs round differently, and a tie must count.
const TIE_TOLERANCE: f64 = 1e-9;

/// The two-sided sign-flip permutation p-value of the mean of paired `differences`: under "no
/// difference" each pair's difference is as likely to have the other sign, so p is the share
/// of sign patterns whose |mean| is at least the observed |mean| (the identity pattern counts;
/// ties within [`TIE_TOLERANCE`]). Up to [`EXACT_SIGN_FLIP_PAIRS`] pairs every one of the 2^n
/// patterns is enumerated; beyond, [`SIGN_FLIP_DRAWS`] patterns are drawn from `seed`'s
/// ChaCha12 stream and p = (1 + hits) / (1 + draws). NaN for no pairs; 1 when every
/// difference is zero.
pub fn sign_flip_p(differences: &[f64], seed: Seed) -> f64 {
    let n = differences.len();
    if n == 0 {
        return f64::NAN;
    }
    let scale: f64 = differences.iter().map(|d| d.abs()).sum();
    if !scale.is_finite() {
        return f64::NAN;
    }
    if scale == 0.0 {
        return 1.0;
    }
    let observed = differences.iter().sum::<f64>().abs() - TIE_TOLERANCE * scale;
    if n <= EXACT_SIGN_FLIP_PAIRS {
        // A pattern and its negation have the same |sum|: enumerate those with the last sign
        // kept, 2^(n−1) of them, and the share is the same.
        let half = 1u32 << (n - 1);
        let hits = (0..half)
            .filter(|&mask| {
                let sum: f64 = differences
                    .iter()
                    .enumerate()
                    .map(|(i, &d)| if mask >> i & 1 == 1 { -d } else { d })
                    .sum();
                sum.abs() >= observed
            })
            .count();
        return hits as f64 / f64::from(half);
    }
    let mut rng = seed.rng();
    let mut bits = vec![0u64; n.div_ceil(64)];
    let hits = (0..SIGN_FLIP_DRAWS)
        .filter(|_| {
            for word in bits.iter_mut() {
                *word = rng.random::<u64>();
            }
            let sum: f64 = differences
                .iter()
                .enumerate()
                .map(|(i, &d)| {
                    if bits[i / 64] >> (i % 64) & 1 == 1 {
                        -d
                    } else {
                        d
                    }
                })
                .sum();
            sum.abs() >= observed
        })
        .count();
    (1 + hits) as f64 / (1 + SIGN_FLIP_DRAWS) as f64
}

/// The smallest p-value [`sign_flip_p`] can give with `n` pairs: 2/2^n when it enumerates
/// (only the identity and its negation reach the observed |mean|), 1/(1 + draws) when it draws
/// patterns; NaN for none.
pub fn smallest_sign_flip_p(n: usize) -> f64 {
    match n {
        0 => f64::NAN,
        n if n <= EXACT_SIGN_FLIP_PAIRS => 2.0 / (1u64 << n) as f64,
        _ => 1.0 / (1 + SIGN_FLIP_DRAWS) as f64,
    }
}

/// The fewest pairs whose smallest sign-flip p is at most `level` (none when no count is: a
/// level below 1/(1 + draws)).
pub fn pairs_for_level(level: f64) -> Option<usize> {
    (1..=EXACT_SIGN_FLIP_PAIRS + 1).find(|&n| smallest_sign_flip_p(n) <= level)
}

/// The standard normal quantile of `p` in (0, 1) (Acklam's rational approximation, relative
/// error below 1.2e-9; ±∞ at 0 and 1, NaN outside).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    const LOW: f64 = 0.02425;
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    match p {
        p if p.is_nan() || !(0.0..=1.0).contains(&p) => f64::NAN,
        0.0 => f64::NEG_INFINITY,
        1.0 => f64::INFINITY,
        p if p < LOW => tail((-2.0 * p.ln()).sqrt()),
        p if p > 1.0 - LOW => -tail((-2.0 * (1.0 - p).ln()).sqrt()),
        p => {
            let q = p - 0.5;
            let r = q * q;
            (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
                / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
        }
    }
}

/// The sample standard deviation (n − 1 in the denominator; NaN for fewer than two values).
pub fn standard_deviation(xs: &[f64]) -> f64 {
    if xs.len() < 2 {
        return f64::NAN;
    }
    let m = mean(xs);
    (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (xs.len() - 1) as f64).sqrt()
}

/// The power of a paired comparison by the normal approximation: with paired differences of
/// standard deviation `sd`, a two-sided test at `level` has probability `power` of separating
/// a true mean difference δ from n pairs when δ ≥ (z(1 − level/2) + z(power)) · sd / √n.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Power {
    /// The two-sided level (Holm's first, strictest threshold: α / K).
    pub level: f64,
    /// The probability of separating a difference of the size asked about (0.8).
    pub power: f64,
}

impl Power {
    /// z(1 − level/2) + z(power).
    fn z(&self) -> f64 {
        normal_quantile(1.0 - self.level / 2.0) + normal_quantile(self.power)
    }

    /// The smallest mean difference `n` pairs of spread `sd` separate: z · sd / √n.
    pub fn detectable(&self, sd: f64, n: usize) -> f64 {
        self.z() * sd / (n as f64).sqrt()
    }

    /// The pairs needed to separate a mean difference `delta` at spread `sd`:
    /// ⌈(z · sd / δ)²⌉, and at least the fewest pairs whose smallest sign-flip p reaches the
    /// level ([`pairs_for_level`]); none when the level is out of the test's reach or the
    /// inputs are not finite.
    pub fn pairs_needed(&self, sd: f64, delta: f64) -> Option<u64> {
        let normal = (self.z() * sd / delta).powi(2).ceil();
        let floor = pairs_for_level(self.level)? as f64;
        let n = normal.max(floor).max(2.0);
        (n.is_finite() && n < u64::MAX as f64).then_some(n as u64)
    }
}

/// A point estimate with its confidence interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// The statistic on the data themselves.
    pub value: f64,
    /// Lower end of the interval.
    pub low: f64,
    /// Upper end of the interval.
    pub high: f64,
}

/// How bootstrap intervals are drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bootstrap {
    /// Number of resamples.
    pub resamples: usize,
    /// Coverage of the interval, in (0, 1) (0.95 for a 95% interval).
    pub confidence: f64,
    /// Seed of the resampling RNG.
    pub seed: u64,
}

/// The key of the sign-flip test's branch under a bootstrap's seed (`"signflip"` in ASCII):
/// its draws are the bootstrap's cell's, apart from the resamples.
const SIGN_FLIP_BRANCH: u64 = u64::from_be_bytes(*b"signflip");

/// The arithmetic mean (NaN for no data).
pub fn mean(xs: &[f64]) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    xs.iter().sum::<f64>() / xs.len() as f64
}

/// The interquartile mean: the mean of the values left after removing the lowest and the
/// highest `floor(n / 4)` (scipy's `trim_mean(x, 0.25)`, which rliable uses). Equals the mean
/// for fewer than four values.
pub fn iqm(xs: &[f64]) -> f64 {
    let mut sorted = xs.to_vec();
    sorted.sort_by(f64::total_cmp);
    let cut = sorted.len() / 4;
    mean(&sorted[cut..sorted.len() - cut])
}

/// The probability that a run of X beats the run of Y on the same seed, over paired values:
/// the share of pairs with `x > y`, ties counting one half (rliable's convention).
pub fn probability_of_improvement(xs: &[f64], ys: &[f64]) -> f64 {
    let scores: Vec<f64> = xs
        .iter()
        .zip(ys)
        .map(|(x, y)| match x.total_cmp(y) {
            std::cmp::Ordering::Greater => 1.0,
            std::cmp::Ordering::Equal => 0.5,
            std::cmp::Ordering::Less => 0.0,
        })
        .collect();
    mean(&scores)
}

/// The `q`-quantile (q in [0, 1]) of sorted values by linear interpolation between order
/// statistics.
fn quantile_sorted(sorted: &[f64], q: f64) -> f64 {
    let position = q * (sorted.len() - 1) as f64;
    let below = position.floor() as usize;
    let above = position.ceil() as usize;
    let weight = position - below as f64;
    sorted[below] + weight * (sorted[above] - sorted[below])
}

impl Bootstrap {
    /// `statistic` on `xs` with its percentile-bootstrap interval over the values of `xs`.
    pub fn estimate(&self, xs: &[f64], statistic: impl Fn(&[f64]) -> f64) -> Estimate {
        self.resampled(xs.len(), |indices| {
            let sample: Vec<f64> = indices.iter().map(|&i| xs[i]).collect();
            statistic(&sample)
        })
    }

    /// The probability of improvement of `xs` over `ys` (paired by index), with its interval
    /// from resampling the pairs.
    pub fn improvement(&self, xs: &[f64], ys: &[f64]) -> Estimate {
        let n = xs.len().min(ys.len());
        self.resampled(n, |indices| {
            let x: Vec<f64> = indices.iter().map(|&i| xs[i]).collect();
            let y: Vec<f64> = indices.iter().map(|&i| ys[i]).collect();
            probability_of_improvement(&x, &y)
        })
    }

    /// The mean paired difference `xs − ys` (paired by index) with its interval from
    /// resampling the pairs, and its two-sided sign-flip p-value ([`sign_flip_p`]), whose
    /// patterns are drawn (beyond [`EXACT_SIGN_FLIP_PAIRS`] pairs) from a branch of this
    /// bootstrap's seed. Pairs that never differ give the interval [0, 0] and p = 1; one pair
    /// gives p = 1 (its two patterns tie), so it never separates.
    pub fn difference(&self, xs: &[f64], ys: &[f64]) -> (Estimate, f64) {
        let differences: Vec<f64> = xs.iter().zip(ys).map(|(x, y)| x - y).collect();
        let (value, resampled) = self.values(differences.len(), |indices| {
            indices.iter().map(|&i| differences[i]).sum::<f64>() / indices.len() as f64
        });
        let p = sign_flip_p(&differences, Seed::new(self.seed).branch(SIGN_FLIP_BRANCH));
        (self.interval(value, &resampled), p)
    }

    /// Evaluates `statistic` on the identity resample (the data) and on `resamples` seeded
    /// resamples of `n` indices; NaN everywhere for no data.
    fn resampled(&self, n: usize, statistic: impl Fn(&[usize]) -> f64) -> Estimate {
        let (value, resampled) = self.values(n, statistic);
        self.interval(value, &resampled)
    }

    /// `statistic` on the data and, sorted, on every resample (none for no data, with a NaN
    /// value). Resample `k` draws the same indices for every caller with the same seed and `n`,
    /// so statistics of two entries on the same seeds are paired resample by resample.
    fn values(&self, n: usize, statistic: impl Fn(&[usize]) -> f64) -> (f64, Vec<f64>) {
        if n == 0 {
            return (f64::NAN, Vec::new());
        }
        let identity: Vec<usize> = (0..n).collect();
        let value = statistic(&identity);
        let mut rng = ChaCha12Rng::seed_from_u64(self.seed);
        let mut indices = vec![0; n];
        let mut values: Vec<f64> = (0..self.resamples.max(1))
            .map(|_| {
                for i in indices.iter_mut() {
                    *i = rng.random_range(0..n);
                }
                statistic(&indices)
            })
            .collect();
        values.sort_by(f64::total_cmp);
        (value, values)
    }

    /// The percentile interval of sorted resampled values around `value` (NaN for none).
    fn interval(&self, value: f64, sorted: &[f64]) -> Estimate {
        if sorted.is_empty() {
            return Estimate {
                value,
                low: f64::NAN,
                high: f64::NAN,
            };
        }
        let tail = (1.0 - self.confidence) / 2.0;
        Estimate {
            value,
            low: quantile_sorted(sorted, tail),
            high: quantile_sorted(sorted, 1.0 - tail),
        }
    }
}

/// The bootstrap of `metric` at checkpoint `trials`, seeded from the analysis seed, the metric
/// and the checkpoint alone: never from an entry's name, so every entry's interval of a cell
/// draws the same resample indices (paired by construction), an entry renamed keeps its
/// intervals, and a cell's interval does not depend on which other entries or metrics are
/// present.
pub(super) fn bootstrap_for(analysis: &AnalysisConfig, metric: &str, trials: u64) -> Bootstrap {
    let key = format!("{}\u{1f}{trials}\u{1f}{metric}", analysis.bootstrap_seed);
    Bootstrap {
        resamples: analysis.bootstrap_resamples as usize,
        confidence: analysis.confidence,
        seed: Seed::labelled(&key).value(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BOOT: Bootstrap = Bootstrap {
        resamples: 2000,
        confidence: 0.95,
        seed: 7,
    };

    #[test]
    fn constant_data_give_a_zero_width_interval() {
        for statistic in [mean as fn(&[f64]) -> f64, iqm] {
            let e = BOOT.estimate(&[0.4; 8], statistic);
            assert_eq!((e.low, e.high), (e.value, e.value));
            assert!((e.value - 0.4).abs() < 1e-15);
        }
        let e = BOOT.estimate(&[2.0], mean);
        assert_eq!((e.value, e.low, e.high), (2.0, 2.0, 2.0));
    }

    #[test]
    fn iqm_of_known_vectors() {
        // n = 8: drop two from each end.
        assert_eq!(iqm(&[8.0, 1.0, 2.0, 7.0, 3.0, 4.0, 6.0, 5.0]), 4.5);
        // n = 5: drop one from each end.
        assert_eq!(iqm(&[100.0, 1.0, 2.0, 3.0, -50.0]), 2.0);
        // n < 4: the mean.
        assert_eq!(iqm(&[1.0, 2.0, 6.0]), 3.0);
        assert!(iqm(&[]).is_nan());
    }

    #[test]
    fn dominated_pairs_give_certain_improvement() {
        let better = [0.5, 0.6, 0.7, 0.8];
        let worse = [0.1, 0.2, 0.3, 0.4];
        assert_eq!(probability_of_improvement(&better, &worse), 1.0);
        assert_eq!(probability_of_improvement(&worse, &better), 0.0);
        assert_eq!(probability_of_improvement(&better, &better), 0.5);
        let e = BOOT.improvement(&better, &worse);
        assert_eq!((e.value, e.low, e.high), (1.0, 1.0, 1.0));
    }

    #[test]
    fn interval_brackets_the_mean_and_matches_the_normal_approximation() {
        // 0..100: mean 49.5, standard error sqrt(var/n) = 2.886; the 95% interval of the mean
        // is about ±1.96·2.886 = ±5.66.
        let xs: Vec<f64> = (0..100).map(f64::from).collect();
        let e = BOOT.estimate(&xs, mean);
        assert_eq!(e.value, 49.5);
        assert!(e.low < 49.5 && e.high > 49.5);
        let half = (e.high - e.low) / 2.0;
        assert!((half - 5.66).abs() < 0.6, "half width {half}");
    }

    #[test]
    fn intervals_are_seeded() {
        let xs: Vec<f64> = (0..20).map(|i| f64::from(i * i % 17) / 17.0).collect();
        assert_eq!(BOOT.estimate(&xs, mean), BOOT.estimate(&xs, mean));
        let other = Bootstrap { seed: 8, ..BOOT };
        assert_ne!(BOOT.estimate(&xs, mean), other.estimate(&xs, mean));
    }

    #[test]
    fn paired_differences_have_intervals_and_p_values() {
        let ys = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8];
        let xs = ys.map(|y| y + 0.1);
        let (e, p) = BOOT.difference(&xs, &ys);
        assert!((e.value - 0.1).abs() < 1e-12 && (e.low - 0.1).abs() < 1e-12);
        // Eight pairs of one sign: the sign-flip floor 2/2^8, not the bootstrap's 0.
        assert_eq!(p, 2.0 / 256.0);
        // Identical entries: [0, 0] and p = 1, never separated.
        let (e, p) = BOOT.difference(&ys, &ys);
        assert_eq!((e.value, e.low, e.high, p), (0.0, 0.0, 0.0, 1.0));
        // Differences of both signs around zero: a wide interval and a large p.
        let mixed = [0.2, 0.1, 0.4, 0.3, 0.6, 0.7, 0.6, 0.9];
        let (e, p) = BOOT.difference(&mixed, &ys);
        assert!(e.low < 0.0 && e.high > 0.0 && p > 0.5, "{e:?} {p}");
        assert!(BOOT.difference(&[], &[]).1.is_nan());
        // One pair (one seed): p = 1, so it never separates (a regression: it gave p = 0).
        assert_eq!(BOOT.difference(&[0.9], &[0.1]).1, 1.0);
    }

    const SEED: Seed = Seed::new(11);

    #[test]
    fn sign_flip_p_at_two_pairs_by_hand() {
        // (+,+) 0.4, (−,+) 0.2, (+,−) −0.2, (−,−) −0.4: two of four reach |0.4|.
        assert_eq!(sign_flip_p(&[0.1, 0.3], SEED), 0.5);
        // The bootstrap gave p = 0 here (every resample of two positive pairs is positive).
        assert_eq!(sign_flip_p(&[0.02, 0.05], SEED), 0.5);
        // Observed 0: every pattern reaches it.
        assert_eq!(sign_flip_p(&[0.1, -0.1], SEED), 1.0);
        assert_eq!(sign_flip_p(&[0.0, 0.0], SEED), 1.0);
        assert_eq!(smallest_sign_flip_p(2), 0.5);
    }

    #[test]
    fn sign_flip_p_at_three_pairs_by_hand() {
        // Sums +++ 0.7, −++ 0.5, +−+ 0.3, ++− −0.1, −−+ 0.1, −+− −0.3, +−− −0.5, −−− −0.7:
        // 2 of 8 reach |0.7|.
        assert_eq!(sign_flip_p(&[0.1, 0.2, 0.4], SEED), 0.25);
        // Sums +++ 0.4, −++ −0.2, +−+ 0, ++− 0.6, −−+ −0.6, −+− 0, +−− 0.2, −−− −0.4:
        // 4 of 8 reach |0.4|.
        assert_eq!(sign_flip_p(&[0.3, 0.2, -0.1], SEED), 0.5);
        // Sums +++ 0.2, −++ −0.4, +−+ 0, ++− 0.6, −−+ −0.6, −+− 0, +−− 0.4, −−− −0.2: 6 of 8
        // reach |0.2|, two of them by a tie that rounding alone would break (0.3 + 0.1 − 0.2
        // is 0.19999999999999998 in one order).
        assert_eq!(sign_flip_p(&[0.3, 0.1, -0.2], SEED), 0.75);
        assert_eq!(smallest_sign_flip_p(3), 0.25);
    }

    #[test]
    fn sign_flip_p_at_eight_pairs_by_hand() {
        // Equal magnitudes, 7 positive and 1 negative: a pattern's sum is 8 − 2m (in units of
        // 0.01) with m its negative terms, and |8 − 2m| ≥ 6 for m ∈ {0, 1, 7, 8}: C(8,0) +
        // C(8,1) + C(8,7) + C(8,8) = 18 of 256.
        let mut d = [0.01; 8];
        d[3] = -0.01;
        assert_eq!(sign_flip_p(&d, SEED), 18.0 / 256.0);
        // 6 positive, 2 negative: |8 − 2m| ≥ 4 for m ≤ 2 or m ≥ 6: 1 + 8 + 28 + 28 + 8 + 1 = 74.
        d[5] = -0.01;
        assert_eq!(sign_flip_p(&d, SEED), 74.0 / 256.0);
        // One large and seven small of one sign: only the identity and its negation reach 1.5,
        // the floor 2/2^8.
        let d = [0.8, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1];
        assert_eq!(sign_flip_p(&d, SEED), 2.0 / 256.0);
        assert_eq!(smallest_sign_flip_p(8), 2.0 / 256.0);
        assert!(sign_flip_p(&[], SEED).is_nan());
    }

    #[test]
    fn sign_flip_p_beyond_enumeration_is_a_seeded_draw_near_the_exact_share() {
        // 17 equal magnitudes, 12 positive: |17 − 2m| ≥ 7 for m ≤ 5 or m ≥ 12; exact share
        // 2 · Σ_{m ≤ 5} C(17, m) / 2^17.
        let choose = |n: u64, k: u64| (0..k).fold(1u64, |c, i| c * (n - i) / (i + 1));
        let exact = 2.0 * (0..=5).map(|m| choose(17, m)).sum::<u64>() as f64 / 131_072.0;
        let d: Vec<f64> = (0..17).map(|i| if i < 12 { 0.01 } else { -0.01 }).collect();
        let p = sign_flip_p(&d, SEED);
        // Standard error of the share of 20,000 draws: sqrt(p(1 − p)/20000) < 0.0035.
        assert!((p - exact).abs() < 0.011, "{p} against {exact}");
        assert_eq!(p, sign_flip_p(&d, SEED));
        assert_ne!(p, sign_flip_p(&d, Seed::new(12)));
        // One sign: the identity alone (and a rare draw of it).
        let p = sign_flip_p(&[0.01; 20], SEED);
        assert!(p <= 3.0 / 20_001.0, "{p}");
        assert_eq!(smallest_sign_flip_p(20), 1.0 / 20_001.0);
    }

    #[test]
    fn power_follows_the_normal_approximation() {
        assert!((normal_quantile(0.975) - 1.959_963_985).abs() < 1e-8);
        assert!((normal_quantile(0.8) - 0.841_621_234).abs() < 1e-8);
        assert!((normal_quantile(1e-4) + 3.719_016_485).abs() < 1e-7);
        assert_eq!(normal_quantile(0.5), 0.0);
        let power = Power {
            level: 0.05,
            power: 0.8,
        };
        // (1.95996 + 0.84162) · 0.1 / √8 = 0.09905.
        assert!((power.detectable(0.1, 8) - 0.099_051).abs() < 1e-5);
        // ⌈(2.80158 · 0.1 / 0.02)²⌉ = ⌈196.22⌉.
        assert_eq!(power.pairs_needed(0.1, 0.02), Some(197));
        // A tiny spread still needs the pairs whose sign-flip floor reaches the level: 2/2^6.
        assert_eq!(power.pairs_needed(1e-6, 0.02), Some(6));
        assert_eq!(pairs_for_level(0.05), Some(6));
        assert_eq!(pairs_for_level(0.05 / 42.0), Some(11));
        assert_eq!(pairs_for_level(1e-6), None);
        assert!((standard_deviation(&[1.0, 2.0, 3.0, 4.0]) - 1.290_994_449).abs() < 1e-9);
        assert!(standard_deviation(&[1.0]).is_nan());
    }

    #[test]
    fn quantiles_interpolate() {
        let sorted = [0.0, 1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile_sorted(&sorted, 0.5), 2.0);
        assert_eq!(quantile_sorted(&sorted, 0.125), 0.5);
        assert_eq!(quantile_sorted(&sorted, 1.0), 4.0);
    }
}
