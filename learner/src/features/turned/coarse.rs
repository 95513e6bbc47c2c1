//! The wide filters' coarse twins: a turned patch of a filter whose every Gaussian is at least
//! `finest` pixels wide is sampled every `spacing` pixels, on the image blurred by `g(blur)`,
//! with the filter rebuilt for that sampling ([`Sampling`]): every 2 px for σ ≥ 2.8 px, every
//! 4 px for σ ≥ 5.6 px ([`LEVELS`]; the bank's σ are `2^(k/2)` px at its 160-px width, so
//! 2√2 and 4 px, then 4√2 and 8 px and 8√2 px).
//!
//! Why: the samples of a turned patch cost the most (bilinear reads cannot be shared between
//! pixels or angles), and a wide filter's patch holds most of them. A Gaussian of σ passes
//! almost nothing that a spacing of `s ≤ σ/1.4` folds onto its pass band once the image is
//! blurred by `0.75 s`: a frequency `f` (cycles per pixel) folds onto `1/s − f`, and the blur
//! times the coarse filter pass at most about 3e-4 of it (σ = 2.8 px, s = 2: at `f ≈ 0.36`;
//! `exp(−2π²σ²f²)` each; 7e-5 for σ = 4 px), while the filter rebuilt with
//! `σ' = √(σ² − blur²)/s` makes the blur and the coarse filter together the filter of σ again.
//! So a coarse patch has a quarter or a sixteenth of the samples for a change of the response
//! of the order of bilinear resampling's own (the tests state the bound).

use super::super::bank::{Filter, PassKernel, build_filters, reflect101};
use super::super::filters::{Kernel1d, Sampling, filter_specs_at};

/// The coarse samplings of turned patches, finer first; a filter takes the coarsest that has
/// its twin. Measured on the bench's decision (K = 8, 12 active features, AVX2): one level
/// every 2 px for σ ≥ 4 px, 14.1 ms; these two, 12.2 ms (then 10.3 ms with the AVX2 posterior
/// sums). A third, every 8 px, would take no filter of the bank.
const LEVELS: [Sampling; 2] = [
    Sampling {
        spacing: 2.0,
        blur: 1.5,
        finest: 2.8,
    },
    Sampling {
        spacing: 4.0,
        blur: 3.0,
        finest: 5.6,
    },
];

/// The coarse twins of one bank's filters at one sampling, and the blur they are evaluated on.
#[derive(Debug, Clone)]
pub(in crate::features) struct Coarse {
    /// Their sampling.
    pub(super) sampling: Sampling,
    /// The distinct x kernels of the twins.
    pub(super) horizontals: Vec<PassKernel>,
    /// Each filter's twin, by descriptor index; `None` for a filter sampled one pixel apart.
    pub(super) filters: Vec<Option<Filter>>,
    /// The taps of `g(blur)`.
    blur: Vec<f64>,
}

impl Coarse {
    /// The twins at every level, for images `width` pixels wide (the scales follow the
    /// width).
    pub(in crate::features) fn levels(width: usize) -> Vec<Self> {
        LEVELS
            .iter()
            .map(|&sampling| {
                let specs = filter_specs_at(width, sampling).into_iter();
                let (horizontals, filters) = build_filters(specs);
                Self {
                    sampling,
                    horizontals,
                    filters,
                    blur: Kernel1d::gaussian(sampling.blur, 0.0).taps,
                }
            })
            .collect()
    }

    /// `image` (`width × height`, row-major) blurred by `g(blur)` along x then y in `f64`
    /// (each value the taps' products added to 0 in tap order, so that a pass runs along a
    /// whole row at once), each index through the bank's border rule, rounded to `f32`.
    pub(super) fn blurred(&self, image: &[f32], width: usize, height: usize) -> Vec<f32> {
        let r = self.blur.len() / 2;
        let reflected = |n: usize| -> Vec<usize> {
            (0..n + 2 * r)
                .map(|i| reflect101(i as isize - r as isize, n))
                .collect()
        };
        let (columns, rows) = (reflected(width), reflected(height));
        let mut line = vec![0.0; width + 2 * r];
        let mut along_x = vec![0.0; width * height];
        for (row, out) in image
            .chunks_exact(width)
            .zip(along_x.chunks_exact_mut(width))
        {
            for (value, &x) in line.iter_mut().zip(&columns) {
                *value = f64::from(row[x]);
            }
            for (t, &tap) in self.blur.iter().enumerate() {
                for (sum, &v) in out.iter_mut().zip(&line[t..]) {
                    *sum += tap * v;
                }
            }
        }
        let mut sums = vec![0.0; width];
        let mut out = Vec::with_capacity(width * height);
        for y in 0..height {
            sums.fill(0.0);
            for (&tap, &source) in self.blur.iter().zip(&rows[y..]) {
                let row = &along_x[source * width..][..width];
                for (sum, &v) in sums.iter_mut().zip(row) {
                    *sum += tap * v;
                }
            }
            out.extend(sums.iter().map(|&v| v as f32));
        }
        out
    }
}
