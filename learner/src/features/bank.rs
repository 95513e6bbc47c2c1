//! The filter bank's plan for one image size: the distinct x kernels, the filters as terms
//! over them, the reflected border maps, and the orders in which the two paths run their
//! passes. Building it once per image size keeps every per-image call free of set-up work;
//! the map path ([`super::maps`]) and the pixel path ([`super::pixels`]) only read it.

use super::filters::{FilterSpec, Kernel1d, NUM_SCALES, filter_specs};
use super::maps::{Stage, column_jobs_f32, stages};
use super::pixels::{ColumnJob, column_jobs};
use super::scale_groups::{FOLD, ScaleGroups};
use super::turned::Coarse;
use super::{FeatureError, MIN_WIDTH};

/// The sample types of the passes: `f32` for the maps, `f64` for the pixel path.
pub(super) trait Sample:
    Copy
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + 'static
{
    /// Zero.
    const ZERO: Self;
    /// The kernel's taps in this type.
    fn taps(kernel: &PassKernel) -> &[Self];
    /// `self · a + b` with one rounding.
    fn mul_add(self, a: Self, b: Self) -> Self;
}

impl Sample for f32 {
    const ZERO: Self = 0.0;
    fn taps(kernel: &PassKernel) -> &[Self] {
        &kernel.taps32
    }
    fn mul_add(self, a: Self, b: Self) -> Self {
        f32::mul_add(self, a, b)
    }
}

impl Sample for f64 {
    const ZERO: Self = 0.0;
    fn taps(kernel: &PassKernel) -> &[Self] {
        &kernel.taps64
    }
    fn mul_add(self, a: Self, b: Self) -> Self {
        f64::mul_add(self, a, b)
    }
}

/// Two passes at once over the inputs `chunk(r ± t)`, with `folded` the taps for `t = 0..=r`
/// of two symmetric kernels, or (`MIRRORED`) the even and odd halves of a kernel whose mirror
/// image is the second: the sums `X[c+t] + X[c−t]` feed both, or the even half while the
/// differences feed the odd half (then the outputs are `even + odd` and `even − odd`). The one
/// paired inner loop of both paths (f32 maps, f64 pixels).
#[inline(always)]
pub(super) fn folded_pair_chunk<'a, T: Sample, const N: usize, const MIRRORED: bool>(
    folded: [&[T]; 2],
    chunk: impl Fn(usize) -> &'a [T; N],
) -> [[T; N]; 2] {
    let [first, second] = folded;
    let r = first.len() - 1;
    let centre = chunk(r);
    let mut a: [T; N] = std::array::from_fn(|i| first[0] * centre[i]);
    let mut b: [T; N] = std::array::from_fn(|i| second[0] * centre[i]);
    for (t, (&k1, &k2)) in first.iter().zip(second).enumerate().skip(1) {
        let (lo, hi) = (chunk(r - t), chunk(r + t));
        for i in 0..N {
            let sum = hi[i] + lo[i];
            let other = if MIRRORED { hi[i] - lo[i] } else { sum };
            a[i] = k1.mul_add(sum, a[i]);
            b[i] = k2.mul_add(other, b[i]);
        }
    }
    if MIRRORED {
        [
            std::array::from_fn(|i| a[i] + b[i]),
            std::array::from_fn(|i| a[i] - b[i]),
        ]
    } else {
        [a, b]
    }
}

/// A kernel prepared for the passes: `f64` taps for the pixel path, `f32` for the maps.
#[derive(Debug, Clone)]
pub(super) struct PassKernel {
    pub(super) taps64: Vec<f64>,
    pub(super) taps32: Vec<f32>,
    pub(super) symmetric: bool,
}

impl PassKernel {
    fn new(kernel: &Kernel1d) -> Self {
        let taps = &kernel.taps;
        Self {
            taps64: taps.clone(),
            taps32: taps.iter().map(|&v| v as f32).collect(),
            symmetric: taps.iter().eq(taps.iter().rev()),
        }
    }

