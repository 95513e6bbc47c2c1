//! The folded y passes of one scale: all the filters of a scale whose y kernels are symmetric
//! or mirrored read the same two x passes, so one pass over the row pairs `y ± t` feeds all of
//! them at once and each loaded row serves many outputs. Part of the map path
//! ([`super::maps`]).

use super::bank::{Filter, PassKernel};
use super::filters::SKEWS;
use super::maps::NARROW;

/// Where the y passes read and write: row length of the maps and the intermediate images, and
/// the reflected row of each padded row.
pub(super) struct Frame<'a> {
    pub(super) width: usize,
    pub(super) height: usize,
    pub(super) stride: usize,
    pub(super) rows: &'a [usize],
    pub(super) vpad: usize,
}

/// Columns per register-held chunk of a folded y pass (two AVX-512 registers of `f32`).
pub(super) const FOLD: usize = NARROW;

/// Descriptor indices of the filter families of scale `k` (docs/design.md#the-151-filters).
const fn gauss(k: usize) -> usize {
    k
}
const fn top(k: usize) -> usize {
    8 + k
}
const fn bottom(k: usize) -> usize {
    16 + k
}
const fn log(k: usize) -> usize {
    40 + k
}
const fn agauss(k: usize, j: usize) -> usize {
    48 + SKEWS.len() * k + j
}
const fn alog(k: usize, j: usize) -> usize {
    96 + SKEWS.len() * k + j
}

/// The filters of one scale `σ_k` whose y kernels are symmetric or mirrored: they all read the
/// x passes `g(σ_k)` and `h(σ_k)`, so one pass over the row pairs `y ± t` serves them all.
#[derive(Debug, Clone)]
pub(super) struct ScaleGroups {
    /// The shared x pass `g(σ_k)`.
    pub(super) smooth_source: usize,
    /// The shared x pass `h(σ_k)`.
    pub(super) second_source: usize,
    /// The long y kernels (skews 1, 2, 3, 4) and the top/bottom shifts.
    pub(super) long: FoldGroup<4, true>,
    /// The short y kernels (skews 1/4, 1/3, 1/2).
    pub(super) short: FoldGroup<3, false>,
}

impl ScaleGroups {
    pub(super) fn new(filters: &[Filter], k: usize) -> Self {
        // Skews 1/4, 1/3, 1/2 are short; skew 1 is the plain Gaussian and LoG of the scale.
        // Classes go by decreasing radius, so that the classes still active at `t` come first.
        let long = (3..6)
            .rev()
            .map(|j| (agauss(k, j), alog(k, j)))
            .chain([(gauss(k), log(k))]);
        let short = (0..3).rev().map(|j| (agauss(k, j), alog(k, j)));
        Self {
            smooth_source: filters[gauss(k)].terms[0].horizontal,
            second_source: filters[log(k)].terms[0].horizontal,
            long: FoldGroup::new(
                filters,
                long,
                Some((&filters[bottom(k)].terms[0].vertical, [top(k), bottom(k)])),
            ),
            short: FoldGroup::new(filters, short, None),
        }
    }

    /// The map indices this scale's groups write.
    pub(super) fn maps(&self) -> impl Iterator<Item = usize> + '_ {
        self.long
            .outputs
            .iter()
            .chain(&self.short.outputs)
            .flatten()
            .copied()
            .chain(self.long.shifted_outputs)
    }
}

/// `NC` classes of one y scale `σ_y`, each giving a smoothed map `g(σ_y) ∗ G` and a
/// Laplacian-like map `g'(σ_y) ∗ H + h'(σ_y) ∗ G` (the primes carry the squared factors), and,
/// if `SHIFTED`, the top and bottom shifted Gaussians of the scale.
#[derive(Debug, Clone)]
pub(super) struct FoldGroup<const NC: usize, const SHIFTED: bool> {
    /// The largest y radius in the group; shorter kernels are padded with zero taps.
    radius: usize,
    /// Map index of each class's smoothed and Laplacian-like output.
    outputs: [[usize; 2]; NC],
    /// Map indices of the top and bottom shifts (unused unless `SHIFTED`).
    shifted_outputs: [usize; 2],
    /// Taps for `t = 0..=radius`, [`Self::TAPS_PER_ROW`] per `t`: per class `g`, `g'`, `h'` at
    /// `t` (`= −t`), then the even and odd halves of the bottom shift.
    taps: Vec<f32>,
    /// Runs of `t` (each ending before `.0`) over which the first `.1` classes (ordered by
    /// decreasing radius) and, if `.2`, the shift have taps: beyond them all taps are zero.
    spans: Vec<(usize, usize, bool)>,
}

