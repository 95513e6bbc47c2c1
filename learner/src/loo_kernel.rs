//! The leave-one-out loss's Gaussian kernel rows (through [`crate::query::gaussian`]), lane-wise
//! sums, and the matrix products of its gradient.

use crate::query::gaussian::kernels_in_place;

/// Points per register block of [`kernel_row`]: eight 512-bit accumulators, enough
/// independent additions to hide their latency.
const CHUNK: usize = 64;

/// `out[j] = 2^(−Σ_k (q_k − columns[k][j])²/16)`: the kernel between one query and every
/// stored point, over feature columns already in the scaled coordinates of
/// [`crate::query::gaussian::coordinate_scale`] (the active ones; the query scaled alike), the squares
/// summed in feature order with one fused multiply-add per term. The distances of a block of
/// points stay in registers across all features, so memory traffic is one read per column
/// value; then [`kernels_in_place`] turns them into kernel values.
pub(crate) fn kernel_row<C: AsRef<[f64]>>(columns: &[C], query: &[f64], out: &mut [f64]) {
    let n = out.len();
    let full = n - n % CHUNK;
    for (block, start) in out[..full]
        .chunks_exact_mut(CHUNK)
        .zip((0..).step_by(CHUNK))
    {
        let mut acc = [0.0_f64; CHUNK];
        for (column, &q) in columns.iter().zip(query) {
            for (a, &c) in acc.iter_mut().zip(&column.as_ref()[start..start + CHUNK]) {
                let t = q - c;
                *a = (-t).mul_add(t, *a);
            }
        }
        block.copy_from_slice(&acc);
    }
    for (j, o) in out.iter_mut().enumerate().skip(full) {
        let mut a = 0.0_f64;
        for (column, &q) in columns.iter().zip(query) {
            let t = q - column.as_ref()[j];
            a = (-t).mul_add(t, a);
        }
        *o = a;
    }
    kernels_in_place(out);
}

/// Independent partial sums of [`weighted_sums`] and [`weight_row`]: four 512-bit
/// accumulators per sum, enough to hide the latency of the additions (a single running sum
/// is one dependent addition per point, several times slower than the kernel itself).
const SUM_LANES: usize = 32;

/// Adds the lanes in a fixed order (so the result never depends on anything but the data).
#[inline(always)]
fn lane_total(lanes: &[f64; SUM_LANES]) -> f64 {
    lanes.iter().sum()
}

/// `(Σ_j k_j s_j, Σ_j k_j u_j)`, accumulated lane-wise over blocks of [`SUM_LANES`] points,
/// then the lanes in order, then the tail.
pub(crate) fn weighted_sums(k: &[f64], s: &[f64], u: &[f64]) -> (f64, f64) {
    let n = k.len().min(s.len()).min(u.len());
    let full = n - n % SUM_LANES;
    let (mut ls, mut lu) = ([0.0_f64; SUM_LANES], [0.0_f64; SUM_LANES]);
    for ((kc, sc), uc) in k[..full]
        .chunks_exact(SUM_LANES)
        .zip(s[..full].chunks_exact(SUM_LANES))
        .zip(u[..full].chunks_exact(SUM_LANES))
    {
        for l in 0..SUM_LANES {
            ls[l] = kc[l].mul_add(sc[l], ls[l]);
            lu[l] = kc[l].mul_add(uc[l], lu[l]);
        }
    }
    let (mut ks, mut ku) = (lane_total(&ls), lane_total(&lu));
    for j in full..n {
        ks = k[j].mul_add(s[j], ks);
        ku = k[j].mul_add(u[j], ku);
    }
    (ks, ku)
}

/// Rows per call of [`rows_dot_columns`]: each loaded column value serves this many rows.
pub(crate) const DOT_ROWS: usize = 4;
/// Lanes per row of [`rows_dot_columns`]: two 512-bit accumulators, so that the rows give
/// eight independent chains of additions.
const DOT_LANES: usize = 16;
/// Points per tile of [`rows_dot_columns`]: the rows' and the columns' tiles stay in L1 cache
/// while every column is multiplied.
const DOT_TILE: usize = 256;

