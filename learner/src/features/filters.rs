//! The bank's 1-D convolution kernels and the 151 filters as sums of separable terms
//! (docs/design.md#the-151-filters).

/// Radii are `ceil(4σ + |m|)`; products such as `σ_1·√(1/2)` are exactly 1 in exact arithmetic
/// but may land a rounding error above it, which would add a tap. This slack absorbs that error.
const RADIUS_SLACK: f64 = 1e-9;

/// The skews `s` of the anisotropic filters, in the order of `skew{j}`.
pub const SKEWS: [f64; 6] = [0.25, 1.0 / 3.0, 0.5, 2.0, 3.0, 4.0];

/// The number of scales `σ_k`, k = 0..7.
pub const NUM_SCALES: usize = 8;

/// The number of Sobel orientations `θ_j = jπ/5`.
const NUM_ORIENTATIONS: usize = 5;

/// A sampled 1-D kernel with taps `t = -R..R` (odd length, centre in the middle).
#[derive(Debug, Clone, PartialEq)]
pub struct Kernel1d {
    /// The taps, `taps[R + t]` for `t = -R..R`.
    pub taps: Vec<f64>,
}

impl Kernel1d {
    /// Kernel from explicit taps (odd length), with zero taps trimmed in pairs from both ends so
    /// that, for example, the identity `[0, 1, 0]` becomes `[1]`.
    fn from_taps(taps: &[f64]) -> Self {
        let mut lo = 0;
        let mut hi = taps.len();
        while hi - lo > 1 && taps[lo] == 0.0 && taps[hi - 1] == 0.0 {
            lo += 1;
            hi -= 1;
        }
        Self {
            taps: taps[lo..hi].to_vec(),
        }
    }

    /// The radius R.
    pub fn radius(&self) -> usize {
        self.taps.len() / 2
    }

    /// Sum of the taps.
    pub fn sum(&self) -> f64 {
        self.taps.iter().sum()
    }

    /// The kernel multiplied by `factor`.
    fn scaled(&self, factor: f64) -> Self {
        Self {
            taps: self.taps.iter().map(|&v| v * factor).collect(),
        }
    }

    /// Gaussian of `sigma` centred at `shift`: radius `ceil(4σ + |m|)`, normalised to sum 1.
    pub fn gaussian(sigma: f64, shift: f64) -> Self {
        let radius = (4.0 * sigma + shift.abs() - RADIUS_SLACK).ceil().max(0.0) as i64;
        let taps: Vec<f64> = (-radius..=radius)
            .map(|t| {
                let d = t as f64 - shift;
                (-(d * d) / (2.0 * sigma * sigma)).exp()
            })
            .collect();
        let total: f64 = taps.iter().sum();
        Self {
            taps: taps.into_iter().map(|v| v / total).collect(),
        }
    }

    /// Second derivative of the Gaussian of `sigma`: `((t² − σ²)/σ⁴) g[t]`, made sum-zero by
    /// subtracting `(Σh) g`, then scaled so that the parabola `t²` gives exactly 2.
    pub fn second_derivative(sigma: f64) -> Self {
        let g = Self::gaussian(sigma, 0.0);
        let radius = g.radius() as f64;
        let s2 = sigma * sigma;
        let tap = |i: usize| i as f64 - radius;
        let mut h: Vec<f64> = g
            .taps
            .iter()
            .enumerate()
            .map(|(i, &gi)| (tap(i) * tap(i) - s2) / (s2 * s2) * gi)
            .collect();
        let total: f64 = h.iter().sum();
        for (hi, &gi) in h.iter_mut().zip(&g.taps) {
            *hi -= total * gi;
        }
        let half_moment: f64 = 0.5
            * h.iter()
                .enumerate()
                .map(|(i, &hi)| tap(i) * tap(i) * hi)
                .sum::<f64>();
        Self {
            taps: h.into_iter().map(|v| v / half_moment).collect(),
        }
    }
}

/// One separable term of a filter: `kx` along x (columns) times `ky` along y (rows).
#[derive(Debug, Clone, PartialEq)]
pub struct SeparableTerm {
    /// The kernel along x.
    pub kx: Kernel1d,
    /// The kernel along y.
    pub ky: Kernel1d,
}

