//! The pixel path: descriptors at a few pixels on a subset of features, in `f64`. For each
//! asked pixel it computes only the rows and columns the asked filters reach: x passes run
//! down the pixel's columns of a transposed, reflected copy of the image, two kernels at a
//! time where they share their loads, and each filter ends with one dot product per term.

use super::bank::{FilterBank, PassKernel, folded_pair_chunk};
use super::{FeatureError, NUM_FEATURES};

/// One or two x passes of the pixel path that run down a column together.
#[derive(Debug, Clone)]
pub(super) enum ColumnJob {
    /// A kernel that pairs with no other.
    Single(usize),
    /// Two kernels of one radius that read the same columns.
    Pair(ColumnPair),
}

/// Two x kernels of equal radius `R` run as one pass over the column pairs `u ± t`: either two
/// symmetric kernels, both applied to `X[u+t] + X[u−t]`, or a kernel and its mirror image,
/// computed as the even part on `X[u+t] + X[u−t]` plus or minus the odd part on
/// `X[u+t] − X[u−t]`.
#[derive(Debug, Clone)]
pub(super) struct ColumnPair {
    /// The two horizontals, in output order.
    pub(super) kernels: [usize; 2],
    /// Taps for `t = 0..=R`: of the two symmetric kernels, or the even and odd halves of the
    /// first kernel (whose mirror image is the second).
    pub(super) folded: [Vec<f64>; 2],
    pub(super) mirrored: bool,
}

impl ColumnPair {
    /// The pair of `a` and `b` if they share a pass, `None` otherwise.
    fn new(kernels: [usize; 2], a: &PassKernel, b: &PassKernel) -> Option<Self> {
        if a.taps64.len() != b.taps64.len() {
            return None;
        }
        let r = a.radius();
        let half = |k: &PassKernel| -> Vec<f64> { k.taps64[r..].to_vec() };
        if a.symmetric && b.symmetric {
            return Some(Self {
                kernels,
                folded: [half(a), half(b)],
                mirrored: false,
            });
        }
        // Mirror images up to the rounding of their normalisation.
        let scale = a.taps64.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mirrored = a
            .taps64
            .iter()
            .zip(b.taps64.iter().rev())
            .all(|(x, y)| (x - y).abs() <= 1e-15 * scale);
        if a.symmetric || !mirrored {
            return None;
        }
        let (even, odd) = (0..=r)
            .map(|t| {
                let (plus, minus) = (a.taps64[r + t], a.taps64[r - t]);
                if t == 0 {
                    (plus, 0.0)
                } else {
                    (0.5 * (plus + minus), 0.5 * (plus - minus))
                }
            })
            .unzip();
        Some(Self {
            kernels,
            folded: [even, odd],
            mirrored: true,
        })
    }

    fn radius(&self) -> usize {
        self.folded[0].len() - 1
    }
}

/// Pairs the horizontals that can share a pixel-path pass (each at most once, first come).
pub(super) fn column_jobs(horizontals: &[PassKernel], indices: &[usize]) -> Vec<ColumnJob> {
    let mut taken = vec![false; indices.len()];
    let mut jobs = Vec::new();
    for (n, &i) in indices.iter().enumerate() {
        if taken[n] {
            continue;
        }
        taken[n] = true;
        let partner = (n + 1..indices.len()).find_map(|m| {
            let j = indices[m];
            let pair = ColumnPair::new([i, j], &horizontals[i], &horizontals[j]);
            pair.filter(|_| !taken[m]).map(|pair| (m, pair))
        });
        jobs.push(match partner {
            Some((m, pair)) => {
                taken[m] = true;
                ColumnJob::Pair(pair)
            }
            None => ColumnJob::Single(i),
        });
    }
    jobs
}

