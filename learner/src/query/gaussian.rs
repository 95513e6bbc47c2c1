//! The Gaussian kernel `exp(−½ d²)` of the smoothed Beta as a power of two: `2^(T/16)` by a 16-entry table and a degree-6 polynomial, on AVX-512, on AVX2 and in portable code that give the same bits.
//!
//! Coordinates are scaled so that the kernel is `2^(T/16)` with `T = −‖q − z‖²`
//! ([`coordinate_scale`]): the factors ½ and log2(e) of `exp(−½ d²)` cost nothing per pair.
//! Rounding `T` to an integer k splits `2^(T/16)` into `2^⌊k/16⌋` (exact scaling),
//! `2^((k mod 16)/16)` (a 16-entry table, one permute on AVX-512) and `2^((T − k)/16)` with
//! `|T − k| ≤ ½`, where a degree-6 polynomial is accurate to 8e-18: 6 multiply-adds and eight
//! other operations per value, all branch-free, and relative error within a few ulps of libm.
//!
//! Every operation of every path is a correctly rounded IEEE operation (fused multiply-add,
//! multiply, add, min, max, scaling by a power of two) in the same order, so the portable and
//! the AVX2 paths reproduce the AVX-512 bits exactly and every machine gets the same numbers.

use std::f64::consts::LOG2_E;

/// f64 values per 512-bit vector.
pub(crate) const WIDTH: usize = 8;
/// Vectors per block of [`kernels_in_place`] and of the AVX-512 vector kernel.
pub(crate) const VECTORS: usize = 8;
/// Values per block: eight vectors.
pub(crate) const BLOCK: usize = WIDTH * VECTORS;

/// `‖q − z‖² = UNITS · Σ w (x − y)²` for coordinates scaled by [`coordinate_scale`]:
/// `16 · log2(e) · ½`, so that `exp(−½ Σ w (x − y)²) = 2^(−‖q − z‖² / 16)`.
const UNITS: f64 = 8.0 * LOG2_E;

/// `2^(j/16)` for j = 0..15, correctly rounded.
const TABLE: [f64; 16] = [
    1.0,
    1.044_273_782_427_413_8,
    1.090_507_732_665_257_7,
    1.138_788_634_756_691_6,
    1.189_207_115_002_721,
    1.241_857_812_073_484,
    1.296_839_554_651_009_6,
    1.354_255_546_936_892_7,
    std::f64::consts::SQRT_2,
    1.476_826_145_939_499_3,
    1.542_210_825_407_940_7,
    1.610_490_331_949_254_3,
    1.681_792_830_507_429,
    1.756_252_160_373_299_5,
    1.834_008_086_409_342_4,
    1.915_206_561_397_147_4,
];

/// `2^(r/16)` for `|r| ≤ ½`: coefficients of r^0..r^6 of the Chebyshev interpolant of degree
/// 6 (worst relative error 7.8e-18 with these rounded coefficients, below an ulp).
const POLY: [f64; 7] = [
    1.0,
    4.332_169_878_499_668e-2,
    9.383_847_928_089_877e-4,
    1.355_080_777_639_003_2e-5,
    1.467_610_032_123_669_7e-7,
    1.271_612_054_385_112_7e-9,
    9.181_354_192_172_116e-12,
];

/// 1.5·2^52: adding it rounds a value of magnitude below 2^51 to an integer held in the low
/// mantissa bits.
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;

/// Lowest `T` kept: the kernel there is `2^−1100`, which the scaling rounds to exactly 0, so
/// farther points contribute exactly nothing and no operation sees an infinity.
const LOWEST: f64 = -16.0 * 1100.0;

/// The factor of stored and query coordinates for kernel weight `w`: `√(UNITS · w)`.
pub(crate) fn coordinate_scale(w: f64) -> f64 {
    (UNITS * w).sqrt()
}

/// Which vector path the CPU runs, for every hand-written vector loop of the learner (this
/// kernel, the posterior sums, the turned patches): AVX-512F where the CPU also has AVX2 and
/// FMA (every AVX-512 CPU does, and the AVX-512 paths may call AVX2 code), else AVX2 with FMA,
/// else none.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Vectors {
    /// Scalar code, on any CPU.
    Portable,
    /// 512-bit vectors.
    #[cfg(target_arch = "x86_64")]
    Avx512,
    /// 256-bit vectors.
    #[cfg(target_arch = "x86_64")]
    Avx2,
}

