//! Kernel sums of pruned posterior queries: dot products against blocks of points centred at
//! their boxes, through a power of two without a table.
//!
//! In units where the kernel is `2^x` ([`UNIT_SCALE`]: the [`crate::query::gaussian`] coordinates over
//! 4, an exact scaling), a block of points z with centre c and a query q give
//! `x = −‖q − z‖² = −‖q − c‖² − ‖z − c‖² + 2 (q − c)·(z − c)`: per pair one addition and a
//! multiply-add per feature, where the direct differences of [`crate::query::sums`] cost a
//! subtraction more. Centring keeps the cancellation small: the rounding of x is a few ulps of
//! `‖q − c‖² + ‖z − c‖²`, at most about 10⁻¹³ of the kernel for any pair the pruning leaves to
//! sum (squared distances below a few hundred).
//!
//! `2^x` for `x ∈ [−1021, 0]`: x rounded to an integer k (by adding [`ROUND_MAGIC`], whose
//! low bits then hold k), `2^(x − k)` by a polynomial of degree 7 (relative error 5.5·10⁻¹¹,
//! which the pruning charges to its 10⁻⁹ budget beside the neglected mass; each degree more
//! costs 4–10% of the sums, and degree 9 gives 1.8·10⁻¹⁴), and its exponent moved by k
//! through an integer addition of `k · 2^52` to its bits (exact: the result stays normal).
//! Below −1021 the kernel is taken as `2^−1021`: a point there adds at most 4.5·10⁻³⁰⁸ of its
//! counts.
//!
//! Per query the sums run in [`LANES`] lanes (point j of a block in lane j mod 8) over the
//! blocks it visits, in order, so a query's result depends on nothing but itself, the points
//! and the blocks it visits. The AVX-512, AVX2 and portable paths do the same IEEE operations
//! in the same order and give the same bits.

use crate::query::gaussian::{BLOCK, Vectors};
use crate::query::sums::Strip;

/// Lanes of a query's sums: one 512-bit vector, two 256-bit ones.
const LANES: usize = 8;

/// The factor from [`crate::query::gaussian::coordinate_scale`] coordinates (kernel `2^(−d²/16)`) to
/// these (kernel `2^(−d²)`): a power of two, so the scaling is exact.
pub(crate) const UNIT_SCALE: f64 = 0.25;

/// Lowest exponent kept: `2^(LOWEST − ½)` is still a normal number.
const LOWEST: f64 = -1021.0;

/// `1.5 · 2^52`: adding it to x ∈ [−1021, 0] rounds x to an integer k held in the low bits,
/// which a left shift by 52 makes `k · 2^52`, two's complement.
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;

/// `2^r` for `|r| ≤ ½`: coefficients of r^0..r^7 of the Chebyshev interpolant of degree 7
/// (relative error 5.5·10⁻¹¹ with these rounded coefficients).
const POLY: [f64; 8] = [
    0.999_999_999_959_561_8,
    0.693_147_180_556_832_4,
    0.240_226_512_134_980_92,
    5.550_410_906_325_866_5e-2,
    9.618_025_613_318_034e-3,
    1.333_347_847_368_541_6e-3,
    1.546_972_962_411_829_6e-4,
    1.530_370_071_136_569_3e-5,
];

/// The polynomial's relative error bound, with room for its evaluation's rounding.
pub(crate) const POLY_ERROR: f64 = 6e-11;

/// The highest power of [`POLY`], whose coefficient starts the Horner scheme.
const DEGREE: usize = POLY.len() - 1;

/// Training points in [`UNIT_SCALE`] coordinates, in blocks of [`BLOCK`] points: per block
/// its centre, and one [`Strip`] per feature of the points less the centre, then `−‖z − c‖²`,
/// the successes and the failures. The last block is padded with points of no trials at the
/// centre, which add nothing to any sum.
#[derive(Debug, Clone)]
pub(crate) struct CentredPoints {
    features: usize,
    len: usize,
    centres: Vec<f64>,
    strips: Vec<Strip>,
}

/// One block of [`CentredPoints`].
struct Block<'a> {
    centre: &'a [f64],
    columns: &'a [Strip],
    norms: &'a Strip,
    s: &'a Strip,
    u: &'a Strip,
}