impl FilterBank {
    /// The responses of the filters `features` (indices into the 151, in the order given) at
    /// `pixels` (`[u, v]` = `[column, row]`), as `pixels.len() × features.len()` values
    /// row-major, computed in `f64` from only the image rows and columns those filters reach.
    pub fn descriptors(
        &self,
        sat: &[f32],
        pixels: &[[u32; 2]],
        features: &[usize],
    ) -> Result<Vec<f64>, FeatureError> {
        self.check_saturation(sat)?;
        let (w, h) = (self.width, self.height);
        if let Some(&[u, v]) = pixels
            .iter()
            .find(|[u, v]| *u as usize >= w || *v as usize >= h)
        {
            return Err(FeatureError::PixelOutside {
                u,
                v,
                width: w,
                height: h,
            });
        }
        if let Some(&index) = features.iter().find(|&&f| f >= NUM_FEATURES) {
            return Err(FeatureError::UnknownFeature { index });
        }
        if pixels.is_empty() || features.is_empty() {
            return Ok(Vec::new());
        }
        // How far up and down each shared x pass must reach for the asked filters.
        let mut reach: Vec<Option<usize>> = vec![None; self.horizontals.len()];
        for &f in features {
            for term in &self.filters[f].terms {
                let r = term.vertical.radius();
                let slot = &mut reach[term.horizontal];
                *slot = Some(slot.map_or(r, |old| old.max(r)));
            }
        }
        // A pair runs as one pass over the longer reach if either kernel is needed, so that a
        // value never depends on which other features were asked for.
        let mut jobs: Vec<&ColumnJob> = Vec::with_capacity(self.column_jobs.len());
        for job in &self.column_jobs {
            let kernels = match job {
                ColumnJob::Single(k) => std::slice::from_ref(k),
                ColumnJob::Pair(pair) => &pair.kernels[..],
            };
            if let Some(longest) = kernels.iter().filter_map(|&k| reach[k]).max() {
                for &k in kernels {
                    reach[k] = Some(longest);
                }
                jobs.push(job);
            }
        }
        // The image padded on all sides with its reflection and stored column by column, so
        // that an x pass at one column and a run of rows reads contiguous memory.
        let column_len = h + 2 * self.vpad;
        let padded_columns = w + 2 * self.hpad;
        let mut transposed = vec![0f64; padded_columns * column_len + PIXEL_CHUNK];
        for (column, &x) in transposed
            .chunks_exact_mut(column_len)
            .zip(&self.col_map[..padded_columns])
        {
            for (value, &y) in column.iter_mut().zip(&self.row_map) {
                *value = f64::from(sat[y * w + x]);
            }
        }
        let mut columns: Vec<Vec<f64>> = reach
            .iter()
            .map(|r| vec![0.0; r.map_or(0, |r| (2 * r + 1).next_multiple_of(PIXEL_NARROW))])
            .collect();
        let mut out = Vec::with_capacity(pixels.len() * features.len());
        for &[u, v] in pixels {
            let (u, v) = (u as usize, v as usize);
            let start = |kernel_radius: usize, reach: usize| {
                (self.hpad + u - kernel_radius) * column_len + self.vpad + v - reach
            };
            for job in &jobs {
                match job {
                    ColumnJob::Single(k) => {
                        let (kernel, r) = (&self.horizontals[*k], reach[*k].unwrap_or(0));
                        let image = &transposed[start(kernel.radius(), r)..];
                        x_pass_down_column(kernel, image, column_len, &mut columns[*k]);
                    }
                    ColumnJob::Pair(pair) => {
                        let r = reach[pair.kernels[0]].unwrap_or(0);
                        let image = &transposed[start(pair.radius(), r)..];
                        let outs = columns
                            .get_disjoint_mut(pair.kernels)
                            .expect("a pair holds two distinct kernels");
                        pair_pass_down_column(pair, image, column_len, outs);
                    }
                }
            }
            for &f in features {
                let value = self.filters[f]
                    .terms
                    .iter()
                    .map(|term| {
                        let r = reach[term.horizontal].unwrap_or(0);
                        let ry = term.vertical.radius();
                        let column = &columns[term.horizontal][r - ry..][..2 * ry + 1];
                        dot(&term.vertical.taps64, column)
                    })
                    .sum();
                out.push(value);
            }
        }
        Ok(out)
    }
}

/// Rows per register-held chunk of the pixel path's x passes (four AVX-512 registers of `f64`).
const PIXEL_CHUNK: usize = 32;
/// Rows per chunk at the end of a run (one AVX-512 register of `f64`); the column buffers are a
/// whole number of them.
const PIXEL_NARROW: usize = 8;

