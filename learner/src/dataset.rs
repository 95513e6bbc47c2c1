//! Training data of the learner: the Beta prior, the dataset of counted trials, z-scoring.

use serde::{Deserialize, Serialize};

use crate::error::{LearnerError, Result, check_finite, check_len};

/// The prior Beta(α0, β0) every posterior starts from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Prior {
    /// Prior pseudo-successes α0 > 0.
    pub alpha: f64,
    /// Prior pseudo-failures β0 > 0.
    pub beta: f64,
}

impl Default for Prior {
    /// The uniform prior Beta(1, 1).
    fn default() -> Self {
        Self {
            alpha: 1.0,
            beta: 1.0,
        }
    }
}

impl Prior {
    /// The prior Beta(alpha, beta), checked.
    pub fn new(alpha: f64, beta: f64) -> Result<Self> {
        let prior = Self { alpha, beta };
        prior.check()?;
        Ok(prior)
    }

    /// Both shapes must be positive and finite.
    pub fn check(&self) -> Result<()> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if ok(self.alpha) && ok(self.beta) {
            Ok(())
        } else {
            Err(LearnerError::BadPrior {
                alpha: self.alpha,
                beta: self.beta,
            })
        }
    }
}

/// n points in R^d, each with its (possibly fractional) success and failure counts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Dataset {
    /// Number of features per point.
    pub d: usize,
    /// Features, row-major n×d.
    pub x: Vec<f64>,
    /// Successes S_i ≥ 0 per point.
    pub successes: Vec<f64>,
    /// Failures U_i ≥ 0 per point.
    pub failures: Vec<f64>,
}

impl Dataset {
    /// An empty dataset of `d` features per point.
    pub fn new(d: usize) -> Self {
        Self {
            d,
            x: Vec::new(),
            successes: Vec::new(),
            failures: Vec::new(),
        }
    }

    /// A dataset from its parts, checked.
    pub fn from_parts(
        d: usize,
        x: Vec<f64>,
        successes: Vec<f64>,
        failures: Vec<f64>,
    ) -> Result<Self> {
        let data = Self {
            d,
            x,
            successes,
            failures,
        };
        data.check()?;
        Ok(data)
    }

    /// Appends one point with its counts, after checking them (length d, finite, counts ≥ 0).
    pub fn push(&mut self, x: &[f64], successes: f64, failures: f64) -> Result<()> {
        if self.d == 0 {
            return Err(LearnerError::NoFeatures);
        }
        check_len("feature row", x, self.d)?;
        check_finite("feature", x)?;
        let row = self.n();
        check_count("successes", row, successes)?;
        check_count("failures", row, failures)?;
        self.x.extend_from_slice(x);
        self.successes.push(successes);
        self.failures.push(failures);
        Ok(())
    }

    /// Number of points.
    pub fn n(&self) -> usize {
        self.successes.len()
    }

    /// The features of point `i` (panics if `i >= n`, like slice indexing).
    pub fn row(&self, i: usize) -> &[f64] {
        &self.x[i * self.d..(i + 1) * self.d]
    }

    /// The points at `rows`, in that order (panics on an index ≥ n, like slice indexing).
    pub fn subset(&self, rows: &[usize]) -> Dataset {
        Dataset {
            d: self.d,
            x: rows
                .iter()
                .flat_map(|&i| self.row(i).iter().copied())
                .collect(),
            successes: rows.iter().map(|&i| self.successes[i]).collect(),
            failures: rows.iter().map(|&i| self.failures[i]).collect(),
        }
    }

    /// Trials N_i = S_i + U_i of point `i`.
    pub fn trials(&self, i: usize) -> f64 {
        self.successes[i] + self.failures[i]
    }

    /// Checks the whole dataset: d ≥ 1, consistent lengths, finite features, counts finite ≥ 0.
    pub fn check(&self) -> Result<()> {
        if self.d == 0 {
            return Err(LearnerError::NoFeatures);
        }
        let n = self.successes.len();
        check_len("failures", &self.failures, n)?;
        check_len("features (n·d)", &self.x, n * self.d)?;
        check_finite("feature", &self.x)?;
        for (row, (&s, &u)) in self.successes.iter().zip(&self.failures).enumerate() {
            check_count("successes", row, s)?;
            check_count("failures", row, u)?;
        }
        Ok(())
    }

    /// Population mean and variance of every feature (zeros for an empty dataset).
    pub fn feature_moments(&self) -> (Vec<f64>, Vec<f64>) {
        moments(&self.x, self.d)
    }
}