    /// One chunk of `N` outputs of the pass, accumulated in registers from the inputs
    /// `chunk(t)` under tap `t`; symmetric kernels add the two mirrored inputs before
    /// multiplying. The one inner loop of both paths (f32 maps, f64 pixels).
    #[inline(always)]
    pub(super) fn correlate_chunk<'a, T: Sample, const N: usize>(
        &self,
        chunk: impl Fn(usize) -> &'a [T; N],
    ) -> [T; N] {
        let taps = T::taps(self);
        let last = taps.len() - 1;
        let mut acc = [T::ZERO; N];
        if self.symmetric {
            let r = last / 2;
            let centre = chunk(r);
            for i in 0..N {
                acc[i] = taps[r] * centre[i];
            }
            for (t, &k) in taps[..r].iter().enumerate() {
                let (a, b) = (chunk(t), chunk(last - t));
                for i in 0..N {
                    acc[i] = k.mul_add(a[i] + b[i], acc[i]);
                }
            }
        } else {
            for (t, &k) in taps.iter().enumerate() {
                let a = chunk(t);
                for i in 0..N {
                    acc[i] = k.mul_add(a[i], acc[i]);
                }
            }
        }
        acc
    }

    pub(super) fn radius(&self) -> usize {
        self.taps64.len() / 2
    }
}

/// One separable term: an index into the bank's shared x kernels, and its own y kernel.
#[derive(Debug, Clone)]
pub(super) struct Term {
    pub(super) horizontal: usize,
    pub(super) vertical: PassKernel,
}

/// One filter: its terms and its response to a constant image of value 1.
#[derive(Debug, Clone)]
pub(super) struct Filter {
    pub(super) terms: Vec<Term>,
    pub(super) dc_gain: f64,
}

/// The 151 filters for one image size, with kernels and border index maps precomputed.
#[derive(Debug, Clone)]
pub struct FilterBank {
    pub(super) width: usize,
    pub(super) height: usize,
    pub(super) horizontals: Vec<PassKernel>,
    pub(super) filters: Vec<Filter>,
    /// The largest x radius: padded rows carry this many reflected columns on each side.
    pub(super) hpad: usize,
    /// The largest y radius.
    pub(super) vpad: usize,
    /// Row length of the intermediate images: `width` rounded up to [`FOLD`].
    pub(super) stride: usize,
    /// Source column of padded column `i`, i.e. the reflection of column `i − hpad`.
    pub(super) col_map: Vec<usize>,
    /// Source row of padded row `i`, i.e. the reflection of row `i − vpad`.
    pub(super) row_map: Vec<usize>,
    /// Per scale, the filters computed by folded vertical passes over its two shared x passes.
    pub(super) scale_groups: Vec<ScaleGroups>,
    /// The order of the map path: which x passes to hold at once and what to compute from them.
    pub(super) stages: Vec<Stage>,
    /// The pixel path's x passes, two at a time where two kernels can share their loads.
    pub(super) column_jobs: Vec<ColumnJob>,
    /// The wide filters' coarse twins, for turned patches, finer levels first.
    pub(super) coarse: Vec<Coarse>,
}

/// The filters of `specs` (`None` kept in place) and the distinct x kernels they share, each
/// term naming its x kernel by index.
pub(super) fn build_filters(
    specs: impl Iterator<Item = Option<FilterSpec>>,
) -> (Vec<PassKernel>, Vec<Option<Filter>>) {
    let mut horizontals: Vec<Kernel1d> = Vec::new();
    let filters = specs
        .map(|spec| {
            let spec = spec?;
            let mut dc_gain = 0.0;
            let terms = spec
                .terms
                .iter()
                .map(|term| {
                    dc_gain += term.kx.sum() * term.ky.sum();
                    let horizontal = match horizontals.iter().position(|k| *k == term.kx) {
                        Some(i) => i,
                        None => {
                            horizontals.push(term.kx.clone());
                            horizontals.len() - 1
                        }
                    };
                    Term {
                        horizontal,
                        vertical: PassKernel::new(&term.ky),
                    }
                })
                .collect();
            // Derivative filters sum to zero by construction; drop the rounding residue.
            if dc_gain.abs() < 1e-12 {
                dc_gain = 0.0;
            }
            Some(Filter { terms, dc_gain })
        })
        .collect();
    (horizontals.iter().map(PassKernel::new).collect(), filters)
}

/// The index that `p` reflects to in `0..n` under BORDER_REFLECT_101 applied repeatedly
/// (period `2(n − 1)`).
pub(super) fn reflect101(p: isize, n: usize) -> usize {
    if n == 1 {
        return 0;
    }
    let period = 2 * (n as isize - 1);
    let q = p.rem_euclid(period);
    (if q < n as isize { q } else { period - q }) as usize
}

