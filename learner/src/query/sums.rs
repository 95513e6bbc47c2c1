//! Kernel sums of posterior queries: squared differences over aligned blocks of training points, through the power-of-two kernel of [`crate::query::gaussian`].
//!
//! Per pair and feature the distance costs a subtraction and a fused multiply-add, so it is as
//! accurate as the coordinates wherever the points lie. The AVX-512, AVX2 and portable paths
//! do the same IEEE operations in the same order and give the same bits.

use crate::query::gaussian::{BLOCK, VECTORS, Vectors, WIDTH, kernel_of_neg_distance};

/// One value per point of a block, on its own cache lines, so that every vector load of the
/// block loop is aligned (a load that straddles two lines costs two).
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
pub(crate) struct Strip(pub(crate) [f64; BLOCK]);

impl Strip {
    pub(crate) const ZERO: Strip = Strip([0.0; BLOCK]);
}

/// Training points in scaled coordinates ([`crate::query::gaussian::coordinate_scale`]) with their
/// trial counts, in blocks of [`BLOCK`] points: per block one [`Strip`] per feature, then the
/// successes and the failures, contiguous. The last block is padded with points of no trials
/// (all zero), which add nothing to any sum.
#[derive(Debug, Clone)]
pub(crate) struct ScaledPoints {
    features: usize,
    len: usize,
    strips: Vec<Strip>,
}

/// One block of [`ScaledPoints`].
struct Block<'a> {
    columns: &'a [Strip],
    s: &'a Strip,
    u: &'a Strip,
}

impl ScaledPoints {
    /// No points over `features` columns.
    pub(crate) fn empty(features: usize) -> Self {
        Self {
            features,
            len: 0,
            strips: Vec::new(),
        }
    }

    /// Number of points.
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    /// Strips per block: the features and the two counts.
    fn stride(&self) -> usize {
        self.features + 2
    }

    /// Appends the point `z` (one value per feature) with its successes and failures.
    pub(crate) fn push(&mut self, z: &[f64], successes: f64, failures: f64) {
        let lane = self.len % BLOCK;
        if lane == 0 {
            let stride = self.stride();
            self.strips.resize(self.strips.len() + stride, Strip::ZERO);
        }
        let start = self.strips.len() - self.stride();
        let block = &mut self.strips[start..];
        for (strip, &v) in block.iter_mut().zip(z) {
            strip.0[lane] = v;
        }
        let counts = &mut block[self.features..];
        counts[0].0[lane] = successes;
        counts[1].0[lane] = failures;
        self.len += 1;
    }

    /// The blocks in order.
    fn blocks(&self) -> impl Iterator<Item = Block<'_>> {
        self.strips.chunks_exact(self.stride()).map(|block| {
            let (columns, counts) = block.split_at(self.features);
            Block {
                columns,
                s: &counts[0],
                u: &counts[1],
            }
        })
    }
}

/// Per-lane partial sums of one query, `Σ K s` and `Σ K u`.
#[derive(Clone)]
struct Lanes {
    s: Strip,
    u: Strip,
}

/// For every scaled query (rows of `queries`, one value per feature of `points`), the sums
/// `(Σ_j K_j s_j, Σ_j K_j u_j)` over the points' successes s and failures u, with
/// `K_j = 2^(−‖q − z_j‖²/16)`, the kernel against every point, written to `sums`, without
/// storing kernel values. Each difference is squared and summed in feature order by one fused
/// multiply-add, so the distance is as accurate as the coordinates wherever the points lie
/// (the expanded `‖q‖² + ‖z‖² − 2 q·z` would lose `‖z‖²·ε` to cancellation, much of a small
/// distance far from the origin). Each block of points serves all the queries while it is in
/// the L1 cache (the columns of all points are not). Per query the sums run lane-wise over the
/// blocks in order, then over the lanes, so a query's result depends on nothing but itself and
/// the points.
pub(crate) fn kernel_sums(points: &ScaledPoints, queries: &[f64], sums: &mut [(f64, f64)]) {
    match Vectors::detect() {
        #[cfg(target_arch = "x86_64")]
        #[allow(unsafe_code)]
        // SAFETY: the CPU has AVX-512F, the only target feature the function enables.
        Vectors::Avx512 => unsafe { avx512::kernel_sums(points, queries, sums) },
        #[cfg(target_arch = "x86_64")]
        #[allow(unsafe_code)]
        // SAFETY: the CPU has AVX2 and FMA, the function's target features.
        Vectors::Avx2 => unsafe { avx2::kernel_sums(points, queries, sums) },
        Vectors::Portable => sums_over_blocks(points, queries, sums, portable_block),
    }
}