/// A query's sums `Σ K s` and `Σ K u`, lane-wise.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Lanes {
    s: [f64; LANES],
    u: [f64; LANES],
}

impl Lanes {
    /// `(Σ K s, Σ K u)`: the lanes summed in order.
    pub(crate) fn totals(&self) -> (f64, f64) {
        (self.s.iter().sum(), self.u.iter().sum())
    }
}

impl CentredPoints {
    /// The points `rows` (row-major, `features` wide, [`UNIT_SCALE`] coordinates) with their
    /// successes and failures, blocked in order around the given centres (`features` values
    /// per block of [`BLOCK`] points).
    pub(crate) fn new(
        rows: &[f64],
        features: usize,
        successes: &[f64],
        failures: &[f64],
        centres: Vec<f64>,
    ) -> Self {
        let len = successes.len();
        let blocks = len.div_ceil(BLOCK);
        debug_assert_eq!(centres.len(), blocks * features);
        let stride = features + 3;
        let mut strips = vec![Strip::ZERO; blocks * stride];
        for i in 0..len {
            let (b, lane) = (i / BLOCK, i % BLOCK);
            let block = &mut strips[b * stride..(b + 1) * stride];
            let centre = &centres[b * features..(b + 1) * features];
            let mut norm = 0.0;
            for ((strip, &z), &c) in block.iter_mut().zip(&rows[i * features..]).zip(centre) {
                let d = z - c;
                strip.0[lane] = d;
                norm = (-d).mul_add(d, norm);
            }
            block[features].0[lane] = norm;
            block[features + 1].0[lane] = successes[i];
            block[features + 2].0[lane] = failures[i];
        }
        Self {
            features,
            len,
            centres,
            strips,
        }
    }

    /// Number of points.
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    /// The blocks in order.
    fn blocks(&self) -> impl Iterator<Item = Block<'_>> {
        let a = self.features;
        self.strips
            .chunks_exact(a + 3)
            .enumerate()
            .map(move |(b, block)| Block {
                centre: &self.centres[b * a..(b + 1) * a],
                columns: &block[..a],
                norms: &block[a],
                s: &block[a + 1],
                u: &block[a + 2],
            })
    }
}

/// Adds to every query's lanes (rows of `queries` in [`UNIT_SCALE`] coordinates, one lane
/// pair per query) its kernel sums over the blocks it visits: with `visit`, query q reads
/// block b only where `visit[b · queries + q]` (block-major, so that a block's flags share a
/// cache line or two); without, every block. Each block serves all the queries while it is in
/// the L1 cache.
pub(crate) fn accumulate(
    points: &CentredPoints,
    queries: &[f64],
    visit: Option<&[bool]>,
    lanes: &mut [Lanes],
) {
    match Vectors::detect() {
        #[cfg(target_arch = "x86_64")]
        #[allow(unsafe_code)]
        // SAFETY: the CPU has AVX-512F, the only target feature the function enables.
        Vectors::Avx512 => unsafe { avx512::accumulate(points, queries, visit, lanes) },
        #[cfg(target_arch = "x86_64")]
        #[allow(unsafe_code)]
        // SAFETY: the CPU has AVX2 and FMA, the function's target features.
        Vectors::Avx2 => unsafe { avx2::accumulate(points, queries, visit, lanes) },
        Vectors::Portable => over_blocks(points, queries, visit, lanes, portable_block),
    }
}

/// A block's offsets to every query of an [`accumulate`] call: `h = 2 (q − c)` and
/// `−‖q − c‖²`.
struct Offsets {
    /// Feature k of query q at `k · queries + q`, so that they are made in vector code over
    /// queries stored feature-major.
    h: Vec<f64>,
    norms: Vec<f64>,
    queries: usize,
}

impl Offsets {
    /// Feature k of query q's offset.
    #[inline(always)]
    fn h(&self, k: usize, q: usize) -> f64 {
        self.h[k * self.queries + q]
    }
}