impl<const NC: usize, const SHIFTED: bool> FoldGroup<NC, SHIFTED> {
    const TAPS_PER_ROW: usize = 3 * NC + 2;

    /// The group for the given `(smoothed, Laplacian-like)` filter pairs and, if `SHIFTED`,
    /// the bottom shift's y kernel with the `[top, bottom]` map indices (the top shift's kernel
    /// is the mirror image of the bottom one).
    fn new(
        filters: &[Filter],
        classes: impl Iterator<Item = (usize, usize)>,
        bottom_shift: Option<(&PassKernel, [usize; 2])>,
    ) -> Self {
        let mut outputs = [[0; 2]; NC];
        let mut kernels: Vec<[&PassKernel; 3]> = Vec::with_capacity(NC);
        for (slot, (smooth, laplacian)) in outputs.iter_mut().zip(classes) {
            *slot = [smooth, laplacian];
            let terms = &filters[laplacian].terms;
            kernels.push([
                &filters[smooth].terms[0].vertical,
                &terms[0].vertical,
                &terms[1].vertical,
            ]);
        }
        let shifted_outputs = bottom_shift.map_or([0, 0], |(_, maps)| maps);
        let shift = bottom_shift.filter(|_| SHIFTED).map(|(kernel, _)| kernel);
        let radius = kernels
            .iter()
            .flatten()
            .copied()
            .chain(shift)
            .map(PassKernel::radius)
            .max()
            .unwrap_or(0);
        // Tap `t` of a symmetric kernel (zero beyond its radius).
        let folded = |kernel: &PassKernel, t: usize| {
            let r = kernel.radius();
            if t <= r { kernel.taps64[r + t] } else { 0.0 }
        };
        let mut spans: Vec<(usize, usize, bool)> = Vec::new();
        for t in 0..=radius {
            // Up to the last class with a tap at `t` (classes before it may have zeros there).
            let active = kernels
                .iter()
                .rposition(|class| class.iter().any(|k| k.radius() >= t))
                .map_or(0, |last| last + 1);
            let shifted = shift.is_some_and(|b| b.radius() >= t);
            match spans.last_mut() {
                Some(last) if (last.1, last.2) == (active, shifted) => last.0 = t + 1,
                _ => spans.push((t + 1, active, shifted)),
            }
        }
        let mut taps = Vec::with_capacity((radius + 1) * Self::TAPS_PER_ROW);
        for t in 0..=radius {
            for class in &kernels {
                taps.extend(class.iter().map(|kernel| folded(kernel, t) as f32));
            }
            // bottom[y] = Σ_t b[t]·X[y+t] = E + O and top[y] = E − O, with E the even part of
            // `b` on X[y+t] + X[y−t] and O the odd part on X[y+t] − X[y−t].
            let (even, odd) = match shift {
                Some(b) if t <= b.radius() => {
                    let r = b.radius();
                    let (plus, minus) = (b.taps64[r + t], b.taps64[r - t]);
                    if t == 0 {
                        (plus, 0.0)
                    } else {
                        (0.5 * (plus + minus), 0.5 * (plus - minus))
                    }
                }
                _ => (0.0, 0.0),
            };
            taps.extend([even as f32, odd as f32]);
        }
        Self {
            radius,
            outputs,
            shifted_outputs,
            taps,
            spans,
        }
    }

