//! Exact pruning of posterior queries at large n: blocks of nearby points, skipped where the
//! kernel cannot reach them.
//!
//! After bandwidth selection only a few features are active and the Gaussian kernel,
//! `2^(−‖q − z‖²/16)` in scaled coordinates, vanishes beyond a radius. The points are ordered
//! by a k-d split (the widest active feature at a median rounded to whole blocks, recursively)
//! into blocks of [`BLOCK`] points, each with its bounding box and its total successes S_b
//! and failures U_b. For a query q, every kernel in block b is at most `2^(−g_b/16)`, with g_b
//! the squared distance from q to the box (the boxes are stored feature-major, so a query's
//! gaps to all the blocks run in vector code). A first pass sums the blocks within
//! [`CORE_GAP`] of q, giving α1 ≤ α and β1 ≤ β (prior included). Every other block's share
//! of the query's α and β, `2^(−g_b/16) (S_b/α1 + U_b/β1)`, is then at most
//! `ε · 2^(−j_b)` (ε = [`NEGLECTED_FRACTION`], 0.9·10⁻⁹) with
//! `j_b = ⌊(g_b − limit_b + relief)/16⌋`, from `limit_b = 16 log2((S_b/α0 + U_b/β0)/ε)`
//! computed once per block (plus a margin far above the rounding of the box distance) and
//! `relief = 16 log2 min(α1/α0, β1/β0)` once per query (since
//! `S_b/α1 + U_b/β1 ≤ (S_b/α0 + U_b/β0) / min(α1/α0, β1/β0)`). The second pass skips
//! blocks from the highest level down while the sum of their `2^(−j_b)` stays at most 1:
//! their neglected mass is at most ε α1 ≤ ε α in α and ε β1 ≤ ε β in β. The choice costs a
//! histogram of the j_b (one pass over the blocks) per query.
//!
//! Both passes sum through [`crate::query::centred_sums`]: dot products about each block's centre
//! (the box's middle) and a power of two without a table, about 40% fewer operations per pair
//! than the plain sums. Its kernels are within 6·10⁻¹¹ of the exact ones (the polynomial's
//! error; the distances round by about 10⁻¹³), which with the neglected mass keeps every
//! query's α and β within 10⁻⁹ of the exact sums.
//!
//! Only models of more than [`PRUNE_ABOVE`] points prune, so the studies' models keep their
//! bits; above it the sums run in the k-d order and that arithmetic, which differ from the
//! plain sums by rounding as well as by the bounded neglected mass. A query's sums depend on
//! it and the points only.

use crate::dataset::Prior;
use crate::query::centred_sums::{CentredPoints, Lanes, POLY_ERROR, UNIT_SCALE, accumulate};
use crate::query::gaussian::BLOCK;

/// Models of more than this many points prune their posterior queries.
pub const PRUNE_ABOVE: usize = 8192;

/// The summed kernels' own error, as a fraction of the mass they sum: the polynomial's
/// [`POLY_ERROR`] and the rounding of the distances and the sums (about 10⁻¹² at 10⁵ points),
/// with room to spare.
const ARITHMETIC_ERROR: f64 = 1e-10;
const _: () = assert!(POLY_ERROR < 0.7 * ARITHMETIC_ERROR);

/// The neglected kernel mass allowed per query, as a fraction of its α and β: with the
/// summed kernels' error, at most 10⁻⁹ in all.
const NEGLECTED_FRACTION: f64 = 1e-9 - ARITHMETIC_ERROR;

/// Blocks within this squared distance of a query (kernel bound 2^−16 per point) form its
/// first pass, whose sums bound its α and β from below for the second.
const CORE_GAP: f64 = 256.0;

/// Added to every block's squared-distance limit: the bound then holds with a factor
/// `2^(10⁻⁶/16) − 1 ≈ 4·10⁻⁸` to spare, far above the rounding of the kernel and the box.
const LIMIT_MARGIN: f64 = 1e-6;

