//! Statistics across seeds, as rliable recommends: mean, interquartile mean, seeded percentile-bootstrap intervals, probability of improvement.
//!
//! Every interval is a percentile bootstrap over seeds: the seeds are resampled with
//! replacement, the statistic is recomputed on each resample, and the interval is the central
//! `confidence` share of those values (linear interpolation between order statistics, as
//! numpy's default `percentile`). The resampling RNG is seeded from the caller's seed, so the
//! same data give the same interval on any machine and thread count.

use rand::rngs::ChaCha12Rng;
use rand::{RngExt, SeedableRng};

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
    /// resampling the pairs, and its two-sided bootstrap p-value: twice the smaller share of
    /// resampled means on either side of zero (zero included on both sides), at most 1. Pairs
    /// that never differ give the interval [0, 0] and p = 1; fewer than two pairs give a NaN p
    /// (never separated).
    pub fn difference(&self, xs: &[f64], ys: &[f64]) -> (Estimate, f64) {
        let differences: Vec<f64> = xs.iter().zip(ys).map(|(x, y)| x - y).collect();
        let (value, resampled) = self.values(differences.len(), |indices| {
            indices.iter().map(|&i| differences[i]).sum::<f64>() / indices.len() as f64
        });
        let share = |keep: fn(&f64) -> bool| {
            resampled.iter().filter(|d| keep(d)).count() as f64 / resampled.len() as f64
        };
        // One pair has no spread to resample: its difference is no evidence either way.
        let p = if differences.len() < 2 {
            f64::NAN
        } else {
            (2.0 * share(|d| *d <= 0.0).min(share(|d| *d >= 0.0))).min(1.0)
        };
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
        assert_eq!(p, 0.0);
        // Identical entries: [0, 0] and p = 1, never separated.
        let (e, p) = BOOT.difference(&ys, &ys);
        assert_eq!((e.value, e.low, e.high, p), (0.0, 0.0, 0.0, 1.0));
        // Differences of both signs around zero: a wide interval and a large p.
        let mixed = [0.2, 0.1, 0.4, 0.3, 0.6, 0.7, 0.6, 0.9];
        let (e, p) = BOOT.difference(&mixed, &ys);
        assert!(e.low < 0.0 && e.high > 0.0 && p > 0.5, "{e:?} {p}");
        assert!(BOOT.difference(&[], &[]).1.is_nan());
        // One pair (one seed): no p-value, so it never separates (a regression: it gave p = 0).
        assert!(BOOT.difference(&[0.9], &[0.1]).1.is_nan());
    }

    #[test]
    fn quantiles_interpolate() {
        let sorted = [0.0, 1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile_sorted(&sorted, 0.5), 2.0);
        assert_eq!(quantile_sorted(&sorted, 0.125), 0.5);
        assert_eq!(quantile_sorted(&sorted, 1.0), 4.0);
    }
}