/// The block loop of [`kernel_sums`], with `accumulate` adding one block's kernel
/// sums of one query into its lanes.
#[inline(always)]
fn sums_over_blocks(
    points: &ScaledPoints,
    queries: &[f64],
    sums: &mut [(f64, f64)],
    accumulate: impl Fn(&Block, &[f64], &mut Lanes),
) {
    let a = points.features;
    let mut lanes = vec![
        Lanes {
            s: Strip::ZERO,
            u: Strip::ZERO,
        };
        sums.len()
    ];
    for block in points.blocks() {
        for (q, lane) in lanes.iter_mut().enumerate() {
            accumulate(&block, &queries[q * a..(q + 1) * a], lane);
        }
    }
    for (lane, out) in lanes.iter().zip(sums.iter_mut()) {
        *out = (lane.s.0.iter().sum(), lane.u.0.iter().sum());
    }
}

/// The portable block step: the same operations as [`avx512::accumulate_block`], lane by lane.
#[inline(always)]
fn portable_block(block: &Block, query: &[f64], lanes: &mut Lanes) {
    // −‖q − z‖², accumulated as −(t·t) + acc.
    let mut acc = [0.0_f64; BLOCK];
    for (column, &q) in block.columns.iter().zip(query) {
        for (v, &c) in acc.iter_mut().zip(&column.0) {
            let t = c - q;
            *v = (-t).mul_add(t, *v);
        }
    }
    for (l, &t) in acc.iter().enumerate() {
        let k = kernel_of_neg_distance(t);
        lanes.s.0[l] = k.mul_add(block.s.0[l], lanes.s.0[l]);
        lanes.u.0[l] = k.mul_add(block.u.0[l], lanes.u.0[l]);
    }
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    //! The AVX-512F path of [`super::kernel_sums`].

    use std::arch::x86_64::{
        __m512d, _mm512_fmadd_pd, _mm512_fnmadd_pd, _mm512_set1_pd, _mm512_setzero_pd,
        _mm512_sub_pd,
    };

    use crate::query::gaussian::avx512::kernels_of_neg_distances;

    use super::{Block, Lanes, ScaledPoints, Strip, VECTORS, WIDTH, sums_over_blocks};

    /// [`super::kernel_sums`] with every block step on 512-bit vectors.
    #[target_feature(enable = "avx512f")]
    pub(super) fn kernel_sums(points: &ScaledPoints, queries: &[f64], sums: &mut [(f64, f64)]) {
        sums_over_blocks(points, queries, sums, |b, q, l| accumulate_block(b, q, l));
    }

    /// The eight vectors of a strip.
    #[inline(always)]
    fn vectors(strip: &Strip) -> [__m512d; VECTORS] {
        let (chunks, _) = strip.0.as_chunks::<WIDTH>();
        std::array::from_fn(|v| bytemuck::cast(chunks[v]))
    }

    /// Writes eight vectors back to a strip.
    #[inline(always)]
    fn store(strip: &mut Strip, vectors: &[__m512d; VECTORS]) {
        let (chunks, _) = strip.0.as_chunks_mut::<WIDTH>();
        for (chunk, &v) in chunks.iter_mut().zip(vectors) {
            *chunk = bytemuck::cast(v);
        }
    }

    /// Adds one block's kernel sums of one query into its lanes.
    #[target_feature(enable = "avx512f")]
    fn accumulate_block(block: &Block, query: &[f64], lanes: &mut Lanes) {
        let mut acc = [_mm512_setzero_pd(); VECTORS];
        for (column, &q) in block.columns.iter().zip(query) {
            let q = _mm512_set1_pd(q);
            for (a, c) in acc.iter_mut().zip(vectors(column)) {
                let t = _mm512_sub_pd(c, q);
                *a = _mm512_fnmadd_pd(t, t, *a);
            }
        }
        let kernel = kernels_of_neg_distances(acc);
        let (s, u) = (vectors(block.s), vectors(block.u));
        let (mut ls, mut lu) = (vectors(&lanes.s), vectors(&lanes.u));
        for v in 0..VECTORS {
            ls[v] = _mm512_fmadd_pd(kernel[v], s[v], ls[v]);
            lu[v] = _mm512_fmadd_pd(kernel[v], u[v], lu[v]);
        }
        store(&mut lanes.s, &ls);
        store(&mut lanes.u, &lu);
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    //! The AVX2 + FMA path of [`super::kernel_sums`]: each block in halves of eight 256-bit
    //! vectors (the sixteen registers hold one half's sums and its work).

    use std::arch::x86_64::{
        __m256d, _mm256_fmadd_pd, _mm256_fnmadd_pd, _mm256_set1_pd, _mm256_setzero_pd,
        _mm256_sub_pd,
    };

    use crate::query::gaussian::avx2::{VECTORS, WIDTH, kernels_of_neg_distances};

    use super::{Block, Lanes, ScaledPoints, Strip, sums_over_blocks};

    /// Points per half block.
    const HALF: usize = WIDTH * VECTORS;

    /// [`super::kernel_sums`] with every block step on 256-bit vectors.
    #[target_feature(enable = "avx2,fma")]
    pub(super) fn kernel_sums(points: &ScaledPoints, queries: &[f64], sums: &mut [(f64, f64)]) {
        sums_over_blocks(points, queries, sums, |b, q, l| accumulate_block(b, q, l));
    }

    /// The eight vectors of half `h` of a strip.
    #[inline(always)]
    fn vectors(strip: &Strip, h: usize) -> [__m256d; VECTORS] {
        let (chunks, _) = strip.0[h * HALF..][..HALF].as_chunks::<WIDTH>();
        std::array::from_fn(|v| bytemuck::cast(chunks[v]))
    }

    /// Writes eight vectors back to half `h` of a strip.
    #[inline(always)]
    fn store(strip: &mut Strip, h: usize, vectors: &[__m256d; VECTORS]) {
        let (chunks, _) = strip.0[h * HALF..][..HALF].as_chunks_mut::<WIDTH>();
        for (chunk, &v) in chunks.iter_mut().zip(vectors) {
            *chunk = bytemuck::cast(v);
        }
    }

    /// Adds one block's kernel sums of one query into its lanes.
    #[target_feature(enable = "avx2,fma")]
    fn accumulate_block(block: &Block, query: &[f64], lanes: &mut Lanes) {
        for h in 0..2 {
            let mut acc = [_mm256_setzero_pd(); VECTORS];
            for (column, &q) in block.columns.iter().zip(query) {
                let q = _mm256_set1_pd(q);
                for (a, c) in acc.iter_mut().zip(vectors(column, h)) {
                    let t = _mm256_sub_pd(c, q);
                    *a = _mm256_fnmadd_pd(t, t, *a);
                }
            }
            let kernel = kernels_of_neg_distances(acc);
            let (s, u) = (vectors(block.s, h), vectors(block.u, h));
            let (mut ls, mut lu) = (vectors(&lanes.s, h), vectors(&lanes.u, h));
            for v in 0..VECTORS {
                ls[v] = _mm256_fmadd_pd(kernel[v], s[v], ls[v]);
                lu[v] = _mm256_fmadd_pd(kernel[v], u[v], lu[v]);
            }
            store(&mut lanes.s, h, &ls);
            store(&mut lanes.u, h, &lu);
        }
        const _: () = assert!(2 * HALF == super::BLOCK);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points and counts of `n` points over `a` features, spread over a few kernel widths.
    /// Also returns the rows, successes and failures it holds.
    fn points(n: usize, a: usize) -> (ScaledPoints, Vec<Vec<f64>>, Vec<f64>, Vec<f64>) {
        let rows: Vec<Vec<f64>> = (0..n)
            .map(|j| {
                (0..a)
                    .map(|k| ((j * (k + 3)) % 17) as f64 * 0.4 - 3.2)
                    .collect()
            })
            .collect();
        let s: Vec<f64> = (0..n).map(|j| (j % 3) as f64).collect();
        let u: Vec<f64> = (0..n).map(|j| (j % 2) as f64).collect();
        let mut points = ScaledPoints::empty(a);
        for ((z, &s), &u) in rows.iter().zip(&s).zip(&u) {
            points.push(z, s, u);
        }
        assert_eq!(points.len(), n);
        (points, rows, s, u)
    }

    #[test]
    fn kernel_sums_agree_with_the_direct_kernel() {
        let (n, a) = (2 * BLOCK + 7, 3);
        let (points, rows, s, u) = points(n, a);
        let queries = [0.3, -0.2, 1.1, -0.5, 0.0, 0.4];
        let mut sums = [(0.0, 0.0); 2];
        kernel_sums(&points, &queries, &mut sums);
        for (q, &(ks, ku)) in queries.chunks_exact(a).zip(&sums) {
            let (mut es, mut eu) = (0.0, 0.0);
            for j in 0..n {
                let d2: f64 = (0..a).map(|k| (q[k] - rows[j][k]).powi(2)).sum();
                let k = (-d2 / 16.0).exp2();
                es += k * s[j];
                eu += k * u[j];
            }
            assert!((ks - es).abs() < 1e-12 * es && (ku - eu).abs() < 1e-12 * eu);
        }
        // One query alone gets the same bits as within a block.
        let mut alone = [(0.0, 0.0)];
        kernel_sums(&points, &queries[a..], &mut alone);
        assert_eq!(alone[0], sums[1]);
    }

    #[test]
    fn near_points_far_from_the_origin_keep_their_kernel() {
        // |z| ≈ 4·10⁴: the expanded ‖q‖² + ‖z‖² − 2 q·z would lose about 10⁻⁷ of T here.
        let base = [30_000.123, -25_000.7, 10_000.3];
        let rows: Vec<[f64; 3]> = [0.0, 0.37, 1.41, 2.9]
            .iter()
            .map(|&o| [base[0] + o, base[1] - o, base[2] + 0.3 * o])
            .collect();
        let mut points = ScaledPoints::empty(3);
        for z in &rows {
            points.push(z, 1.0, 0.0);
        }
        let query = [base[0] + 0.25, base[1] + 0.1, base[2] - 0.125];
        let mut sums = [(0.0, 0.0)];
        kernel_sums(&points, &query, &mut sums);
        // Differences of nearby values are exact, so this is the kernel to rounding.
        let exact: f64 = rows
            .iter()
            .map(|z| {
                let d2: f64 = z.iter().zip(&query).map(|(z, q)| (q - z).powi(2)).sum();
                (-d2 / 16.0).exp2()
            })
            .sum();
        let error = (sums[0].0 - exact).abs() / exact;
        assert!(error < 1e-14, "relative error {error}");
        assert_eq!(sums[0].1, 0.0);
    }

    #[test]
    fn the_portable_path_gives_the_bits_of_the_dispatched_one() {
        for (n, a) in [(5, 2), (BLOCK, 12), (3 * BLOCK + 17, 12), (200, 1)] {
            let (points, ..) = points(n, a);
            let queries: Vec<f64> = (0..7 * a)
                .map(|i| ((i * 7919) % 23) as f64 * 0.3 - 3.0)
                .collect();
            let mut dispatched = vec![(0.0, 0.0); 7];
            kernel_sums(&points, &queries, &mut dispatched);
            let mut portable = vec![(0.0, 0.0); 7];
            sums_over_blocks(&points, &queries, &mut portable, portable_block);
            assert_eq!(dispatched, portable, "n = {n}, a = {a}");
            #[cfg(target_arch = "x86_64")]
            if Vectors::detect() != Vectors::Portable {
                let mut on_avx2 = vec![(0.0, 0.0); 7];
                #[allow(unsafe_code)]
                // SAFETY: AVX-512 or AVX2 with FMA detected; every such CPU has AVX2 and FMA.
                unsafe {
                    avx2::kernel_sums(&points, &queries, &mut on_avx2)
                };
                assert_eq!(on_avx2, portable, "AVX2, n = {n}, a = {a}");
            }
        }
    }
}