/// One filter of the bank: its name and the separable terms whose sum it is.
#[derive(Debug, Clone, PartialEq)]
pub struct FilterSpec {
    /// The filter's name (the descriptor column name).
    pub name: String,
    /// The terms; the filter is their sum.
    pub terms: Vec<SeparableTerm>,
}

/// The scale `σ_k = 2^(k/2) · W/160` for an image `width` pixels wide.
pub fn scale(k: usize, width: usize) -> f64 {
    2f64.powf(k as f64 / 2.0) * width as f64 / 160.0
}

/// How a filter's kernels are sampled: the bank's own taps one pixel apart, or a coarse twin
/// for an image already blurred by `g(blur)` whose taps lie `spacing` pixels apart. A coarse
/// Gaussian of σ has `σ' = √(σ² − blur²)/spacing` (so that, blurred, it is σ again) and
/// shift `m/spacing`; a coarse second derivative is scaled by `1/spacing²`, so that a parabola
/// in image pixels still gives 2. Filters with a Gaussian narrower than `finest` pixels, and
/// the Sobel and Laplace stencils, have no coarse twin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Sampling {
    /// Pixels between taps.
    pub(super) spacing: f64,
    /// σ of the blur the image carries, pixels.
    pub(super) blur: f64,
    /// The narrowest σ (pixels) sampled this way.
    pub(super) finest: f64,
}

impl Sampling {
    /// The bank's own kernels.
    pub(super) const EXACT: Sampling = Sampling {
        spacing: 1.0,
        blur: 0.0,
        finest: 0.0,
    };

    /// Whether this is the bank's own sampling, the only one of the stencils (Sobel, Laplace).
    fn is_exact(&self) -> bool {
        *self == Self::EXACT
    }

    /// The σ of a Gaussian of `sigma` image pixels in this sampling, if it has one.
    fn sigma(&self, sigma: f64) -> Option<f64> {
        if self.is_exact() {
            Some(sigma)
        } else {
            (sigma >= self.finest)
                .then(|| (sigma * sigma - self.blur * self.blur).sqrt() / self.spacing)
        }
    }

    /// The Gaussian of `sigma` image pixels shifted by `shift` in this sampling (a division by
    /// the exact sampling's spacing of 1 changes no bit).
    fn gaussian(&self, sigma: f64, shift: f64) -> Option<Kernel1d> {
        Some(Kernel1d::gaussian(self.sigma(sigma)?, shift / self.spacing))
    }

    /// The second derivative of the Gaussian of `sigma` image pixels in this sampling (its
    /// scaling by 1 in the exact sampling changes no bit).
    fn second_derivative(&self, sigma: f64) -> Option<Kernel1d> {
        let h = Kernel1d::second_derivative(self.sigma(sigma)?);
        Some(h.scaled(1.0 / (self.spacing * self.spacing)))
    }
}

fn single(name: String, kx: Option<Kernel1d>, ky: Option<Kernel1d>) -> Option<FilterSpec> {
    Some(FilterSpec {
        name,
        terms: vec![SeparableTerm { kx: kx?, ky: ky? }],
    })
}

/// `cx²·h(sx) along x · g(sy) along y + cy²·g(sx) along x · h(sy) along y`; the squared
/// factors are carried by the y kernels so that the x kernels stay shared with other filters.
fn laplacian_of_gaussian(name: String, sx: f64, sy: f64, at: Sampling) -> Option<FilterSpec> {
    Some(FilterSpec {
        name,
        terms: vec![
            SeparableTerm {
                kx: at.second_derivative(sx)?,
                ky: at.gaussian(sy, 0.0)?.scaled(sx * sx),
            },
            SeparableTerm {
                kx: at.gaussian(sx, 0.0)?,
                ky: at.second_derivative(sy)?.scaled(sy * sy),
            },
        ],
    })
}

/// The discrete Laplacian `[[0,1,0],[1,-4,1],[0,1,0]]` with taps `spacing` apart.
fn discrete_laplacian(name: String, spacing: usize) -> FilterSpec {
    let mut second = vec![0.0; 2 * spacing + 1];
    second[0] = 1.0;
    second[spacing] = -2.0;
    second[2 * spacing] = 1.0;
    let second = Kernel1d::from_taps(&second);
    let identity = Kernel1d::from_taps(&[1.0]);
    FilterSpec {
        name,
        terms: vec![
            SeparableTerm {
                kx: second.clone(),
                ky: identity.clone(),
            },
            SeparableTerm {
                kx: identity,
                ky: second,
            },
        ],
    }
}

