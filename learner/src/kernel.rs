//! The numeric kernels: the diagonal Gaussian kernel row by row, a vectorisable exponential,
//! and the one matrix product of the gradient.

/// Natural logarithm of 2, split in a high part exact in few bits and a low correction.
const LN2_HI: f64 = 6.931_471_803_691_238e-1;
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
/// 1.5·2^52: adding it rounds to an integer held in the low mantissa bits.
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;
/// Below this argument exp underflows to the subnormal range; the kernel calls that 0.
const EXP_MIN_ARG: f64 = -708.0;

/// `exp(x)` for `x ≤ 0`, branch-free so that loops over slices vectorise (libm's `exp` does
/// not, and the fit evaluates millions of kernel values per step). Range reduction
/// `x = k ln 2 + r`, `|r| ≤ ln2/2`, then the Taylor series of `exp(r)` to degree 13 (truncation
/// below 1e-17 relative), then the scaling by 2^k through the exponent bits. Arguments below
/// -708 give exactly 0. Relative error is a few ulps against libm. The fused multiply-adds
/// compile to single instructions with the FMA extension (`.cargo/config.toml` builds for the
/// native CPU).
#[inline(always)]
pub(crate) fn exp_nonpositive(x: f64) -> f64 {
    let xc = x.max(EXP_MIN_ARG);
    let shifted = xc * std::f64::consts::LOG2_E + ROUND_MAGIC;
    let k = shifted - ROUND_MAGIC;
    let r = (xc - k * LN2_HI) - k * LN2_LO;
    // Horner form of Σ_{m=0}^{13} r^m / m!.
    let mut p: f64 = 1.0 / 6_227_020_800.0;
    p = p.mul_add(r, 1.0 / 479_001_600.0);
    p = p.mul_add(r, 1.0 / 39_916_800.0);
    p = p.mul_add(r, 1.0 / 3_628_800.0);
    p = p.mul_add(r, 1.0 / 362_880.0);
    p = p.mul_add(r, 1.0 / 40_320.0);
    p = p.mul_add(r, 1.0 / 5_040.0);
    p = p.mul_add(r, 1.0 / 720.0);
    p = p.mul_add(r, 1.0 / 120.0);
    p = p.mul_add(r, 1.0 / 24.0);
    p = p.mul_add(r, 1.0 / 6.0);
    p = p.mul_add(r, 0.5);
    p = p.mul_add(r, 1.0);
    p = p.mul_add(r, 1.0);
    // The low bits of `shifted` hold 2^51 + k; adding the bias and shifting keeps the exponent.
    let scale = f64::from_bits(shifted.to_bits().wrapping_add(1023) << 52);
    let value = p * scale;
    if x < EXP_MIN_ARG { 0.0 } else { value }
}

/// Points per register block of [`kernel_row`]: eight 512-bit accumulators, enough
/// independent additions to hide their latency.
const CHUNK: usize = 64;

/// `out[j] = exp(−½ Σ_k (q_k − columns[k][j])²)`: the kernel between one query and every
/// stored point, over feature columns already scaled by `√w_k` (the active ones; the query
/// scaled alike), summed in feature order with one fused multiply-add per term. The scaling
/// saves a multiplication per term and changes the distance only by rounding.
/// The distances of a block of points stay in registers across all features and go straight
/// through the exponential, so memory traffic is one read per column value.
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
                *a = t.mul_add(t, *a);
            }
        }
        for (o, &a) in block.iter_mut().zip(&acc) {
            *o = exp_nonpositive(-0.5 * a);
        }
    }
    for (j, o) in out.iter_mut().enumerate().skip(full) {
        let mut a = 0.0_f64;
        for (column, &q) in columns.iter().zip(query) {
            let t = q - column.as_ref()[j];
            a = t.mul_add(t, a);
        }
        *o = exp_nonpositive(-0.5 * a);
    }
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
    fn fast_exp_matches_libm() {
        let mut worst: f64 = 0.0;
        let mut x = 0.0;
        while x > -700.0 {
            let rel = (exp_nonpositive(x) - x.exp()).abs() / x.exp();
            worst = worst.max(rel);
            x -= 0.0137;
        }
        assert!(worst < 1e-15, "worst relative error {worst}");
        assert_eq!(exp_nonpositive(0.0), 1.0);
        assert_eq!(exp_nonpositive(-800.0), 0.0);
        assert_eq!(exp_nonpositive(f64::NEG_INFINITY), 0.0);
    }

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
            let mut d = 0.0_f64;
            for k in 0..3 {
                let t = q[k] - columns[k][j];
                d = t.mul_add(t, d);
            }
            assert_eq!(o, exp_nonpositive(-0.5 * d), "point {j}");
            assert!((o - (-0.5 * d).exp()).abs() < 1e-15);
        }
    }
}
