//! The filter bank for one image size: shared separable passes for whole maps, and direct
//! descriptors at a few pixels.

use super::kernels::{Kernel1d, filter_specs};
use super::{FeatureError, MIN_WIDTH, NUM_FEATURES};

/// Columns per register-held chunk of a pass (four AVX-512 registers of `f32`).
const WIDE: usize = 64;
/// Columns per chunk at the end of a row; intermediate rows are padded to a multiple of it.
const NARROW: usize = 16;

/// A kernel prepared for the passes: `f64` taps for the pixel path, `f32` for the maps.
#[derive(Debug, Clone)]
struct PassKernel {
    taps64: Vec<f64>,
    taps32: Vec<f32>,
    symmetric: bool,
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

    fn radius(&self) -> usize {
        self.taps64.len() / 2
    }
}

/// One separable term: an index into the bank's shared x kernels, and its own y kernel.
#[derive(Debug, Clone)]
struct Term {
    horizontal: usize,
    vertical: PassKernel,
}

/// One filter: its terms and its response to a constant image of value 1.
#[derive(Debug, Clone)]
struct Filter {
    terms: Vec<Term>,
    dc_gain: f64,
}

/// The 151 filters for one image size, with kernels and border index maps precomputed.
#[derive(Debug, Clone)]
pub struct FilterBank {
    width: usize,
    height: usize,
    horizontals: Vec<PassKernel>,
    filters: Vec<Filter>,
    /// The largest x radius: padded rows carry this many reflected columns on each side.
    hpad: usize,
    /// The largest y radius.
    vpad: usize,
    /// Row length of the intermediate images: `width` rounded up to [`NARROW`].
    stride: usize,
    /// Source column of padded column `i`, i.e. the reflection of column `i − hpad`.
    col_map: Vec<usize>,
    /// Source row of padded row `i`, i.e. the reflection of row `i − vpad`.
    row_map: Vec<usize>,
}

/// The index that `p` reflects to in `0..n` under BORDER_REFLECT_101 applied repeatedly
/// (period `2(n − 1)`).
fn reflect101(p: isize, n: usize) -> usize {
    if n == 1 {
        return 0;
    }
    let period = 2 * (n as isize - 1);
    let q = p.rem_euclid(period);
    (if q < n as isize { q } else { period - q }) as usize
}

