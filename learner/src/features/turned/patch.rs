//! The turned patch of one pixel and the x passes over it, on the portable path, on AVX-512
//! ([`super::avx512`]) or on AVX2 ([`super::avx2`]).
//!
//! The patch is stored column by column in `f32`, so that consecutive rows of one column are
//! one vector: the samples are taken sixteen (AVX-512) or eight (AVX2) rows at a time down
//! each column (only the rows the passes reading that column reach), and each x pass runs on
//! eight rows at once ([`x_pass`], compiled for AVX2 on both vector paths). Every value is
//! computed by the same operations in the same order as the one-sample definition (the
//! bilinear formula, then the bank's [`PassKernel::correlate_chunk`] along the row), so every
//! path gives the same bits; the buffers live in a [`Workspace`] reused from pixel to pixel.

use super::super::bank::{Filter, FilterBank, PassKernel, reflect101};
use super::super::pixels::dot;
use super::{Plan, TurnedPixel};

/// Which implementation of the patch loops runs: the learner's one choice of vector path
/// ([`Vectors::detect`]).
pub(super) use crate::query::gaussian::Vectors as Path;

impl Path {
    /// `out[k]` = the image at `(x[k] + step[0], y[k] + step[1])`: a run of one patch column.
    fn sample_column(self, image: &Padded, origin: [&[f32]; 2], step: [f32; 2], out: &mut [f32]) {
        match self {
            Path::Portable => sample_column(image, origin, step, out),
            #[cfg(target_arch = "x86_64")]
            #[allow(unsafe_code)]
            // SAFETY: `Avx512` is only detected on a CPU with AVX-512F, the function's feature.
            Path::Avx512 => unsafe { super::avx512::sample_column(image, origin, step, out) },
            #[cfg(target_arch = "x86_64")]
            #[allow(unsafe_code)]
            // SAFETY: `Avx2` is only detected on a CPU with AVX2 and FMA, the function's features.
            Path::Avx2 => unsafe { super::avx2::sample_column(image, origin, step, out) },
        }
    }

    /// `out[k]` = the x pass of `kernel` on row `first + k` of `patch`, where `patch` is
    /// column-major with columns of `rows` values (a multiple of [`COLUMN_ALIGN`]) and starts
    /// at the kernel's leftmost column ([`x_pass`]).
    fn x_pass(
        self,
        kernel: &PassKernel,
        patch: &[f32],
        rows: usize,
        first: usize,
        out: &mut [f64],
    ) {
        match self {
            Path::Portable => x_pass(kernel, patch, rows, first, out),
            #[cfg(target_arch = "x86_64")]
            #[allow(unsafe_code)]
            // SAFETY: both vector paths are only detected on a CPU with AVX2 and FMA, the
            // function's features (the x pass gains nothing from wider vectors: its runs are
            // a few vectors of eight rows).
            Path::Avx512 | Path::Avx2 => unsafe {
                super::avx2::x_pass(kernel, patch, rows, first, out)
            },
        }
    }
}

/// The portable [`Path::sample_column`]: one [`Padded::bilinear`] per value.
pub(super) fn sample_column(image: &Padded, origin: [&[f32]; 2], step: [f32; 2], out: &mut [f32]) {
    let [xs, ys] = origin;
    for ((value, &x), &y) in out.iter_mut().zip(xs).zip(ys) {
        *value = image.bilinear(x + step[0], y + step[1]);
    }
}

/// Patch rows per vector of the x passes: one 256-bit vector of `f32`.
const PASS_ROWS: usize = COLUMN_ALIGN;

/// The x pass of `kernel` on the rows `first..first + out.len()` of a column-major `f32`
/// patch (see [`Path::x_pass`]), by the bank's own inner loop
/// ([`PassKernel::correlate_chunk`]: a symmetric kernel's mirrored samples added before its
/// tap multiplies them, fused multiply-adds in `f32`), each output widened to `f64`. Groups of
/// up to four vectors of [`PASS_ROWS`] rows from a multiple of eight, so that the compiler
/// keeps four independent chains in registers; lanes outside the run compute on rows that
/// were not sampled and are dropped. Every lane does one row's operations, so the result is
/// the row-at-a-time pass's to the bit on every path.
#[inline(always)]
pub(super) fn x_pass(
    kernel: &PassKernel,
    patch: &[f32],
    rows: usize,
    first: usize,
    out: &mut [f64],
) {
    let end = first + out.len();
    let mut at = first / PASS_ROWS * PASS_ROWS;
    while at < end {
        let pass = XPass {
            kernel,
            patch,
            rows,
            first,
        };
        at += match (end - at).div_ceil(PASS_ROWS) {
            1 => pass.rows::<PASS_ROWS>(at, out),
            2 => pass.rows::<{ 2 * PASS_ROWS }>(at, out),
            3 => pass.rows::<{ 3 * PASS_ROWS }>(at, out),
            _ => pass.rows::<{ 4 * PASS_ROWS }>(at, out),
        };
    }
}