/// The block loop of [`accumulate`], with `step` adding one block's sums of one query (given
/// the block's offsets to all the queries) into its lanes.
#[inline(always)]
fn over_blocks(
    points: &CentredPoints,
    queries: &[f64],
    visit: Option<&[bool]>,
    lanes: &mut [Lanes],
    step: impl Fn(&Block, &Offsets, usize, &mut Lanes),
) {
    let (a, m) = (points.features, lanes.len());
    if m == 0 {
        return;
    }
    let mut columns = vec![0.0; a * m];
    for (q, row) in queries.chunks_exact(a.max(1)).enumerate().take(m) {
        for (k, &v) in row.iter().enumerate().take(a) {
            columns[k * m + q] = v;
        }
    }
    let mut offsets = Offsets {
        h: vec![0.0; a * m],
        norms: vec![0.0; m],
        queries: m,
    };
    let mut visiting: Vec<usize> = (0..m).collect();
    for (b, block) in points.blocks().enumerate() {
        // The queries that visit the block, listed without a branch per query: a
        // data-dependent branch there is mispredicted about as often as it is taken.
        let count = match visit {
            Some(visit) => {
                let mut count = 0;
                for (q, &v) in visit[b * m..(b + 1) * m].iter().enumerate() {
                    visiting[count] = q;
                    count += usize::from(v);
                }
                count
            }
            None => m,
        };
        if count == 0 {
            continue;
        }
        offsets.norms.fill(0.0);
        let by_feature = columns.chunks_exact(m).zip(offsets.h.chunks_exact_mut(m));
        for ((column, h), &c) in by_feature.zip(block.centre) {
            for ((h, &q), norm) in h.iter_mut().zip(column).zip(offsets.norms.iter_mut()) {
                let d = q - c;
                *h = d + d;
                *norm = (-d).mul_add(d, *norm);
            }
        }
        for &q in &visiting[..count] {
            step(&block, &offsets, q, &mut lanes[q]);
        }
    }
}

/// `2^x` for `x ≤ 0` (see the module documentation), as the vector path computes it.
#[inline(always)]
fn power_of_two(x: f64) -> f64 {
    // `x > LOWEST ? x : LOWEST`, as `_mm256_max_pd(x, LOWEST)`: a NaN gives LOWEST.
    let x = if x > LOWEST { x } else { LOWEST };
    let shifted = x + ROUND_MAGIC;
    let r = x - (shifted - ROUND_MAGIC);
    let p = POLY[..DEGREE]
        .iter()
        .rev()
        .fold(POLY[DEGREE], |p, &c| p.mul_add(r, c));
    f64::from_bits(p.to_bits().wrapping_add(shifted.to_bits() << 52))
}