/// The points in k-d order with the boxes and limits of their blocks.
#[derive(Debug, Clone)]
pub(crate) struct PrunedPoints {
    features: usize,
    points: CentredPoints,
    /// The blocks' boxes, feature-major (`lows[k · blocks + b]`): a query's gaps to all the
    /// blocks then run over contiguous values, one feature at a time, in vector code.
    lows: Vec<f64>,
    highs: Vec<f64>,
    /// Per block, the squared distance beyond which its share of a query's α and β, were
    /// they the prior's, is below ε = [`NEGLECTED_FRACTION`] (−∞ with no trials).
    limits: Vec<f64>,
    prior: Prior,
}

impl PrunedPoints {
    /// Orders the points (`rows`, row-major in scaled coordinates, `features` wide, with their
    /// successes and failures) and bounds their blocks for queries under `prior`.
    pub(crate) fn new(
        rows: &[f64],
        features: usize,
        successes: &[f64],
        failures: &[f64],
        prior: Prior,
    ) -> Self {
        let n = successes.len();
        let mut order: Vec<usize> = (0..n).collect();
        if features > 0 {
            kd_order(rows, features, &mut order);
        }
        let blocks = n.div_ceil(BLOCK);
        let (mut lows, mut highs) = (vec![0.0; features * blocks], vec![0.0; features * blocks]);
        let mut limits = Vec::with_capacity(blocks);
        let mut centres = Vec::with_capacity(features * blocks);
        for (b, members) in order.chunks(BLOCK).enumerate() {
            let row = |i: usize| &rows[i * features..(i + 1) * features];
            let mut lo = row(members[0]).to_vec();
            let mut hi = lo.clone();
            for &i in &members[1..] {
                for ((l, h), &z) in lo.iter_mut().zip(hi.iter_mut()).zip(row(i)) {
                    *l = l.min(z);
                    *h = h.max(z);
                }
            }
            for (k, (l, h)) in lo.into_iter().zip(hi).enumerate() {
                lows[k * blocks + b] = l;
                highs[k * blocks + b] = h;
                centres.push((l + h) * 0.5 * UNIT_SCALE);
            }
            let weight: f64 = members
                .iter()
                .map(|&i| successes[i] / prior.alpha + failures[i] / prior.beta)
                .sum();
            // 2^(−g/16) · weight ≤ ε · 2^(−j)  ⇔  g ≥ 16 log2(weight / ε) + 16 j.
            limits.push(if weight > 0.0 {
                16.0 * (weight / NEGLECTED_FRACTION).log2() + LIMIT_MARGIN
            } else {
                f64::NEG_INFINITY
            });
        }
        let mut ordered = Vec::with_capacity(rows.len());
        for &i in &order {
            ordered.extend(
                rows[i * features..(i + 1) * features]
                    .iter()
                    .map(|z| z * UNIT_SCALE),
            );
        }
        let counts = |of: &[f64]| -> Vec<f64> { order.iter().map(|&i| of[i]).collect() };
        let points = CentredPoints::new(
            &ordered,
            features,
            &counts(successes),
            &counts(failures),
            centres,
        );
        Self {
            features,
            points,
            lows,
            highs,
            limits,
            prior,
        }
    }

    /// Number of blocks.
    fn blocks(&self) -> usize {
        self.limits.len()
    }

    /// The squared distance from every query (rows of `queries`) to every block's box,
    /// block-major (`gaps[b · queries + q]`), so that a block's bounds meet all the queries in
    /// vector code.
    fn gaps(&self, queries: &[f64]) -> Vec<f64> {
        let (a, blocks) = (self.features, self.blocks());
        let m = queries.len() / a;
        let mut columns = vec![0.0; queries.len()];
        for (q, row) in queries.chunks_exact(a).enumerate() {
            for (k, &z) in row.iter().enumerate() {
                columns[k * m + q] = z;
            }
        }
        let mut gaps = vec![0.0; m * blocks];
        for (b, row) in gaps.chunks_exact_mut(m).enumerate() {
            for (k, column) in columns.chunks_exact(m).enumerate() {
                let (l, h) = (self.lows[k * blocks + b], self.highs[k * blocks + b]);
                for (gap, &z) in row.iter_mut().zip(column) {
                    // `a > b ? a : b`, which vector code does in one instruction; no NaN here.
                    let larger = |a: f64, b: f64| if a > b { a } else { b };
                    let g = larger(larger(l - z, z - h), 0.0);
                    *gap += g * g;
                }
            }
        }
        gaps
    }