/// One x pass over a run of patch rows (see [`x_pass`]).
struct XPass<'a> {
    kernel: &'a PassKernel,
    patch: &'a [f32],
    rows: usize,
    first: usize,
}

impl XPass<'_> {
    /// The `N` rows from `at` (inside the patch's column), those of the run written into
    /// `out` (indexed from `first`); returns `N`.
    #[inline(always)]
    fn rows<const N: usize>(&self, at: usize, out: &mut [f64]) -> usize {
        let sums = self.kernel.correlate_chunk::<f32, N>(|t| {
            self.patch[t * self.rows + at..]
                .first_chunk()
                .expect("rows inside the patch")
        });
        let end = self.first + out.len();
        let lanes = at.max(self.first)..(at + N).min(end);
        let (from, to) = (lanes.start - self.first, lanes.end - self.first);
        for (o, &sum) in out[from..to].iter_mut().zip(&sums[lanes.start - at..]) {
            *o = f64::from(sum);
        }
        N
    }
}

/// The starts of the vectors of `lanes` values covering `0..n` (`n ≥ lanes`): whole vectors,
/// then one that ends at `n` (overlapping the one before, whose values it recomputes to the
/// same bits).
pub(super) fn vector_starts(n: usize, lanes: usize) -> impl Iterator<Item = usize> {
    let whole = n / lanes;
    (0..whole)
        .map(move |c| c * lanes)
        .chain((!n.is_multiple_of(lanes)).then_some(n - lanes))
}

/// An image with a reflected border, so that a turned patch samples it without reflecting
/// indices. Samples are taken in `f32`, the image's own type: eight or sixteen per vector, and
/// the sampling is the turned path's largest cost. A sample reads two pairs of neighbouring
/// pixels, each one 64-bit load.
pub(super) struct Padded {
    /// The pixels, row-major.
    data: Vec<f32>,
    /// Row length: the width plus twice the border.
    pub(super) stride: usize,
    /// The border, pixels on every side.
    pub(super) pad: usize,
    /// The largest index a bilinear sample starts at (its four pixels stay inside `data`).
    pub(super) last: usize,
}

impl Padded {
    /// `image` (of `bank`'s size) with a border of `pad` reflected pixels on every side (rows
    /// of `width + 2·pad`); no pixels unless `needed`.
    pub(super) fn new(bank: &FilterBank, image: &[f32], pad: usize, needed: bool) -> Self {
        let (w, h) = (bank.width, bank.height);
        let stride = w + 2 * pad;
        let mut data = Vec::new();
        if needed {
            let columns: Vec<usize> = (0..stride)
                .map(|x| reflect101(x as isize - pad as isize, w))
                .collect();
            data.reserve(stride * (h + 2 * pad));
            for y in 0..h + 2 * pad {
                let row = &image[reflect101(y as isize - pad as isize, h) * w..][..w];
                data.extend(columns.iter().map(|&x| row[x]));
            }
        }
        let last = data.len().saturating_sub(stride + 2);
        Self {
            data,
            stride,
            pad,
            last,
        }
    }

    /// The pixels, row-major.
    pub(super) fn data(&self) -> &[f32] {
        &self.data
    }

    /// The image at `(x, y)` (padded coordinates), bilinear in its four neighbouring pixels.
    /// The border covers every sample of a patch ([`Plan::pad`]), so a pixel's right
    /// neighbour is in its row; the index is clamped only so that no input can read outside,
    /// as on the vector paths.
    #[inline(always)]
    pub(super) fn bilinear(&self, x: f32, y: f32) -> f32 {
        let (fx, fy) = (x.floor(), y.floor());
        let (tx, ty) = (x - fx, y - fy);
        let i = (fy as usize * self.stride + fx as usize).min(self.last);
        let (top, bottom) = (&self.data[i..i + 2], &self.data[i + self.stride..][..2]);
        let upper = top[0] + tx * (top[1] - top[0]);
        let lower = bottom[0] + tx * (bottom[1] - bottom[0]);
        upper + ty * (lower - upper)
    }
}