impl FilterBank {
    /// The bank for `width × height` images; the scales follow `width`
    /// (docs/design.md#scales-and-kernels).
    pub fn new(width: usize, height: usize) -> Result<Self, FeatureError> {
        if width < MIN_WIDTH {
            return Err(FeatureError::TooNarrow { width });
        }
        if height == 0 {
            return Err(FeatureError::NoRows);
        }
        let (horizontals, filters) = build_filters(filter_specs(width).into_iter().map(Some));
        let filters: Vec<Filter> = filters.into_iter().flatten().collect();
        let hpad = horizontals
            .iter()
            .map(PassKernel::radius)
            .max()
            .unwrap_or(0);
        let vpad = filters
            .iter()
            .flat_map(|f| f.terms.iter().map(|t| t.vertical.radius()))
            .max()
            .unwrap_or(0);
        let stride = width.div_ceil(FOLD) * FOLD;
        let col_map = (0..stride + 2 * hpad)
            .map(|i| reflect101(i as isize - hpad as isize, width))
            .collect();
        let row_map = (0..height + 2 * vpad)
            .map(|i| reflect101(i as isize - vpad as isize, height))
            .collect();
        let scale_groups: Vec<ScaleGroups> = (0..NUM_SCALES)
            .map(|k| ScaleGroups::new(&filters, k))
            .collect();
        let mut stages = stages(&filters, &horizontals, &scale_groups);
        let all: Vec<usize> = (0..horizontals.len()).collect();
        let column_jobs = column_jobs(&horizontals, &all);
        for stage in &mut stages {
            stage.x_jobs = column_jobs_f32(&horizontals, &stage.horizontals);
        }
        Ok(Self {
            width,
            height,
            coarse: Coarse::levels(width),
            horizontals,
            filters,
            hpad,
            vpad,
            stride,
            col_map,
            row_map,
            scale_groups,
            stages,
            column_jobs,
        })
    }

    /// The image width this bank was built for.
    pub fn width(&self) -> usize {
        self.width
    }

    /// The image height this bank was built for.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The explicit 2-D kernel of filter `index` as `(width, height, taps)`, taps row-major
    /// (`height` rows of `width`), centred; a sum-of-two-separable filter gives the sum.
    pub fn kernel_2d(&self, index: usize) -> Result<(usize, usize, Vec<f64>), FeatureError> {
        let filter = self
            .filters
            .get(index)
            .ok_or(FeatureError::UnknownFeature { index })?;
        let rx = filter
            .terms
            .iter()
            .map(|t| self.horizontals[t.horizontal].radius())
            .max()
            .unwrap_or(0);
        let ry = filter
            .terms
            .iter()
            .map(|t| t.vertical.radius())
            .max()
            .unwrap_or(0);
        let (kw, kh) = (2 * rx + 1, 2 * ry + 1);
        let mut taps = vec![0.0; kw * kh];
        for term in &filter.terms {
            let kx = &self.horizontals[term.horizontal].taps64;
            let ky = &term.vertical.taps64;
            let (ox, oy) = (rx - kx.len() / 2, ry - ky.len() / 2);
            for (i, &y) in ky.iter().enumerate() {
                for (j, &x) in kx.iter().enumerate() {
                    taps[(oy + i) * kw + ox + j] += y * x;
                }
            }
        }
        Ok((kw, kh, taps))
    }

    pub(super) fn check_saturation(&self, sat: &[f32]) -> Result<(), FeatureError> {
        let expected = self.width * self.height;
        if sat.len() == expected {
            Ok(())
        } else {
            Err(FeatureError::WrongLength {
                what: "saturation image",
                width: self.width,
                height: self.height,
                expected,
                actual: sat.len(),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::reflect101;

    #[test]
    fn reflection_repeats() {
        let got: Vec<usize> = (-6..10).map(|p| reflect101(p, 4)).collect();
        assert_eq!(got, vec![0, 1, 2, 3, 2, 1, 0, 1, 2, 3, 2, 1, 0, 1, 2, 3]);
        assert_eq!(reflect101(-5, 1), 0);
    }
}