    /// The kernel sums `(Σ K s, Σ K u)` of every query in two passes (see the module
    /// documentation), and the (query, point) pairs skipped. The per-block tables (gaps,
    /// visits) are block-major, so each step runs over a block's queries.
    fn sums(&self, queries: &[f64], sums: &mut [(f64, f64)]) -> usize {
        let scaled: Vec<f64> = queries.iter().map(|q| q * UNIT_SCALE).collect();
        let mut lanes = vec![Lanes::default(); sums.len()];
        let totals = |lanes: &[Lanes], sums: &mut [(f64, f64)]| {
            for (sum, lane) in sums.iter_mut().zip(lanes) {
                *sum = lane.totals();
            }
        };
        if self.features == 0 {
            accumulate(&self.points, &scaled, None, &mut lanes);
            totals(&lanes, sums);
            return 0;
        }
        let (blocks, m) = (self.blocks(), sums.len());
        let gaps = self.gaps(queries);
        let core: Vec<bool> = gaps.iter().map(|&g| g <= CORE_GAP).collect();
        accumulate(&self.points, &scaled, Some(&core), &mut lanes);
        totals(&lanes, sums);
        // The core's sums are a lower bound of the query's α and β, min(α/α0, β/β0) times
        // the prior's.
        let relief: Vec<f64> = sums
            .iter()
            .map(|&(ks, ku)| {
                let ratio = ((self.prior.alpha + ks) / self.prior.alpha)
                    .min((self.prior.beta + ku) / self.prior.beta);
                16.0 * ratio.log2()
            })
            .collect();
        // A block's j_b for a query, or −1 in the core (which the first pass summed); +∞
        // without trials (skipped at no cost); below 0 where it may not be skipped. Made
        // twice, for the counts and for the choice, rather than stored.
        let level = |gap: f64, limit: f64, relief: f64| {
            let j = ((gap - limit + relief) * 0.0625).floor();
            if gap > CORE_GAP { j } else { -1.0 }
        };
        let mut counts = vec![LevelCounts::default(); m];
        for (gaps, &limit) in gaps.chunks_exact(m).zip(&self.limits) {
            for ((counts, &gap), &relief) in counts.iter_mut().zip(gaps).zip(&relief) {
                counts.add(level(gap, limit, relief));
            }
        }
        let (mut last, mut partial): (Vec<f64>, Vec<usize>) =
            counts.iter().map(LevelCounts::skipped).unzip();
        let mut rest = core;
        let mut skipped = 0;
        let last_block = self.points.len() - (blocks - 1) * BLOCK;
        let rows = rest.chunks_exact_mut(m).zip(gaps.chunks_exact(m));
        for (b, ((visits, gaps), &limit)) in rows.zip(&self.limits).enumerate() {
            let size = if b + 1 == blocks { last_block } else { BLOCK };
            let per_query = visits.iter_mut().zip(gaps).zip(&relief);
            for (((visit, &gap), &relief), (last, partial)) in
                per_query.zip(last.iter_mut().zip(partial.iter_mut()))
            {
                // The blocks above the last level, then the first `partial` at it, in order.
                let level = level(gap, limit, relief).min(TOP_LEVEL);
                let taken = level == *last && *partial > 0;
                *partial -= usize::from(taken);
                let skip = taken || level > *last;
                *visit = gap > CORE_GAP && !skip;
                skipped += usize::from(skip) * size;
            }
        }
        accumulate(&self.points, &scaled, Some(&rest), &mut lanes);
        totals(&lanes, sums);
        skipped
    }

    /// The kernel sums `(Σ K s, Σ K u)` of every query, skipping the blocks out of reach
    /// (see the module documentation).
    pub(crate) fn kernel_sums(&self, queries: &[f64], sums: &mut [(f64, f64)]) {
        self.sums(queries, sums);
    }