impl FilterBank {
    /// The bank for `width × height` images; the scales follow `width` (DESIGN.md).
    pub fn new(width: usize, height: usize) -> Result<Self, FeatureError> {
        if width < MIN_WIDTH {
            return Err(FeatureError::TooNarrow { width });
        }
        if height == 0 {
            return Err(FeatureError::NoRows);
        }
        let mut horizontals: Vec<Kernel1d> = Vec::new();
        let mut filters = Vec::with_capacity(NUM_FEATURES);
        for spec in filter_specs(width) {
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
            filters.push(Filter { terms, dc_gain });
        }
        let horizontals: Vec<PassKernel> = horizontals.iter().map(PassKernel::new).collect();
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
        let stride = width.div_ceil(NARROW) * NARROW;
        let col_map = (0..stride + 2 * hpad)
            .map(|i| reflect101(i as isize - hpad as isize, width))
            .collect();
        let row_map = (0..height + 2 * vpad)
            .map(|i| reflect101(i as isize - vpad as isize, height))
            .collect();
        Ok(Self {
            width,
            height,
            horizontals,
            filters,
            hpad,
            vpad,
            stride,
            col_map,
            row_map,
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

    fn check_saturation(&self, sat: &[f32]) -> Result<(), FeatureError> {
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

    /// All 151 response maps of the saturation image `sat` (`height × width`, row-major), as
    /// `151 × height × width` values in C order.
    pub fn response_maps(&self, sat: &[f32]) -> Result<Vec<f32>, FeatureError> {
        self.check_saturation(sat)?;
        let (w, h, s) = (self.width, self.height, self.stride);
        // Filtering `sat − mean` keeps the sum-zero filters' rounding error relative to their
        // own (small) responses; the smoothing filters get `dc_gain · mean` back at the end.
        let offset = (sat.iter().map(|&v| f64::from(v)).sum::<f64>() / sat.len() as f64) as f32;

        let mut padded = vec![0f32; s + 2 * self.hpad];
        let mut intermediate = vec![0f32; self.horizontals.len() * h * s];
        for (y, row) in sat.chunks_exact(w).enumerate() {
            for (p, &c) in padded.iter_mut().zip(&self.col_map) {
                *p = row[c] - offset;
            }
            for (k, kernel) in self.horizontals.iter().enumerate() {
                let base = self.hpad - kernel.radius();
                let out = &mut intermediate[(k * h + y) * s..][..s];
                correlate_line(kernel, out, false, |t, c0| &padded[base + t + c0..]);
            }
        }

        let mut maps = vec![0f32; NUM_FEATURES * h * w];
        for (filter, map) in self.filters.iter().zip(maps.chunks_exact_mut(h * w)) {
            for (i, term) in filter.terms.iter().enumerate() {
                let src = &intermediate[term.horizontal * h * s..][..h * s];
                let r = term.vertical.radius();
                for (y, out) in map.chunks_exact_mut(w).enumerate() {
                    let rows = &self.row_map[self.vpad + y - r..][..2 * r + 1];
                    correlate_line(&term.vertical, out, i > 0, |t, c0| &src[rows[t] * s + c0..]);
                }
            }
            let restore = (filter.dc_gain * f64::from(offset)) as f32;
            if restore != 0.0 {
                map.iter_mut().for_each(|v| *v += restore);
            }
        }
        Ok(maps)
    }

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
            .map(|r| vec![0.0; r.map_or(0, |r| (2 * r + 1).next_multiple_of(PIXEL_CHUNK))])
            .collect();
        let mut out = Vec::with_capacity(pixels.len() * features.len());
        for &[u, v] in pixels {
            let (u, v) = (u as usize, v as usize);
            for ((kernel, reach), column) in self.horizontals.iter().zip(&reach).zip(&mut columns) {
                let Some(r) = *reach else { continue };
                let first = (self.hpad + u - kernel.radius()) * column_len + self.vpad + v - r;
                x_pass_down_column(kernel, &transposed[first..], column_len, column);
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

/// The x pass of `kernel` at one column for a run of rows: `out[i] = Σ_j taps[j] ·
/// image[j · column_len + i]`, where `image` is column-major and starts at the kernel's leftmost
/// column and the run's first row. `out` is a whole number of [`PIXEL_CHUNK`]s; values past the
/// run are computed from whatever follows and are not used.
fn x_pass_down_column(kernel: &PassKernel, image: &[f64], column_len: usize, out: &mut [f64]) {
    let taps = &kernel.taps64;
    let last = taps.len() - 1;
    for (c, chunk) in out.chunks_exact_mut(PIXEL_CHUNK).enumerate() {
        let segment = |j: usize| -> &[f64; PIXEL_CHUNK] {
            image[j * column_len + c * PIXEL_CHUNK..]
                .first_chunk()
                .expect("the transposed image carries a chunk of slack")
        };
        let mut acc = [0f64; PIXEL_CHUNK];
        if kernel.symmetric {
            let r = last / 2;
            let centre = segment(r);
            for i in 0..PIXEL_CHUNK {
                acc[i] = taps[r] * centre[i];
            }
            for (j, &k) in taps[..r].iter().enumerate() {
                let (a, b) = (segment(j), segment(last - j));
                for i in 0..PIXEL_CHUNK {
                    acc[i] = k.mul_add(a[i] + b[i], acc[i]);
                }
            }
        } else {
            for (j, &k) in taps.iter().enumerate() {
                let a = segment(j);
                for i in 0..PIXEL_CHUNK {
                    acc[i] = k.mul_add(a[i], acc[i]);
                }
            }
        }
        chunk.copy_from_slice(&acc);
    }
}

/// `Σ a[i]·b[i]` over equal-length slices, with eight independent partial sums so that it
/// vectorises.
fn dot(a: &[f64], b: &[f64]) -> f64 {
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

/// Correlates one output line with `kernel`: `out[c] (+)= Σ_t taps[t] · line(t, c0)[c − c0]`,
/// where `line(t, c0)` is the input for tap `t` starting at column `c0` (a padded row for the x
/// pass, a source row for the y pass) and holds at least a whole chunk. `accumulate` adds to
/// `out` instead of overwriting it.
fn correlate_line<'a>(
    kernel: &PassKernel,
    out: &mut [f32],
    accumulate: bool,
    line: impl Fn(usize, usize) -> &'a [f32],
) {
    let mut c0 = 0;
    while c0 + WIDE <= out.len() {
        let acc = correlate_chunk::<WIDE>(kernel, |t| line(t, c0));
        store(&mut out[c0..c0 + WIDE], &acc, accumulate);
        c0 += WIDE;
    }
    while c0 < out.len() {
        let acc = correlate_chunk::<NARROW>(kernel, |t| line(t, c0));
        let end = out.len().min(c0 + NARROW);
        store(&mut out[c0..end], &acc, accumulate);
        c0 += NARROW;
    }
}

fn store(out: &mut [f32], acc: &[f32], accumulate: bool) {
    if accumulate {
        out.iter_mut().zip(acc).for_each(|(o, a)| *o += a);
    } else {
        out.iter_mut().zip(acc).for_each(|(o, a)| *o = *a);
    }
}

/// One chunk of `N` columns, accumulated in registers; symmetric kernels add the two mirrored
/// inputs before multiplying.
#[inline(always)]
fn correlate_chunk<'a, const N: usize>(
    kernel: &PassKernel,
    line: impl Fn(usize) -> &'a [f32],
) -> [f32; N] {
    let taps = &kernel.taps32;
    let last = taps.len() - 1;
    let chunk = |t: usize| -> &'a [f32; N] {
        line(t)
            .first_chunk::<N>()
            .expect("every line holds a whole chunk (stride and padding)")
    };
    let mut acc = [0f32; N];
    if kernel.symmetric {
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