impl Vectors {
    /// The widest path this CPU runs.
    pub(crate) fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            return if std::arch::is_x86_feature_detected!("avx512f") {
                Vectors::Avx512
            } else {
                Vectors::Avx2
            };
        }
        Vectors::Portable
    }

    /// Its name: `avx512`, `avx2` or `portable`.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Vectors::Portable => "portable",
            #[cfg(target_arch = "x86_64")]
            Vectors::Avx512 => "avx512",
            #[cfg(target_arch = "x86_64")]
            Vectors::Avx2 => "avx2",
        }
    }
}

/// The vector code the learner's hand-written loops take on this CPU: `avx512`, `avx2` or
/// `portable` (all give the same bits; benchmarks name it, since their figures depend on it).
pub fn vector_path() -> &'static str {
    Vectors::detect().name()
}

/// Replaces every negative squared distance `t` (scaled coordinates) of `values` by its kernel
/// `2^(min(t, 0)/16)`, on the widest vectors the CPU has.
pub(crate) fn kernels_in_place(values: &mut [f64]) {
    match Vectors::detect() {
        #[cfg(target_arch = "x86_64")]
        #[allow(unsafe_code)]
        // SAFETY: the CPU has AVX-512F, the only target feature the function enables.
        Vectors::Avx512 => unsafe { avx512::kernels_in_place(values) },
        #[cfg(target_arch = "x86_64")]
        #[allow(unsafe_code)]
        // SAFETY: the CPU has AVX2 and FMA, the function's target features.
        Vectors::Avx2 => unsafe { avx2::kernels_in_place(values) },
        Vectors::Portable => {
            for v in values {
                *v = kernel_of_neg_distance(*v);
            }
        }
    }
}

/// The kernel `2^(min(t, 0)/16)` of a negative squared distance `t` in scaled coordinates,
/// as [`avx512::kernels_of_neg_distances`] computes it.
#[inline(always)]
#[expect(
    clippy::manual_clamp,
    reason = "clamp keeps a NaN; min, like `_mm512_min_pd(t, 0)`, returns 0 for it"
)]
pub(crate) fn kernel_of_neg_distance(t: f64) -> f64 {
    let t = t.min(0.0).max(LOWEST);
    let shifted = t + ROUND_MAGIC;
    let k = shifted - ROUND_MAGIC;
    let r = t - k;
    let p = POLY[..6]
        .iter()
        .rev()
        .fold(POLY[6], |p, &c| p.mul_add(r, c));
    let value = TABLE[(shifted.to_bits() & 15) as usize] * p;
    scale_by_power_of_two(value, (k * 0.0625).floor())
}

