//! The AVX2 + FMA path of the turned patch ([`super::patch`]): its samples on CPUs without
//! AVX-512 (AMD before Zen 4, older Intel), eight per vector with the same IEEE operations per
//! lane as the portable path, so the same bits (short runs take the portable code; a run whose
//! length is not a multiple of eight ends with a vector that overlaps the one before); and its
//! x passes on every CPU with AVX2, the portable code compiled for these features.
#![cfg(target_arch = "x86_64")]

use std::arch::x86_64::{
    __m128i, __m256, _mm256_add_epi32, _mm256_add_ps, _mm256_castsi256_ps, _mm256_castsi256_si128,
    _mm256_cvttps_epi32, _mm256_extracti128_si256, _mm256_floor_ps, _mm256_max_epi32,
    _mm256_min_epi32, _mm256_mul_ps, _mm256_mullo_epi32, _mm256_permutevar8x32_epi32,
    _mm256_set1_epi32, _mm256_set1_ps, _mm256_setr_epi32, _mm256_setr_epi64x, _mm256_setzero_si256,
    _mm256_shuffle_ps, _mm256_sub_ps,
};

use super::super::bank::PassKernel;
use super::patch::{self, Padded, vector_starts};

/// `f32` samples per vector.
const SAMPLES: usize = 8;

/// The eight samples' coordinates of `values` from `at`.
#[inline(always)]
fn load(values: &[f32], at: usize) -> __m256 {
    let chunk: &[f32; SAMPLES] = values[at..]
        .first_chunk()
        .expect("a vector inside the buffer");
    bytemuck::cast(*chunk)
}

/// Writes eight samples of `out` from `at`.
#[inline(always)]
fn store(out: &mut [f32], at: usize, v: __m256) {
    let chunk: &mut [f32; SAMPLES] = out[at..]
        .first_chunk_mut()
        .expect("a vector inside the buffer");
    *chunk = bytemuck::cast(v);
}

/// The pixels at `base + offset` plus each index of `halves`, and their right neighbours (one
/// 64-bit read each), where `halves` holds the indices of samples 0, 1, 4, 5 and then of 2, 3,
/// 6, 7 (so that one in-lane shuffle puts the pixels back in the samples' order). Read one by
/// one: on Zen 3, eight 64-bit loads beat two AVX2 gathers (14.1 against 16.4 ms a K = 8
/// decision).
///
/// # Safety
/// Every pair read must lie inside the image `base` points into.
#[target_feature(enable = "avx2,fma")]
#[inline]
#[allow(unsafe_code)]
unsafe fn gather_pairs(base: *const f32, halves: [__m128i; 2], offset: usize) -> (__m256, __m256) {
    let [a, b]: [[i32; 4]; 2] = bytemuck::cast(halves);
    #[allow(unsafe_code)]
    // SAFETY: the caller's.
    let (first, second) = unsafe {
        let at = base.add(offset);
        let read = |i: i32| at.add(i as usize).cast::<i64>().read_unaligned();
        (
            _mm256_castsi256_ps(_mm256_setr_epi64x(
                read(a[0]),
                read(a[1]),
                read(a[2]),
                read(a[3]),
            )),
            _mm256_castsi256_ps(_mm256_setr_epi64x(
                read(b[0]),
                read(b[1]),
                read(b[2]),
                read(b[3]),
            )),
        )
    };
    (
        _mm256_shuffle_ps::<0b10_00_10_00>(first, second),
        _mm256_shuffle_ps::<0b11_01_11_01>(first, second),
    )
}

/// [`patch::sample_column`] eight values at a time.
#[target_feature(enable = "avx2,fma")]
pub(super) fn sample_column(image: &Padded, origin: [&[f32]; 2], step: [f32; 2], out: &mut [f32]) {
    if out.len() < SAMPLES {
        return patch::sample_column(image, origin, step, out);
    }
    let [xs, ys] = origin;
    let (step_x, step_y) = (_mm256_set1_ps(step[0]), _mm256_set1_ps(step[1]));
    let stride = _mm256_set1_epi32(image.stride as i32);
    let last = _mm256_set1_epi32(image.last as i32);
    let gather_order = _mm256_setr_epi32(0, 1, 4, 5, 2, 3, 6, 7);
    let base = image.data().as_ptr();
    for start in vector_starts(out.len(), SAMPLES) {
        let x = _mm256_add_ps(load(xs, start), step_x);
        let y = _mm256_add_ps(load(ys, start), step_y);
        let (fx, fy) = (_mm256_floor_ps(x), _mm256_floor_ps(y));
        let (tx, ty) = (_mm256_sub_ps(x, fx), _mm256_sub_ps(y, fy));
        // Whole numbers, converted exactly; the index clamped as the portable one is (a
        // negative coordinate counts as 0 there, as `as usize` saturates).
        let (ix, iy) = (
            _mm256_max_epi32(_mm256_cvttps_epi32(fx), _mm256_setzero_si256()),
            _mm256_max_epi32(_mm256_cvttps_epi32(fy), _mm256_setzero_si256()),
        );
        let index = _mm256_min_epi32(_mm256_add_epi32(_mm256_mullo_epi32(iy, stride), ix), last);
        let index = _mm256_permutevar8x32_epi32(index, gather_order);
        let halves = [
            _mm256_castsi256_si128(index),
            _mm256_extracti128_si256::<1>(index),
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
        let upper = _mm256_add_ps(t0, _mm256_mul_ps(tx, _mm256_sub_ps(t1, t0)));
        let lower = _mm256_add_ps(b0, _mm256_mul_ps(tx, _mm256_sub_ps(b1, b0)));
        let value = _mm256_add_ps(upper, _mm256_mul_ps(ty, _mm256_sub_ps(lower, upper)));
        store(out, start, value);
    }
}

/// [`patch::x_pass`] compiled for AVX2 and FMA: its arrays of rows become 256-bit vectors and
/// its multiply-adds single instructions (the same operations, so the same bits).
#[target_feature(enable = "avx2,fma")]
pub(super) fn x_pass(
    kernel: &PassKernel,
    patch: &[f32],
    rows: usize,
    first: usize,
    out: &mut [f64],
) {
    patch::x_pass(kernel, patch, rows, first, out);
}