/// `out[r·q + k] = Σ_j rows[r·n + j] · columns[k][j]` for the [`DOT_ROWS`] rows of length n
/// in `rows` and the q = `columns.len()` columns (`out` has [`DOT_ROWS`]·q values). Each
/// product accumulates over the points in order in [`DOT_LANES`] lanes, then the lanes in
/// order, then the tail, so it depends only on its row and column.
pub(crate) fn rows_dot_columns(rows: &[f64], n: usize, columns: &[&[f64]], out: &mut [f64]) {
    let q = columns.len();
    assert!(
        rows.len() == DOT_ROWS * n
            && out.len() == DOT_ROWS * q
            && columns.iter().all(|c| c.len() >= n),
        "rows_dot_columns shapes disagree with the buffers"
    );
    let full = n - n % DOT_LANES;
    let row = |r: usize| &rows[r * n..(r + 1) * n];
    let mut lanes = vec![[[0.0_f64; DOT_LANES]; DOT_ROWS]; q];
    for tile in (0..full).step_by(DOT_TILE) {
        let end = (tile + DOT_TILE).min(full);
        let tiles: [&[[f64; DOT_LANES]]; DOT_ROWS] =
            std::array::from_fn(|r| row(r)[tile..end].as_chunks::<DOT_LANES>().0);
        for (stored, column) in lanes.iter_mut().zip(columns) {
            // A local copy stays in registers through the tile.
            let mut acc = *stored;
            for (c, x) in column[tile..end]
                .as_chunks::<DOT_LANES>()
                .0
                .iter()
                .enumerate()
            {
                for (a, m) in acc.iter_mut().zip(&tiles) {
                    let m = &m[c];
                    for l in 0..DOT_LANES {
                        a[l] = m[l].mul_add(x[l], a[l]);
                    }
                }
            }
            *stored = acc;
        }
    }
    for (k, (acc, column)) in lanes.iter().zip(columns).enumerate() {
        for (r, a) in acc.iter().enumerate() {
            let mut sum: f64 = a.iter().sum();
            for j in full..n {
                sum = row(r)[j].mul_add(column[j], sum);
            }
            out[r * q + k] = sum;
        }
    }
}

/// `m_j ← m_j · c (β s_j − α u_j)` for every point j, returning `Σ_j m_j` (new values) summed
/// like [`weighted_sums`].
pub(crate) fn weight_row(
    m: &mut [f64],
    s: &[f64],
    u: &[f64],
    c: f64,
    alpha: f64,
    beta: f64,
) -> f64 {
    let n = m.len().min(s.len()).min(u.len());
    let full = n - n % SUM_LANES;
    let mut lanes = [0.0_f64; SUM_LANES];
    for ((mc, sc), uc) in m[..full]
        .chunks_exact_mut(SUM_LANES)
        .zip(s[..full].chunks_exact(SUM_LANES))
        .zip(u[..full].chunks_exact(SUM_LANES))
    {
        for l in 0..SUM_LANES {
            mc[l] *= c * (beta * sc[l] - alpha * uc[l]);
            lanes[l] += mc[l];
        }
    }
    let mut sum = lane_total(&lanes);
    for j in full..n {
        m[j] *= c * (beta * s[j] - alpha * u[j]);
        sum += m[j];
    }
    sum
}

/// `c = a · b` for row-major `a` (m×k), `b` (k×n), `c` (m×n), through matrixmultiply's tuned
/// kernels (runtime-detected AVX2/FMA).
pub(crate) fn matmul(m: usize, k: usize, n: usize, a: &[f64], b: &[f64], c: &mut [f64]) {
    assert!(
        a.len() == m * k && b.len() == k * n && c.len() == m * n,
        "matmul shapes disagree with the buffers"
    );
    if m == 0 || n == 0 {
        return;
    }
    #[allow(unsafe_code)]
    // SAFETY: the assert above guarantees that a, b and c hold m·k, k·n and m·n values, and
    // the strides (row-major: row stride = columns, column stride = 1) stay inside them; c is
    // a unique borrow, so it cannot alias a or b.
    unsafe {
        matrixmultiply::dgemm(
            m,
            k,
            n,
            1.0,
            a.as_ptr(),
            k as isize,
            1,
            b.as_ptr(),
            n as isize,
            1,
            0.0,
            c.as_mut_ptr(),
            n as isize,
            1,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matmul_small() {
        let a = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]; // 2×3
        let b = [1.0, 0.0, 0.0, 1.0, 1.0, 1.0]; // 3×2
        let mut c = [0.0; 4];
        matmul(2, 3, 2, &a, &b, &mut c);
        assert_eq!(c, [4.0, 5.0, 10.0, 11.0]);
    }

    #[test]
    fn kernel_row_blocks_and_tail_agree_with_the_formula() {
        let n = 2 * CHUNK + 5;
        let columns: Vec<Vec<f64>> = (0..3)
            .map(|k| (0..n).map(|j| ((j * (k + 3)) % 17) as f64 * 0.1).collect())
            .collect();
        let q = [0.3, -0.2, 1.1];
        let mut out = vec![0.0; n];
        kernel_row(&columns, &q, &mut out);
        for (j, &o) in out.iter().enumerate() {
            let mut t = 0.0_f64;
            for k in 0..3 {
                let diff = q[k] - columns[k][j];
                t = (-diff).mul_add(diff, t);
            }
            assert_eq!(
                o,
                crate::query::gaussian::kernel_of_neg_distance(t),
                "point {j}"
            );
            assert!((o - (t / 16.0).exp2()).abs() < 1e-15);
        }
    }
}