    /// The (query, point) pairs the sums of `queries` skip.
    pub(crate) fn skipped_pairs(&self, queries: &[f64]) -> usize {
        let m = queries.len().checked_div(self.features).unwrap_or(0);
        self.sums(queries, &mut vec![(0.0, 0.0); m])
    }
}

/// Levels at or above this one share the bound `2^−TOP_LEVEL` (fewer than 2^32 blocks then
/// neglect less than ε · 2^−32 in all).
const TOP_LEVEL: f64 = 64.0;

/// A query's blocks counted by level j_b (each block's share of the query's α and β at most
/// `ε · 2^(−j_b)`), levels taken at most [`TOP_LEVEL`]; the levels below 0 (blocks that may not
/// be skipped) and +∞ (blocks without trials, skipped free) are not counted.
#[derive(Debug, Clone, Copy)]
struct LevelCounts([u32; TOP_LEVEL as usize + 1]);

impl Default for LevelCounts {
    fn default() -> Self {
        Self([0; TOP_LEVEL as usize + 1])
    }
}

impl LevelCounts {
    fn add(&mut self, level: f64) {
        if (0.0..f64::INFINITY).contains(&level) {
            self.0[level.min(TOP_LEVEL) as usize] += 1;
        }
    }

    /// Which blocks to skip: every block above the returned level and the first of the
    /// returned count at it, counting levels from [`TOP_LEVEL`] down while their shares sum
    /// to at most ε.
    fn skipped(&self) -> (f64, usize) {
        // In units of ε. Each cost is exact (a count times a power of two); the running
        // budget rounds by at most a few ulps of 1 in all, far inside the limits' margin.
        let mut budget = 1.0;
        for (j, &count) in self.0.iter().enumerate().rev() {
            let share = f64::from_bits((1023 - j as u64) << 52);
            let cost = f64::from(count) * share;
            if cost > budget {
                return (j as f64, (budget / share) as usize);
            }
            budget -= cost;
        }
        (-1.0, 0)
    }
}