/// The 151 filters for an image `width` pixels wide, in descriptor order
/// (docs/design.md#the-151-filters).
pub fn filter_specs(width: usize) -> Vec<FilterSpec> {
    filter_specs_at(width, Sampling::EXACT)
        .into_iter()
        .flatten()
        .collect()
}

/// The 151 filters in `at`'s sampling, `None` where a filter has no such twin.
pub(super) fn filter_specs_at(width: usize, at: Sampling) -> Vec<Option<FilterSpec>> {
    let sigmas: Vec<f64> = (0..NUM_SCALES).map(|k| scale(k, width)).collect();
    let g = |s: f64| at.gaussian(s, 0.0);
    let mut specs = Vec::with_capacity(super::NUM_FEATURES);
    for (k, &s) in sigmas.iter().enumerate() {
        specs.push(single(format!("gauss_s{k}"), g(s), g(s)));
    }
    for side in ["top", "bottom", "left", "right"] {
        for (k, &s) in sigmas.iter().enumerate() {
            let name = format!("gauss_{side}_s{k}");
            let shifted = |m: f64| at.gaussian(s, m);
            specs.push(match side {
                "top" => single(name, g(s), shifted(-s)),
                "bottom" => single(name, g(s), shifted(s)),
                "left" => single(name, shifted(-s), g(s)),
                _ => single(name, shifted(s), g(s)),
            });
        }
    }
    for (k, &s) in sigmas.iter().enumerate() {
        specs.push(laplacian_of_gaussian(format!("log_s{k}"), s, s, at));
    }
    for (k, &s) in sigmas.iter().enumerate() {
        for (j, skew) in SKEWS.iter().enumerate() {
            specs.push(single(
                format!("agauss_s{k}_skew{j}"),
                g(s),
                g(s * skew.sqrt()),
            ));
        }
    }
    for (k, &s) in sigmas.iter().enumerate() {
        for (j, skew) in SKEWS.iter().enumerate() {
            specs.push(laplacian_of_gaussian(
                format!("alog_s{k}_skew{j}"),
                s,
                s * skew.sqrt(),
                at,
            ));
        }
    }
    let derivative = Kernel1d::from_taps(&[-1.0, 0.0, 1.0]);
    let smoothing = Kernel1d::from_taps(&[1.0, 2.0, 1.0]);
    for j in 0..NUM_ORIENTATIONS {
        let theta = j as f64 * std::f64::consts::PI / NUM_ORIENTATIONS as f64;
        specs.push(at.is_exact().then(|| FilterSpec {
            name: format!("sobel_o{j}"),
            terms: vec![
                SeparableTerm {
                    kx: derivative.clone(),
                    ky: smoothing.scaled(theta.cos()),
                },
                SeparableTerm {
                    kx: smoothing.clone(),
                    ky: derivative.scaled(theta.sin()),
                },
            ],
        }));
    }
    for spacing in [1, 2] {
        let name = format!("laplace_{spacing}");
        specs.push(at.is_exact().then(|| discrete_laplacian(name, spacing)));
    }
    specs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_radius_and_sum() {
        let g = Kernel1d::gaussian(1.0, -1.0);
        assert_eq!(g.radius(), 5);
        assert!((g.sum() - 1.0).abs() < 1e-15);
        // σ_1·√(1/2) is 1 in exact arithmetic: radius 4, not 5.
        let s = scale(1, 160) * 0.5f64.sqrt();
        assert_eq!(Kernel1d::gaussian(s, 0.0).radius(), 4);
    }

    #[test]
    fn second_derivative_normalisation() {
        let h = Kernel1d::second_derivative(2.5);
        let r = h.radius() as f64;
        let moment: f64 = h
            .taps
            .iter()
            .enumerate()
            .map(|(i, &v)| (i as f64 - r).powi(2) * v)
            .sum();
        assert!(h.sum().abs() < 1e-14);
        assert!((moment - 2.0).abs() < 1e-12);
    }

    #[test]
    fn identity_is_trimmed() {
        assert_eq!(
            Kernel1d::from_taps(&[0.0, 0.0, 1.0, 0.0, 0.0]).taps,
            vec![1.0]
        );
        assert_eq!(Kernel1d::from_taps(&[1.0, 0.0, -2.0, 0.0, 1.0]).radius(), 2);
    }
}