/// The buffers of one pixel's turned patch and x passes, sized once per call.
pub(super) struct Workspace {
    /// The patch `T(a, b)`, column-major from `start`: column `a + rx` holds rows `b + ry`,
    /// `b` in `−ry..=ry`; only the rows of [`Plan::column_reach`] are written.
    patch: Vec<f32>,
    /// Where the patch begins in `patch`: a 32-byte boundary, so that with `rows` a multiple
    /// of eight every vector of eight rows from a multiple of eight is one aligned load.
    start: usize,
    /// Values per patch column: `2ry + 1` rounded up to a multiple of [`COLUMN_ALIGN`].
    rows: usize,
    /// `a·cos θ` and `a·sin θ` for `a` in `0..=2rx`: the steps from a row's start (computed
    /// in `f64`, kept in the samples' `f32`).
    along: [Vec<f32>; 2],
    /// The start (column `a = −rx`) of each patch row, x and y in padded coordinates.
    origins: [Vec<f32>; 2],
    /// The x pass of each shared horizontal, rows `−reach..=reach` (empty where not needed).
    columns: Vec<Vec<f64>>,
}

/// Patch columns hold a whole number of this many values (one 256-bit vector).
pub(super) const COLUMN_ALIGN: usize = 8;

impl Workspace {
    /// Buffers for `plan`'s patch and passes over `horizontals` x kernels.
    pub(super) fn new(horizontals: usize, plan: &Plan) -> Self {
        let [rx, ry] = plan.half;
        let rows = (2 * ry + 1).next_multiple_of(COLUMN_ALIGN);
        let mut columns = vec![Vec::new(); horizontals];
        for &(h, reach) in &plan.passes {
            columns[h] = vec![0.0; 2 * reach + 1];
        }
        let patch = vec![0.0; (2 * rx + 1) * rows + COLUMN_ALIGN];
        // An offset of less than a vector; an allocator that gives no such boundary leaves
        // the patch unaligned, which costs only speed.
        let start = patch.as_ptr().align_offset(32).min(COLUMN_ALIGN);
        Self {
            patch,
            start,
            rows,
            along: [vec![0.0; 2 * rx + 1], vec![0.0; 2 * rx + 1]],
            origins: [vec![0.0; 2 * ry + 1], vec![0.0; 2 * ry + 1]],
            columns,
        }
    }

    /// Samples the patch of `turn`, `spacing` pixels between samples (only the union of the
    /// passes' rectangles), and runs the plan's x passes over `horizontals` on it.
    pub(super) fn x_passes(
        &mut self,
        path: Path,
        horizontals: &[PassKernel],
        plan: &Plan,
        image: &Padded,
        turn: TurnedPixel,
        spacing: f64,
    ) {
        let (sin, cos) = turn.angle.sin_cos();
        // Exact for the spacings used (powers of two), so spacing 1 keeps the bank's bits.
        let (sin, cos) = (sin * spacing, cos * spacing);
        let pad = image.pad as f64;
        let [u, v] = turn.pixel.map(|c| f64::from(c) + pad);
        let [rx, ry] = plan.half;
        let [rxf, ryf] = plan.half.map(|r| r as f64);
        // T(a, b) = I(origin(b) + a'·(cos, sin)) with a' = a + rx counted from the row start.
        let [along_x, along_y] = &mut self.along;
        for (a, (x, y)) in along_x.iter_mut().zip(along_y.iter_mut()).enumerate() {
            let a = a as f64;
            (*x, *y) = ((a * cos) as f32, (a * sin) as f32);
        }
        let [origin_x, origin_y] = &mut self.origins;
        for (b, (x, y)) in origin_x.iter_mut().zip(origin_y.iter_mut()).enumerate() {
            let b = b as f64 - ryf;
            (*x, *y) = (
                (u - rxf * cos - b * sin) as f32,
                (v - rxf * sin + b * cos) as f32,
            );
        }
        let rows = self.rows;
        for (column, &reach) in plan.column_reach.iter().enumerate() {
            let run = ry - reach..ry + reach + 1;
            let origin = [&self.origins[0][run.clone()], &self.origins[1][run.clone()]];
            let step = [self.along[0][column], self.along[1][column]];
            let out = &mut self.patch[self.start + column * rows..][run];
            path.sample_column(image, origin, step, out);
        }
        for &(h, reach) in &plan.passes {
            let kernel = &horizontals[h];
            let patch = &self.patch[self.start + (rx - kernel.radius()) * rows..];
            path.x_pass(kernel, patch, rows, ry - reach, &mut self.columns[h]);
        }
    }

    /// `filter` at the patch's centre, from the x passes of the last [`Workspace::x_passes`].
    pub(super) fn y_passes(&self, plan: &Plan, filter: &Filter) -> f64 {
        filter
            .terms
            .iter()
            .map(|term| {
                let reach = plan.reach[term.horizontal];
                let ty = term.vertical.radius();
                let column = &self.columns[term.horizontal][reach - ty..][..2 * ty + 1];
                dot(&term.vertical.taps64, column)
            })
            .sum()
    }
}