/// The portable block step: the operations of [`avx2::accumulate_block`], lane by lane.
#[inline(always)]
fn portable_block(block: &Block, offsets: &Offsets, query: usize, lanes: &mut Lanes) {
    for j in 0..BLOCK {
        let mut x = block.norms.0[j] + offsets.norms[query];
        for (k, column) in block.columns.iter().enumerate() {
            x = offsets.h(k, query).mul_add(column.0[j], x);
        }
        let k = power_of_two(x);
        let l = j % LANES;
        lanes.s[l] = k.mul_add(block.s.0[j], lanes.s[l]);
        lanes.u[l] = k.mul_add(block.u.0[j], lanes.u[l]);
    }
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    //! The AVX-512F path of [`super::accumulate`]: a block is eight vectors, one per lane
    //! group, and their exponents are eight independent chains.

    use std::arch::x86_64::{
        __m512d, _mm512_add_epi64, _mm512_add_pd, _mm512_castpd_si512, _mm512_castsi512_pd,
        _mm512_fmadd_pd, _mm512_max_pd, _mm512_set1_pd, _mm512_slli_epi64, _mm512_sub_pd,
    };

    use super::{
        BLOCK, Block, CentredPoints, DEGREE, LANES, LOWEST, Lanes, Offsets, POLY, ROUND_MAGIC,
        Strip,
    };

    /// Vectors per block.
    const VECTORS: usize = BLOCK / LANES;

    /// [`super::accumulate`] on 512-bit vectors.
    #[target_feature(enable = "avx512f")]
    pub(super) fn accumulate(
        points: &CentredPoints,
        queries: &[f64],
        visit: Option<&[bool]>,
        lanes: &mut [Lanes],
    ) {
        super::over_blocks(points, queries, visit, lanes, |b, o, q, l| {
            accumulate_block(b, o, q, l)
        });
    }

    /// The vectors of a strip.
    #[inline(always)]
    fn vectors(strip: &Strip) -> [__m512d; VECTORS] {
        let (chunks, _) = strip.0.as_chunks::<LANES>();
        std::array::from_fn(|v| bytemuck::cast(chunks[v]))
    }

    /// Adds one block's kernel sums of one query into its lanes.
    #[target_feature(enable = "avx512f")]
    fn accumulate_block(block: &Block, offsets: &Offsets, query: usize, lanes: &mut Lanes) {
        let norm = _mm512_set1_pd(offsets.norms[query]);
        let mut x = vectors(block.norms).map(|n| _mm512_add_pd(n, norm));
        for (k, column) in block.columns.iter().enumerate() {
            let h = _mm512_set1_pd(offsets.h(k, query));
            for (x, z) in x.iter_mut().zip(vectors(column)) {
                *x = _mm512_fmadd_pd(h, z, *x);
            }
        }
        let (lowest, magic) = (_mm512_set1_pd(LOWEST), _mm512_set1_pd(ROUND_MAGIC));
        let x = x.map(|x| _mm512_max_pd(x, lowest));
        let shifted = x.map(|x| _mm512_add_pd(x, magic));
        let r: [__m512d; VECTORS] =
            std::array::from_fn(|v| _mm512_sub_pd(x[v], _mm512_sub_pd(shifted[v], magic)));
        let mut p = [_mm512_set1_pd(POLY[DEGREE]); VECTORS];
        for &c in POLY[..DEGREE].iter().rev() {
            let c = _mm512_set1_pd(c);
            for (p, &r) in p.iter_mut().zip(&r) {
                *p = _mm512_fmadd_pd(*p, r, c);
            }
        }
        let (counts_s, counts_u) = (vectors(block.s), vectors(block.u));
        let mut s: __m512d = bytemuck::cast(lanes.s);
        let mut u: __m512d = bytemuck::cast(lanes.u);
        for v in 0..VECTORS {
            let power = _mm512_slli_epi64::<52>(_mm512_castpd_si512(shifted[v]));
            let k = _mm512_castsi512_pd(_mm512_add_epi64(_mm512_castpd_si512(p[v]), power));
            s = _mm512_fmadd_pd(k, counts_s[v], s);
            u = _mm512_fmadd_pd(k, counts_u[v], u);
        }
        lanes.s = bytemuck::cast(s);
        lanes.u = bytemuck::cast(u);
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    //! The AVX2 + FMA path of [`super::accumulate`]: the even vectors of a block feed lanes
    //! 0..4, the odd ones lanes 4..8.

    use std::arch::x86_64::{
        __m256d, _mm256_add_epi64, _mm256_add_pd, _mm256_castpd_si256, _mm256_castsi256_pd,
        _mm256_fmadd_pd, _mm256_max_pd, _mm256_set1_pd, _mm256_setzero_pd, _mm256_slli_epi64,
        _mm256_sub_pd,
    };

    use super::{
        BLOCK, Block, CentredPoints, DEGREE, LOWEST, Lanes, Offsets, POLY, ROUND_MAGIC, Strip,
    };

    /// f64 values per vector.
    const WIDTH: usize = 4;
    /// Vectors per block.
    const VECTORS: usize = BLOCK / WIDTH;
    /// Exponents summed at a time: enough independent multiply-add chains to fill both
    /// pipes (latency 4), in nine registers.
    const CHAINS: usize = 8;
    /// Vectors per step of the powers.
    const STEP: usize = 4;

    /// [`super::accumulate`] on 256-bit vectors.
    #[target_feature(enable = "avx2,fma")]
    pub(super) fn accumulate(
        points: &CentredPoints,
        queries: &[f64],
        visit: Option<&[bool]>,
        lanes: &mut [Lanes],
    ) {
        super::over_blocks(points, queries, visit, lanes, |b, o, q, l| {
            accumulate_block(b, o, q, l)
        });
    }

    /// Vector `v` of a strip.
    #[inline(always)]
    fn vector(strip: &Strip, v: usize) -> __m256d {
        bytemuck::cast(strip.0.as_chunks::<WIDTH>().0[v])
    }

    /// Adds one block's kernel sums of one query into its lanes.
    #[target_feature(enable = "avx2,fma")]
    pub(super) fn accumulate_block(
        block: &Block,
        offsets: &Offsets,
        query: usize,
        lanes: &mut Lanes,
    ) {
        let norm = _mm256_set1_pd(offsets.norms[query]);
        // All the block's exponents first, then their powers.
        let mut xs = [_mm256_setzero_pd(); VECTORS];
        for (part, xs) in xs.as_chunks_mut::<CHAINS>().0.iter_mut().enumerate() {
            let first = part * CHAINS;
            let mut x: [__m256d; CHAINS] =
                std::array::from_fn(|v| _mm256_add_pd(vector(block.norms, first + v), norm));
            for (k, column) in block.columns.iter().enumerate() {
                let h = _mm256_set1_pd(offsets.h(k, query));
                for (v, x) in x.iter_mut().enumerate() {
                    *x = _mm256_fmadd_pd(h, vector(column, first + v), *x);
                }
            }
            *xs = x;
        }
        let (lowest, magic) = (_mm256_set1_pd(LOWEST), _mm256_set1_pd(ROUND_MAGIC));
        let [mut s_low, mut s_high]: [__m256d; 2] = bytemuck::cast(lanes.s);
        let [mut u_low, mut u_high]: [__m256d; 2] = bytemuck::cast(lanes.u);
        for (step, x) in xs.as_chunks::<STEP>().0.iter().enumerate() {
            let first = step * STEP;
            let x = x.map(|x| _mm256_max_pd(x, lowest));
            let shifted = x.map(|x| _mm256_add_pd(x, magic));
            let r: [__m256d; STEP] =
                std::array::from_fn(|v| _mm256_sub_pd(x[v], _mm256_sub_pd(shifted[v], magic)));
            let mut p = [_mm256_set1_pd(POLY[DEGREE]); STEP];
            for &c in POLY[..DEGREE].iter().rev() {
                let c = _mm256_set1_pd(c);
                for (p, &r) in p.iter_mut().zip(&r) {
                    *p = _mm256_fmadd_pd(*p, r, c);
                }
            }
            let kernel = |v: usize| {
                let power = _mm256_slli_epi64::<52>(_mm256_castpd_si256(shifted[v]));
                _mm256_castsi256_pd(_mm256_add_epi64(_mm256_castpd_si256(p[v]), power))
            };
            for v in (0..STEP).step_by(2) {
                let (even, odd) = (kernel(v), kernel(v + 1));
                s_low = _mm256_fmadd_pd(even, vector(block.s, first + v), s_low);
                u_low = _mm256_fmadd_pd(even, vector(block.u, first + v), u_low);
                s_high = _mm256_fmadd_pd(odd, vector(block.s, first + v + 1), s_high);
                u_high = _mm256_fmadd_pd(odd, vector(block.u, first + v + 1), u_high);
            }
        }
        lanes.s = bytemuck::cast([s_low, s_high]);
        lanes.u = bytemuck::cast([u_low, u_high]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::ChaCha12Rng;
    use rand::{RngExt, SeedableRng};

    /// `n` points over `a` features in clusters of width `spread` around `origin`, blocked
    /// around their blocks' means, with random counts; and the rows, successes, failures.
    fn points(
        n: usize,
        a: usize,
        origin: f64,
        spread: f64,
        seed: u64,
    ) -> (CentredPoints, Vec<f64>, Vec<f64>, Vec<f64>) {
        let mut rng = ChaCha12Rng::seed_from_u64(seed);
        let rows: Vec<f64> = (0..n * a)
            .map(|_| origin + rng.random_range(-spread..spread))
            .collect();
        let s: Vec<f64> = (0..n).map(|_| rng.random_range(0..3) as f64).collect();
        let u: Vec<f64> = (0..n).map(|_| rng.random_range(0..2) as f64).collect();
        let mut centres = Vec::new();
        for b in 0..n.div_ceil(BLOCK) {
            let block = &rows[b * BLOCK * a..((b + 1) * BLOCK).min(n) * a];
            let count = (block.len() / a.max(1)) as f64;
            centres.extend((0..a).map(|k| block.iter().skip(k).step_by(a).sum::<f64>() / count));
        }
        let points = CentredPoints::new(&rows, a, &s, &u, centres);
        (points, rows, s, u)
    }

    #[test]
    fn the_power_of_two_is_libms_within_its_polynomial() {
        let mut worst: f64 = 0.0;
        let mut x: f64 = 0.0;
        while x > -1021.0 {
            let exact = x.exp2();
            worst = worst.max((power_of_two(x) - exact).abs() / exact);
            x -= 0.004_57;
        }
        assert!(worst < POLY_ERROR, "worst relative error {worst}");
        assert!((power_of_two(0.0) - 1.0).abs() < POLY_ERROR);
        assert_eq!(power_of_two(-1.0) * 2.0, power_of_two(0.0));
        let floor = power_of_two(LOWEST);
        assert!((floor / (2.0 * f64::MIN_POSITIVE) - 1.0).abs() < POLY_ERROR);
        assert_eq!(power_of_two(-1100.0), floor);
        assert_eq!(power_of_two(f64::NAN), floor);
        assert_eq!(power_of_two(f64::NEG_INFINITY), floor);
    }

    #[test]
    fn sums_are_the_direct_kernels_near_and_far_from_the_origin() {
        // Far from the origin the expanded distance about 0 would lose ‖z‖²·ε, here 10⁻⁸ of
        // the exponent; about the blocks' centres it loses a few ulps, far below the
        // polynomial's error.
        for origin in [0.0, 3.0e3] {
            let (n, a) = (3 * BLOCK + 11, 4);
            let (points, rows, s, u) = points(n, a, origin, 3.0, 5);
            let mut rng = ChaCha12Rng::seed_from_u64(6);
            let queries: Vec<f64> = (0..9 * a)
                .map(|_| origin + rng.random_range(-4.0..4.0))
                .collect();
            let mut lanes = vec![Lanes::default(); 9];
            accumulate(&points, &queries, None, &mut lanes);
            for (q, lane) in queries.chunks_exact(a).zip(&lanes) {
                let (mut es, mut eu) = (0.0, 0.0);
                for (j, z) in rows.chunks_exact(a).enumerate() {
                    let d2: f64 = q.iter().zip(z).map(|(q, z)| (q - z).powi(2)).sum();
                    es += (-d2).exp2() * s[j];
                    eu += (-d2).exp2() * u[j];
                }
                let (ks, ku) = lane.totals();
                let error = ((ks - es).abs() / es).max((ku - eu).abs() / eu);
                assert!(
                    error < POLY_ERROR,
                    "origin {origin}: relative error {error}"
                );
            }
        }
    }

    /// A path of [`accumulate`].
    type Path = fn(&CentredPoints, &[f64], Option<&[bool]>, &mut [Lanes]);

    #[test]
    fn every_vector_path_gives_the_portable_bits() {
        for (n, a) in [(5, 2), (BLOCK, 9), (4 * BLOCK + 17, 9), (200, 1), (70, 0)] {
            let (points, ..) = points(n, a, 1.0, 6.0, 7);
            let m = 11;
            let mut rng = ChaCha12Rng::seed_from_u64(8);
            let queries: Vec<f64> = (0..m * a).map(|_| rng.random_range(-5.0..7.0)).collect();
            let visit: Vec<bool> = (0..m * n.div_ceil(BLOCK))
                .map(|_| rng.random_bool(0.7))
                .collect();
            let run = |path: Path| {
                let mut lanes = vec![Lanes::default(); m];
                path(&points, &queries, Some(&visit), &mut lanes);
                path(&points, &queries, None, &mut lanes);
                lanes
                    .iter()
                    .flat_map(|l| l.s.iter().chain(&l.u).map(|v| v.to_bits()))
                    .collect::<Vec<u64>>()
            };
            let portable = run(|p, q, v, l| over_blocks(p, q, v, l, portable_block));
            assert_eq!(run(accumulate), portable, "n = {n}, a = {a}");
            #[cfg(target_arch = "x86_64")]
            if Vectors::detect() != Vectors::Portable {
                #[allow(unsafe_code)]
                // SAFETY: AVX-512 or AVX2 with FMA detected; every such CPU has AVX2 and FMA.
                let on_avx2 = run(|p, q, v, l| unsafe { avx2::accumulate(p, q, v, l) });
                assert_eq!(on_avx2, portable, "AVX2, n = {n}, a = {a}");
            }
        }
    }
}