/// `value · 2^e` correctly rounded (what `vscalefpd` computes) for an integral
/// `e ∈ [−1100, 0]` and a normal `value`: one exact scaling to a normal number, then, when the
/// result is subnormal, one rounding multiplication.
#[inline(always)]
fn scale_by_power_of_two(value: f64, e: f64) -> f64 {
    let power = |e: i64| f64::from_bits(((e + 1023) as u64) << 52);
    let e = e as i64;
    if e >= -1022 {
        value * power(e)
    } else {
        value * power(e + 600) * power(-600)
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) mod avx512 {
    //! The AVX-512F vector kernel.

    use std::arch::x86_64::{
        __m512d, _mm512_add_pd, _mm512_castpd_si512, _mm512_fmadd_pd, _mm512_max_pd, _mm512_min_pd,
        _mm512_mul_pd, _mm512_permutex2var_pd, _mm512_scalef_pd, _mm512_set1_pd, _mm512_setzero_pd,
        _mm512_sub_pd,
    };

    use super::{BLOCK, LOWEST, POLY, ROUND_MAGIC, TABLE, VECTORS, WIDTH, kernel_of_neg_distance};

    /// [`super::kernels_in_place`] on vectors: blocks of [`BLOCK`] values, then the rest one by
    /// one (the same operations, so the same bits).
    #[target_feature(enable = "avx512f")]
    pub(super) fn kernels_in_place(values: &mut [f64]) {
        let (blocks, rest) = values.as_chunks_mut::<BLOCK>();
        for block in blocks {
            let t: [[f64; WIDTH]; VECTORS] = bytemuck::cast(*block);
            *block = bytemuck::cast(
                kernels_of_neg_distances(t.map(bytemuck::cast))
                    .map(|v| -> [f64; WIDTH] { bytemuck::cast(v) }),
            );
        }
        for v in rest {
            *v = kernel_of_neg_distance(*v);
        }
    }

    /// `2^(min(t, 0)/16)` lane-wise: the operations of [`super::kernel_of_neg_distance`], each
    /// step over all the vectors of a block so that their dependency chains interleave.
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub(crate) fn kernels_of_neg_distances(t: [__m512d; VECTORS]) -> [__m512d; VECTORS] {
        let (table_low, table_high): (__m512d, __m512d) = (
            bytemuck::cast::<[f64; WIDTH], _>(TABLE[..WIDTH].try_into().expect("8 entries")),
            bytemuck::cast::<[f64; WIDTH], _>(TABLE[WIDTH..].try_into().expect("8 entries")),
        );
        let (zero, lowest) = (_mm512_setzero_pd(), _mm512_set1_pd(LOWEST));
        let magic = _mm512_set1_pd(ROUND_MAGIC);
        let t = t.map(|t| _mm512_max_pd(_mm512_min_pd(t, zero), lowest));
        let shifted = t.map(|t| _mm512_add_pd(t, magic));
        let k = shifted.map(|s| _mm512_sub_pd(s, magic));
        let r: [__m512d; VECTORS] = std::array::from_fn(|v| _mm512_sub_pd(t[v], k[v]));
        let mut p = [_mm512_set1_pd(POLY[6]); VECTORS];
        for &c in POLY[..6].iter().rev() {
            let c = _mm512_set1_pd(c);
            for (p, &r) in p.iter_mut().zip(&r) {
                *p = _mm512_fmadd_pd(*p, r, c);
            }
        }
        let sixteenth = _mm512_set1_pd(0.0625);
        std::array::from_fn(|v| {
            // The low four bits of `shifted` are k mod 16; bit 3 picks the table's high half.
            let index = _mm512_castpd_si512(shifted[v]);
            let entry = _mm512_permutex2var_pd(table_low, index, table_high);
            let value = _mm512_mul_pd(entry, p[v]);
            _mm512_scalef_pd(value, _mm512_mul_pd(k[v], sixteenth))
        })
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) mod avx2 {
    //! The AVX2 + FMA vector kernel, for CPUs without AVX-512: the table read by a gather and
    //! the scaling by two exact multiplications by powers of two, as the portable code's
    //! subnormal branch does (the first is exact for every `e`, so the result is the one
    //! correctly rounded `value · 2^e` either way).

    use std::arch::x86_64::{
        __m256d, _mm256_add_pd, _mm256_and_si256, _mm256_castpd_si256, _mm256_castsi256_pd,
        _mm256_floor_pd, _mm256_fmadd_pd, _mm256_i64gather_pd, _mm256_max_pd, _mm256_min_pd,
        _mm256_mul_pd, _mm256_set1_epi64x, _mm256_set1_pd, _mm256_setzero_pd, _mm256_slli_epi64,
        _mm256_sub_pd,
    };

    use super::{BLOCK, LOWEST, POLY, ROUND_MAGIC, TABLE, kernel_of_neg_distance};

    /// f64 values per 256-bit vector.
    pub(crate) const WIDTH: usize = 4;
    /// Vectors per step of [`kernels_of_neg_distances`]: half the sixteen registers.
    pub(crate) const VECTORS: usize = 8;

    /// [`super::kernels_in_place`] on vectors: blocks of [`BLOCK`] values, then the rest one by
    /// one (the same operations, so the same bits).
    #[target_feature(enable = "avx2,fma")]
    pub(super) fn kernels_in_place(values: &mut [f64]) {
        let (blocks, rest) = values.as_chunks_mut::<{ WIDTH * VECTORS }>();
        for block in blocks {
            let t: [[f64; WIDTH]; VECTORS] = bytemuck::cast(*block);
            *block = bytemuck::cast(
                kernels_of_neg_distances(t.map(bytemuck::cast))
                    .map(|v| -> [f64; WIDTH] { bytemuck::cast(v) }),
            );
        }
        for v in rest {
            *v = kernel_of_neg_distance(*v);
        }
        const _: () = assert!(BLOCK.is_multiple_of(WIDTH * VECTORS));
    }

    /// `2^(min(t, 0)/16)` lane-wise: the operations of [`super::kernel_of_neg_distance`], each
    /// step over all the vectors so that their dependency chains interleave.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub(crate) fn kernels_of_neg_distances(t: [__m256d; VECTORS]) -> [__m256d; VECTORS] {
        let (zero, lowest) = (_mm256_setzero_pd(), _mm256_set1_pd(LOWEST));
        let magic = _mm256_set1_pd(ROUND_MAGIC);
        let t = t.map(|t| _mm256_max_pd(_mm256_min_pd(t, zero), lowest));
        let shifted = t.map(|t| _mm256_add_pd(t, magic));
        let k = shifted.map(|s| _mm256_sub_pd(s, magic));
        let r: [__m256d; VECTORS] = std::array::from_fn(|v| _mm256_sub_pd(t[v], k[v]));
        let mut p = [_mm256_set1_pd(POLY[6]); VECTORS];
        for &c in POLY[..6].iter().rev() {
            let c = _mm256_set1_pd(c);
            for (p, &r) in p.iter_mut().zip(&r) {
                *p = _mm256_fmadd_pd(*p, r, c);
            }
        }
        let (sixteenth, low_bits) = (_mm256_set1_pd(0.0625), _mm256_set1_epi64x(15));
        // `e + 600 + 1023 + 2^52` holds the biased exponent of 2^(e + 600) in its low bits.
        let biased = _mm256_set1_pd(600.0 + 1023.0 + 4_503_599_627_370_496.0);
        let down = _mm256_castsi256_pd(_mm256_set1_epi64x((1023 - 600) << 52));
        std::array::from_fn(|v| {
            // The low four bits of `shifted` are k mod 16.
            let index = _mm256_and_si256(_mm256_castpd_si256(shifted[v]), low_bits);
            #[allow(unsafe_code)]
            // SAFETY: every index is in 0..16, inside the table.
            let entry = unsafe { _mm256_i64gather_pd::<8>(TABLE.as_ptr(), index) };
            let value = _mm256_mul_pd(entry, p[v]);
            let e = _mm256_floor_pd(_mm256_mul_pd(k[v], sixteenth));
            let up = _mm256_slli_epi64::<52>(_mm256_castpd_si256(_mm256_add_pd(e, biased)));
            _mm256_mul_pd(_mm256_mul_pd(value, _mm256_castsi256_pd(up)), down)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base_two_kernel_matches_libm() {
        let mut worst: f64 = 0.0;
        let mut t: f64 = 0.0;
        while t > -16.0 * 1000.0 {
            let exact = (t / 16.0).exp2();
            worst = worst.max((kernel_of_neg_distance(t) - exact).abs() / exact);
            t -= 0.0731;
        }
        assert!(worst < 1e-15, "worst relative error {worst}");
        assert_eq!(kernel_of_neg_distance(0.0), 1.0);
        assert_eq!(kernel_of_neg_distance(3.0), 1.0);
        assert_eq!(kernel_of_neg_distance(-16.0), 0.5);
        assert_eq!(kernel_of_neg_distance(-16.0 * 1200.0), 0.0);
        assert_eq!(kernel_of_neg_distance(f64::NEG_INFINITY), 0.0);
        // Subnormal results are rounded once, like the vector scaling.
        let tiny = kernel_of_neg_distance(-16.0 * 1050.0);
        assert!(tiny > 0.0 && tiny < f64::MIN_POSITIVE);
        assert_eq!(tiny, 2f64.powi(-1050));
    }

    #[test]
    fn every_vector_path_gives_the_scalar_bits() {
        // Near 0, through the subnormal results, and beyond the lowest T.
        let mut values: Vec<f64> = (0..3 * BLOCK + 5).map(|i| -0.37 * i as f64).collect();
        values.extend((0..4 * BLOCK).map(|i| -16.0 * 1000.0 - 13.7 * i as f64));
        values.extend([0.0, -0.0, 3.0, f64::NEG_INFINITY, f64::NAN, -16.0 * 1022.0]);
        let expected: Vec<f64> = values.iter().map(|&t| kernel_of_neg_distance(t)).collect();
        let same = |got: &[f64]| {
            got.iter()
                .zip(&expected)
                .all(|(g, e)| g.to_bits() == e.to_bits())
        };
        let mut dispatched = values.clone();
        kernels_in_place(&mut dispatched);
        assert!(same(&dispatched));
        #[cfg(target_arch = "x86_64")]
        if Vectors::detect() != Vectors::Portable {
            let mut on_avx2 = values.clone();
            #[allow(unsafe_code)]
            // SAFETY: AVX-512 or AVX2 with FMA detected; every such CPU has AVX2 and FMA.
            unsafe {
                avx2::kernels_in_place(&mut on_avx2)
            };
            assert!(same(&on_avx2));
        }
    }
}