/// The x pass of `kernel` at one column for a run of rows: `out[i] = Σ_j taps[j] ·
/// image[j · column_len + i]`, where `image` is column-major and starts at the kernel's leftmost
/// column and the run's first row. `out` is a whole number of [`PIXEL_NARROW`]s; values past the
/// run are computed from whatever follows and are not used.
fn x_pass_down_column(kernel: &PassKernel, image: &[f64], column_len: usize, out: &mut [f64]) {
    let wide = out.len() / PIXEL_CHUNK * PIXEL_CHUNK;
    let (head, tail) = out.split_at_mut(wide);
    for (c, chunk) in head.as_chunks_mut::<PIXEL_CHUNK>().0.iter_mut().enumerate() {
        *chunk = x_pass_chunk(kernel, &image[c * PIXEL_CHUNK..], column_len);
    }
    for (c, chunk) in tail
        .as_chunks_mut::<PIXEL_NARROW>()
        .0
        .iter_mut()
        .enumerate()
    {
        *chunk = x_pass_chunk(kernel, &image[wide + c * PIXEL_NARROW..], column_len);
    }
}

/// [`x_pass_down_column`] for the two kernels of `pair` at once; `outs` are of equal length.
fn pair_pass_down_column(
    pair: &ColumnPair,
    image: &[f64],
    column_len: usize,
    outs: [&mut Vec<f64>; 2],
) {
    let [first, second] = outs;
    let wide = first.len() / PIXEL_CHUNK * PIXEL_CHUNK;
    let (first_head, first_tail) = first.split_at_mut(wide);
    let (second_head, second_tail) = second.split_at_mut(wide);
    let heads = first_head.as_chunks_mut::<PIXEL_CHUNK>().0.iter_mut();
    for (c, (a, b)) in heads.zip(second_head.as_chunks_mut().0).enumerate() {
        [*a, *b] = pair_chunk(pair, &image[c * PIXEL_CHUNK..], column_len);
    }
    let tails = first_tail.as_chunks_mut::<PIXEL_NARROW>().0.iter_mut();
    for (c, (a, b)) in tails.zip(second_tail.as_chunks_mut().0).enumerate() {
        [*a, *b] = pair_chunk(pair, &image[wide + c * PIXEL_NARROW..], column_len);
    }
}

/// `N` rows of [`pair_pass_down_column`], accumulated in registers.
#[inline(always)]
fn pair_chunk<const N: usize>(
    pair: &ColumnPair,
    image: &[f64],
    column_len: usize,
) -> [[f64; N]; 2] {
    if pair.mirrored {
        pair_chunk_of::<N, true>(pair, image, column_len)
    } else {
        pair_chunk_of::<N, false>(pair, image, column_len)
    }
}

/// [`pair_chunk`] for a pair of symmetric kernels or (`MIRRORED`) a kernel and its mirror.
#[inline(always)]
fn pair_chunk_of<const N: usize, const MIRRORED: bool>(
    pair: &ColumnPair,
    image: &[f64],
    column_len: usize,
) -> [[f64; N]; 2] {
    let [first, second] = &pair.folded;
    folded_pair_chunk::<f64, N, MIRRORED>([first, second], |j| {
        image[j * column_len..]
            .first_chunk()
            .expect("the transposed image carries a chunk of slack")
    })
}

/// `N` rows of [`x_pass_down_column`], accumulated in registers.
#[inline(always)]
fn x_pass_chunk<const N: usize>(kernel: &PassKernel, image: &[f64], column_len: usize) -> [f64; N] {
    kernel.correlate_chunk(|j| {
        image[j * column_len..]
            .first_chunk()
            .expect("the transposed image carries a chunk of slack")
    })
}

/// `Σ a[i]·b[i]` over equal-length slices, with eight independent partial sums so that it
/// vectorises.
pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    const LANES: usize = 8;
    let mut acc = [0f64; LANES];
    let (a8, a_rest) = a.as_chunks::<LANES>();
    let (b8, b_rest) = b.as_chunks::<LANES>();
    for (x, y) in a8.iter().zip(b8) {
        for i in 0..LANES {
            acc[i] = x[i].mul_add(y[i], acc[i]);
        }
    }
    let tail: f64 = a_rest.iter().zip(b_rest).map(|(x, y)| x * y).sum();
    acc.iter().sum::<f64>() + tail
}