/// Orders `order` (indices of `rows`, `a` features wide) so that every run of [`BLOCK`]
/// points is a cell of a k-d split: the widest feature of the cell, split at its median
/// rounded up to whole blocks (ties by index, so the order depends on the data only).
fn kd_order(rows: &[f64], a: usize, order: &mut [usize]) {
    if order.len() <= BLOCK {
        return;
    }
    let spread = |k: usize| {
        let values = order.iter().map(|&i| rows[i * a + k]);
        values.clone().fold(f64::NEG_INFINITY, f64::max) - values.fold(f64::INFINITY, f64::min)
    };
    let widest = (0..a)
        .map(|k| (k, spread(k)))
        .fold(
            (0, f64::NEG_INFINITY),
            |best, c| {
                if c.1 > best.1 { c } else { best }
            },
        )
        .0;
    let half = (order.len() / 2).div_ceil(BLOCK) * BLOCK;
    order.select_nth_unstable_by(half, |&i, &j| {
        rows[i * a + widest]
            .total_cmp(&rows[j * a + widest])
            .then(i.cmp(&j))
    });
    let (left, right) = order.split_at_mut(half);
    kd_order(rows, a, left);
    kd_order(rows, a, right);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::query::sums::{ScaledPoints, kernel_sums};
    use rand::rngs::ChaCha12Rng;
    use rand::{RngExt, SeedableRng};

    /// `n` points in a few clusters of scaled width ~4 (kernel widths) plus `far` points
    /// planted 40 to 80 units away, with random counts; and queries near the clusters.
    fn planted(n: usize, far: usize, a: usize, seed: u64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let mut rng = ChaCha12Rng::seed_from_u64(seed);
        let mut rows = Vec::new();
        for i in 0..n + far {
            let centre = if i < n {
                (i % 5) as f64 * 30.0
            } else {
                200.0 + rng.random_range(40.0..80.0)
            };
            for _ in 0..a {
                rows.push(centre + rng.random_range(-4.0..4.0));
            }
        }
        let s = (0..n + far)
            .map(|_| rng.random_range(0..3) as f64)
            .collect();
        let u = (0..n + far)
            .map(|_| rng.random_range(0..2) as f64)
            .collect();
        (rows, s, u)
    }

    #[test]
    fn pruned_sums_are_the_brute_force_ones_within_the_bound() {
        let (a, prior) = (3, Prior::new(0.5, 2.0).expect("valid prior"));
        let (rows, s, u) = planted(3000, 700, a, 11);
        let pruned = PrunedPoints::new(&rows, a, &s, &u, prior);
        let mut plain = ScaledPoints::empty(a);
        for (i, z) in rows.chunks_exact(a).enumerate() {
            plain.push(z, s[i], u[i]);
        }
        let mut rng = ChaCha12Rng::seed_from_u64(12);
        // Queries in the clusters, between them, and at the far points.
        let queries: Vec<f64> = (0..200 * a)
            .map(|i| match i / a % 3 {
                0 => (i % 5) as f64 * 30.0 + rng.random_range(-6.0..6.0),
                1 => rng.random_range(-20.0..300.0),
                _ => 260.0 + rng.random_range(-30.0..30.0),
            })
            .collect();
        let m = queries.len() / a;
        let (mut exact, mut fast) = (vec![(0.0, 0.0); m], vec![(0.0, 0.0); m]);
        kernel_sums(&plain, &queries, &mut exact);
        pruned.kernel_sums(&queries, &mut fast);
        for (q, (e, f)) in exact.iter().zip(&fast).enumerate() {
            let (alpha, beta) = (prior.alpha + e.0, prior.beta + e.1);
            assert!(
                (e.0 - f.0).abs() <= 1e-9 * alpha,
                "query {q}: α {e:?} vs {f:?}"
            );
            assert!(
                (e.1 - f.1).abs() <= 1e-9 * beta,
                "query {q}: β {e:?} vs {f:?}"
            );
            // The neglected mass is never negative beyond rounding.
            assert!(f.0 <= e.0 * (1.0 + ARITHMETIC_ERROR) + 1e-300, "query {q}");
        }
        let skipped = pruned.skipped_pairs(&queries);
        assert!(skipped > m * 3700 / 2, "only {skipped} pairs skipped");
    }

    /// The blocks to skip of a query whose blocks have the levels `level_of`.
    fn skipped_levels(level_of: &[f64]) -> (f64, usize) {
        let mut counts = LevelCounts::default();
        for &level in level_of {
            counts.add(level);
        }
        counts.skipped()
    }

    #[test]
    fn the_skipped_levels_share_at_most_the_bound() {
        assert_eq!(skipped_levels(&[-1.0, -3.0, f64::INFINITY]), (-1.0, 0));
        assert_eq!(skipped_levels(&[0.0, -1.0]), (-1.0, 0));
        assert_eq!(skipped_levels(&[0.0, 0.0, f64::INFINITY]), (0.0, 1));
        // 2^−2 for the level-2 block leaves room for one of the three at level 1.
        assert_eq!(skipped_levels(&[1.0, 1.0, 1.0, 2.0]), (1.0, 1));
        assert_eq!(skipped_levels(&[7.0, 2.0, 5.0, 2.0, -0.5]), (-1.0, 0));
        assert_eq!(skipped_levels(&[2.0; 5]), (2.0, 4));
        assert_eq!(skipped_levels(&[1e6; 3]), (-1.0, 0));
    }

    #[test]
    fn the_order_keeps_every_point_once_and_blocks_are_compact() {
        let (rows, s, u) = planted(1000, 30, 2, 3);
        let pruned = PrunedPoints::new(&rows, 2, &s, &u, Prior::default());
        assert_eq!(pruned.points.len(), 1030);
        // A box holds the coordinates of at most a couple of clusters (width 8 each).
        let blocks = pruned.blocks();
        let widths: Vec<f64> = (0..blocks)
            .map(|b| {
                let width = |k: usize| pruned.highs[k * blocks + b] - pruned.lows[k * blocks + b];
                width(0).max(width(1))
            })
            .collect();
        assert!(widths.iter().filter(|&&w| w < 40.0).count() >= widths.len() - 2);
    }
}
