//! The AVX-512F path of the turned patch ([`super::patch`]): eight rows of a patch column
//! per vector, the same IEEE operations per lane as the portable path, so the same bits.
//!
//! Sampling: a run of fewer than eight rows takes the portable code; a longer run whose length
//! is not a multiple of eight ends with a vector that overlaps the one before, recomputing a
//! few values to the same bits. The x passes start their vectors at multiples of eight rows
//! instead (see [`x_pass`]).
#![cfg(target_arch = "x86_64")]

use std::arch::x86_64::{
    __m512d, _mm512_add_pd, _mm512_cvttpd_epi32, _mm512_fmadd_pd, _mm512_i32gather_pd,
    _mm512_max_pd, _mm512_min_pd, _mm512_mul_pd, _mm512_roundscale_pd, _mm512_set1_pd,
    _mm512_setzero_pd, _mm512_sub_pd,
};

use super::patch::{self, Padded};

/// Values per vector.
const LANES: usize = 8;

/// `_mm512_roundscale_pd` towards −∞ without raising exceptions: `floor`.
const FLOOR: i32 = 0x09;

/// The starts of the vectors covering `0..n` (`n ≥ LANES`): whole vectors, then one that ends
/// at `n`.
fn vector_starts(n: usize) -> impl Iterator<Item = usize> {
    let whole = n / LANES;
    (0..whole)
        .map(|c| c * LANES)
        .chain((!n.is_multiple_of(LANES)).then_some(n - LANES))
}

/// The eight values of `values` from `at`.
#[inline(always)]
fn load(values: &[f64], at: usize) -> __m512d {
    let chunk: &[f64; LANES] = values[at..]
        .first_chunk()
        .expect("a vector inside the buffer");
    bytemuck::cast(*chunk)
}

/// Writes eight values of `out` from `at`.
#[inline(always)]
fn store(out: &mut [f64], at: usize, v: __m512d) {
    let chunk: &mut [f64; LANES] = out[at..]
        .first_chunk_mut()
        .expect("a vector inside the buffer");
    *chunk = bytemuck::cast(v);
}

/// [`patch::sample_column`] eight values at a time.
#[target_feature(enable = "avx512f")]
pub(super) fn sample_column(image: &Padded, origin: [&[f64]; 2], step: [f64; 2], out: &mut [f64]) {
    if out.len() < LANES {
        return patch::sample_column(image, origin, step, out);
    }
    let [xs, ys] = origin;
    let (step_x, step_y) = (_mm512_set1_pd(step[0]), _mm512_set1_pd(step[1]));
    let stride = _mm512_set1_pd(image.stride as f64);
    let last = _mm512_set1_pd(image.last as f64);
    let data = image.data();
    let base = data.as_ptr();
    for start in vector_starts(out.len()) {
        let x = _mm512_add_pd(load(xs, start), step_x);
        let y = _mm512_add_pd(load(ys, start), step_y);
        let (fx, fy) = (
            _mm512_roundscale_pd::<FLOOR>(x),
            _mm512_roundscale_pd::<FLOOR>(y),
        );
        let (tx, ty) = (_mm512_sub_pd(x, fx), _mm512_sub_pd(y, fy));
        // fy·stride + fx is an exact integer in f64; clamped as the portable index is.
        let index = _mm512_fmadd_pd(fy, stride, fx);
        let index = _mm512_min_pd(_mm512_max_pd(index, _mm512_setzero_pd()), last);
        let index = _mm512_cvttpd_epi32(index);
        #[allow(unsafe_code)]
        // SAFETY: every index lies in 0..=last, and `last + stride + 1 < data.len()`, so the
        // four pixels of each sample are inside `data`.
        let [t0, t1, b0, b1] = unsafe {
            [0, 1, image.stride, image.stride + 1]
                .map(|offset| _mm512_i32gather_pd::<8>(index, base.add(offset)))
        };
        let upper = _mm512_add_pd(t0, _mm512_mul_pd(tx, _mm512_sub_pd(t1, t0)));
        let lower = _mm512_add_pd(b0, _mm512_mul_pd(tx, _mm512_sub_pd(b1, b0)));
        let value = _mm512_add_pd(upper, _mm512_mul_pd(ty, _mm512_sub_pd(lower, upper)));
        store(out, start, value);
    }
}

/// [`patch::x_pass`] on eight rows at a time: lane by lane the operations of
/// [`super::super::pixels::dot`] (eight fused partial sums over the taps' chunks of eight,
/// the rest multiplied and summed apart, the partial sums added in order, then the rest). The
/// vectors start at multiples of eight rows, so each load is one cache line of an aligned
/// patch; lanes outside the run compute on rows that were not sampled and are dropped.
#[target_feature(enable = "avx512f")]
pub(super) fn x_pass(taps: &[f64], patch: &[f64], rows: usize, first: usize, out: &mut [f64]) {
    let (chunks, rest) = taps.as_chunks::<LANES>();
    let rest_from = chunks.len() * LANES;
    let end = first + out.len();
    for at in (first / LANES * LANES..end).step_by(LANES) {
        let mut acc = [_mm512_setzero_pd(); LANES];
        for (c, chunk) in chunks.iter().enumerate() {
            for (l, (sum, &tap)) in acc.iter_mut().zip(chunk).enumerate() {
                let samples = load(patch, (c * LANES + l) * rows + at);
                *sum = _mm512_fmadd_pd(_mm512_set1_pd(tap), samples, *sum);
            }
        }
        // Iterator::sum of f64 starts from −0.0.
        let mut tail = _mm512_set1_pd(-0.0);
        for (t, &tap) in rest.iter().enumerate() {
            let samples = load(patch, (rest_from + t) * rows + at);
            tail = _mm512_add_pd(tail, _mm512_mul_pd(_mm512_set1_pd(tap), samples));
        }
        let total = acc.iter().fold(_mm512_set1_pd(-0.0), |total, &sum| {
            _mm512_add_pd(total, sum)
        });
        let values: [f64; LANES] = bytemuck::cast(_mm512_add_pd(total, tail));
        let lanes = at.max(first)..(at + LANES).min(end);
        out[lanes.start - first..lanes.end - first]
            .copy_from_slice(&values[lanes.start - at..lanes.end - at]);
    }
}