fn check_count(what: &'static str, row: usize, value: f64) -> Result<()> {
    if !(value.is_finite() && value.abs() <= crate::error::MAX_MAGNITUDE) {
        return Err(LearnerError::NotFinite {
            what,
            index: row,
            value,
        });
    }
    if value < 0.0 {
        return Err(LearnerError::NegativeCount { what, row, value });
    }
    Ok(())
}

/// Population mean and variance per column of the row-major `rows` (d columns), two-pass.
fn moments(rows: &[f64], d: usize) -> (Vec<f64>, Vec<f64>) {
    let n = rows.len().checked_div(d).unwrap_or(0);
    let mut mean = vec![0.0; d];
    let mut var = vec![0.0; d];
    if n == 0 {
        return (mean, var);
    }
    for row in rows.chunks_exact(d) {
        for (m, &v) in mean.iter_mut().zip(row) {
            *m += v;
        }
    }
    for m in &mut mean {
        *m /= n as f64;
    }
    for row in rows.chunks_exact(d) {
        for ((s, &m), &v) in var.iter_mut().zip(&mean).zip(row) {
            *s += (v - m) * (v - m);
        }
    }
    for s in &mut var {
        *s /= n as f64;
    }
    (mean, var)
}

/// Per-feature z-scoring `(x - mean) / std` with the population standard deviation; a feature
/// with zero spread maps to 0 (it carries no information, and its weight is pinned at 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Standardizer {
    /// Per-feature mean.
    pub mean: Vec<f64>,
    /// Per-feature population standard deviation.
    pub std: Vec<f64>,
}

impl Standardizer {
    /// Fits the means and standard deviations of `data`'s features.
    pub fn fit(data: &Dataset) -> Self {
        Self::fit_rows(&data.x, data.d)
    }

    /// Fits the means and standard deviations of row-major `rows` with `d` columns.
    pub fn fit_rows(rows: &[f64], d: usize) -> Self {
        let (mean, var) = moments(rows, d);
        Self {
            mean,
            std: var.into_iter().map(f64::sqrt).collect(),
        }
    }

    /// Number of features.
    pub fn d(&self) -> usize {
        self.mean.len()
    }

    /// The z-scores of one raw row (length d).
    pub fn apply(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .zip(self.mean.iter().zip(&self.std))
            .map(|(&v, (&m, &s))| if s > 0.0 { (v - m) / s } else { 0.0 })
            .collect()
    }

    /// A copy of `data` with every row z-scored.
    pub fn apply_dataset(&self, data: &Dataset) -> Dataset {
        let x = data
            .x
            .chunks_exact(data.d.max(1))
            .flat_map(|row| self.apply(row))
            .collect();
        Dataset {
            d: data.d,
            x,
            successes: data.successes.clone(),
            failures: data.failures.clone(),
        }
    }

    /// Checks length agreement, finite values and non-negative spreads.
    pub fn check(&self, d: usize) -> Result<()> {
        check_len("standardizer mean", &self.mean, d)?;
        check_len("standardizer std", &self.std, d)?;
        check_finite("standardizer mean", &self.mean)?;
        check_finite("standardizer std", &self.std)?;
        if let Some(index) = self.std.iter().position(|&s| s < 0.0) {
            return Err(LearnerError::BadParameter {
                name: "standardizer std",
                problem: format!("entry {index} is negative"),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn push_rejects_bad_rows() {
        let mut data = Dataset::new(2);
        assert!(data.push(&[1.0], 1.0, 0.0).is_err());
        assert!(data.push(&[1.0, f64::NAN], 1.0, 0.0).is_err());
        assert!(data.push(&[1.0, 2.0], -1.0, 0.0).is_err());
        assert!(data.push(&[1.0, 2.0], 1.0, f64::INFINITY).is_err());
        assert!(data.push(&[1.0, 2.0], 0.5, 2.0).is_ok());
        assert_eq!(data.n(), 1);
        assert_eq!(data.row(0), &[1.0, 2.0]);
    }

    #[test]
    fn standardizer_uses_population_std_and_zeroes_constant_features() {
        let rows = [1.0, 5.0, 3.0, 5.0];
        let z = Standardizer::fit_rows(&rows, 2);
        assert_eq!(z.mean, vec![2.0, 5.0]);
        assert_eq!(z.std, vec![1.0, 0.0]);
        assert_eq!(z.apply(&[4.0, 7.0]), vec![2.0, 0.0]);
    }

    #[test]
    fn prior_must_be_positive() {
        assert!(Prior::new(0.0, 1.0).is_err());
        assert!(Prior::new(1.0, f64::NAN).is_err());
        assert!(Prior::default().check().is_ok());
    }
}