    /// Computes the group's maps from the x passes `[G, H]` (`height × stride` each).
    /// `restore[f]` is added to every value of map `f`.
    pub(super) fn run(
        &self,
        frame: &Frame,
        sources: [&[f32]; 2],
        restore: &[f32],
        maps: &mut [f32],
    ) {
        let (w, s, r) = (frame.width, frame.stride, self.radius);
        let plane = w * frame.height;
        for y in 0..frame.height {
            let rows = &frame.rows[frame.vpad + y - r..][..2 * r + 1];
            let chunk = |source: usize, row: usize, c0: usize| -> &[f32; FOLD] {
                sources[source][rows[row] * s + c0..]
                    .first_chunk()
                    .expect("intermediate rows are a whole number of chunks")
            };
            for c0 in (0..w).step_by(FOLD) {
                let mut acc = Accumulators::<NC> {
                    smooth: [[0f32; FOLD]; NC],
                    laplacian: [[0f32; FOLD]; NC],
                    even: [0f32; FOLD],
                    odd: [0f32; FOLD],
                };
                let mut start = 0;
                for &(end, active, shifted) in &self.spans {
                    let span = Span {
                        taps: &self.taps[start * Self::TAPS_PER_ROW..end * Self::TAPS_PER_ROW],
                        first: start,
                        radius: r,
                    };
                    let chunk = |source: usize, row: usize| chunk(source, row, c0);
                    match (active, shifted) {
                        (4, true) => span.accumulate::<NC, 4, true>(chunk, &mut acc),
                        (4, false) => span.accumulate::<NC, 4, false>(chunk, &mut acc),
                        (3, true) => span.accumulate::<NC, 3, true>(chunk, &mut acc),
                        (3, false) => span.accumulate::<NC, 3, false>(chunk, &mut acc),
                        (2, true) => span.accumulate::<NC, 2, true>(chunk, &mut acc),
                        (2, false) => span.accumulate::<NC, 2, false>(chunk, &mut acc),
                        (1, true) => span.accumulate::<NC, 1, true>(chunk, &mut acc),
                        _ => span.accumulate::<NC, 1, false>(chunk, &mut acc),
                    }
                    start = end;
                }
                let Accumulators {
                    smooth,
                    laplacian,
                    even,
                    odd,
                } = acc;
                let n = FOLD.min(w - c0);
                let mut put = |map: usize, values: &[f32; FOLD]| {
                    let out = &mut maps[map * plane + y * w + c0..][..n];
                    for (o, v) in out.iter_mut().zip(values) {
                        *o = v + restore[map];
                    }
                };
                for (c, [sm, la]) in self.outputs.iter().enumerate() {
                    put(*sm, &smooth[c]);
                    put(*la, &laplacian[c]);
                }
                if SHIFTED {
                    let [tp, bt] = self.shifted_outputs;
                    put(tp, &std::array::from_fn(|i| even[i] - odd[i]));
                    put(bt, &std::array::from_fn(|i| even[i] + odd[i]));
                }
            }
        }
    }
}

/// The register-held sums of a [`FoldGroup`] for one chunk of columns.
struct Accumulators<const NC: usize> {
    smooth: [[f32; FOLD]; NC],
    laplacian: [[f32; FOLD]; NC],
    even: [f32; FOLD],
    odd: [f32; FOLD],
}

/// The taps of a run of `t`, starting at `first`, for a group of radius `radius`.
struct Span<'a> {
    taps: &'a [f32],
    first: usize,
    radius: usize,
}

impl Span<'_> {
    /// Adds this run's terms of the first `M` classes (and the shift if `SHIFTED`) to `acc`;
    /// `chunk(source, row)` is the chunk of source `G` (0) or `H` (1) at padded row `row`.
    #[inline(always)]
    fn accumulate<'a, const NC: usize, const M: usize, const SHIFTED: bool>(
        &self,
        chunk: impl Fn(usize, usize) -> &'a [f32; FOLD],
        acc: &mut Accumulators<NC>,
    ) {
        let r = self.radius;
        let per_row = 3 * NC + 2;
        for (i, taps) in self.taps.chunks_exact(per_row).enumerate() {
            let t = self.first + i;
            let (g, hh, dg) = if t == 0 {
                (*chunk(0, r), *chunk(1, r), [0f32; FOLD])
            } else {
                let (gu, gd) = (chunk(0, r - t), chunk(0, r + t));
                let (hu, hd) = (chunk(1, r - t), chunk(1, r + t));
                (
                    std::array::from_fn(|i| gu[i] + gd[i]),
                    std::array::from_fn(|i| hu[i] + hd[i]),
                    std::array::from_fn(|i| gd[i] - gu[i]),
                )
            };
            let classes = acc.smooth.iter_mut().zip(&mut acc.laplacian);
            for ((smooth, laplacian), k) in classes.zip(taps.chunks_exact(3)).take(M) {
                let (a, b, d) = (k[0], k[1], k[2]);
                for i in 0..FOLD {
                    smooth[i] = a.mul_add(g[i], smooth[i]);
                    laplacian[i] = d.mul_add(g[i], b.mul_add(hh[i], laplacian[i]));
                }
            }
            if SHIFTED {
                let (e, o) = (taps[3 * NC], taps[3 * NC + 1]);
                for i in 0..FOLD {
                    acc.even[i] = e.mul_add(g[i], acc.even[i]);
                    acc.odd[i] = o.mul_add(dg[i], acc.odd[i]);
                }
            }
        }
    }
}
