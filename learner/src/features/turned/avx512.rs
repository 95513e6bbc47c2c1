//! The AVX-512F path of the turned patch's samples ([`super::patch`]; its x passes are
//! [`super::avx2`]'s): sixteen samples of a patch column per vector, the same IEEE operations
//! per lane as the portable path, so the same bits. A run of fewer than sixteen rows takes the
//! portable code; a longer run whose length is not a multiple of sixteen ends with a vector
//! that overlaps the one before, recomputing a few values to the same bits.
#![cfg(target_arch = "x86_64")]

use std::arch::x86_64::{
    __m256i, __m512, _mm512_add_epi32, _mm512_add_ps, _mm512_castsi512_ps, _mm512_castsi512_si256,
    _mm512_cvttps_epi32, _mm512_extracti64x4_epi64, _mm512_i32gather_epi64, _mm512_max_epi32,
    _mm512_min_epi32, _mm512_mul_ps, _mm512_mullo_epi32, _mm512_permutex2var_ps,
    _mm512_roundscale_ps, _mm512_set1_epi32, _mm512_set1_ps, _mm512_setr_epi32,
    _mm512_setzero_si512, _mm512_sub_ps,
};

use super::patch::{self, Padded, vector_starts};

/// `f32` samples per vector.
const SAMPLES: usize = 16;

/// `_mm512_roundscale_pd` towards −∞ without raising exceptions: `floor`.
const FLOOR: i32 = 0x09;

/// The sixteen samples' coordinates of `values` from `at`.
#[inline(always)]
fn load(values: &[f32], at: usize) -> __m512 {
    let chunk: &[f32; SAMPLES] = values[at..]
        .first_chunk()
        .expect("a vector inside the buffer");
    bytemuck::cast(*chunk)
}

/// Writes sixteen samples of `out` from `at`.
#[inline(always)]
fn store(out: &mut [f32], at: usize, v: __m512) {
    let chunk: &mut [f32; SAMPLES] = out[at..]
        .first_chunk_mut()
        .expect("a vector inside the buffer");
    *chunk = bytemuck::cast(v);
}

/// The pixels at `base + offset` plus each index of `halves` (the first eight samples, then
/// the last eight), and their right neighbours (one 64-bit read each).
///
/// # Safety
/// Every pair read must lie inside the image `base` points into.
#[target_feature(enable = "avx512f")]
#[inline]
#[allow(unsafe_code)]
unsafe fn gather_pairs(base: *const f32, halves: [__m256i; 2], offset: usize) -> (__m512, __m512) {
    let evens = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
    let odds = _mm512_setr_epi32(1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23, 25, 27, 29, 31);
    #[allow(unsafe_code)]
    // SAFETY: the caller's.
    let (left, right) = unsafe {
        let at = base.add(offset).cast::<i64>();
        (
            _mm512_castsi512_ps(_mm512_i32gather_epi64::<4>(halves[0], at)),
            _mm512_castsi512_ps(_mm512_i32gather_epi64::<4>(halves[1], at)),
        )
    };
    (
        _mm512_permutex2var_ps(left, evens, right),
        _mm512_permutex2var_ps(left, odds, right),
    )
}

/// [`patch::sample_column`] sixteen values at a time.
#[target_feature(enable = "avx512f")]
pub(super) fn sample_column(image: &Padded, origin: [&[f32]; 2], step: [f32; 2], out: &mut [f32]) {
    if out.len() < SAMPLES {
        return patch::sample_column(image, origin, step, out);
    }
    let [xs, ys] = origin;
    let (step_x, step_y) = (_mm512_set1_ps(step[0]), _mm512_set1_ps(step[1]));
    let stride = _mm512_set1_epi32(image.stride as i32);
    let last = _mm512_set1_epi32(image.last as i32);
    let base = image.data().as_ptr();
    for start in vector_starts(out.len(), SAMPLES) {
        let x = _mm512_add_ps(load(xs, start), step_x);
        let y = _mm512_add_ps(load(ys, start), step_y);
        let (fx, fy) = (
            _mm512_roundscale_ps::<FLOOR>(x),
            _mm512_roundscale_ps::<FLOOR>(y),
        );
        let (tx, ty) = (_mm512_sub_ps(x, fx), _mm512_sub_ps(y, fy));
        // Whole numbers, converted exactly; the index clamped as the portable one is (a
        // negative coordinate counts as 0 there, as `as usize` saturates).
        let (ix, iy) = (
            _mm512_max_epi32(_mm512_cvttps_epi32(fx), _mm512_setzero_si512()),
            _mm512_max_epi32(_mm512_cvttps_epi32(fy), _mm512_setzero_si512()),
        );
        let index = _mm512_min_epi32(_mm512_add_epi32(_mm512_mullo_epi32(iy, stride), ix), last);
        let halves = [
            _mm512_castsi512_si256(index),
            _mm512_extracti64x4_epi64::<1>(index),
        ];
        #[allow(unsafe_code)]
        // SAFETY: every index lies in 0..=last, and `last + stride + 1 < data.len()`, so the
        // two pairs of each sample are inside the image.
        let ((t0, t1), (b0, b1)) = unsafe {
            (
                gather_pairs(base, halves, 0),
                gather_pairs(base, halves, image.stride),
            )
        };
        let upper = _mm512_add_ps(t0, _mm512_mul_ps(tx, _mm512_sub_ps(t1, t0)));
        let lower = _mm512_add_ps(b0, _mm512_mul_ps(tx, _mm512_sub_ps(b1, b0)));
        let value = _mm512_add_ps(upper, _mm512_mul_ps(ty, _mm512_sub_ps(lower, upper)));
        store(out, start, value);
    }
}
