//! The filter bank for one image size: shared separable passes for whole maps, and direct
//! descriptors at a few pixels.

use super::kernels::{Kernel1d, NUM_SCALES, SKEWS, filter_specs};
use super::{FeatureError, MIN_WIDTH, NUM_FEATURES};

/// Columns per register-held chunk of a pass (four AVX-512 registers of `f32`).
const WIDE: usize = 64;
/// Columns per chunk at the end of a row (two AVX-512 registers of `f32`); intermediate rows
/// are padded to a multiple of it.
const NARROW: usize = 32;

/// A kernel prepared for the passes: `f64` taps for the pixel path, `f32` for the maps.
#[derive(Debug, Clone)]
struct PassKernel {
    taps64: Vec<f64>,
    taps32: Vec<f32>,
    symmetric: bool,
}

impl PassKernel {
    fn new(kernel: &Kernel1d) -> Self {
        let taps = &kernel.taps;
        Self {
            taps64: taps.clone(),
            taps32: taps.iter().map(|&v| v as f32).collect(),
            symmetric: taps.iter().eq(taps.iter().rev()),
        }
    }

    fn radius(&self) -> usize {
        self.taps64.len() / 2
    }
}

/// One separable term: an index into the bank's shared x kernels, and its own y kernel.
#[derive(Debug, Clone)]
struct Term {
    horizontal: usize,
    vertical: PassKernel,
}

/// One filter: its terms and its response to a constant image of value 1.
#[derive(Debug, Clone)]
struct Filter {
    terms: Vec<Term>,
    dc_gain: f64,
}

/// The 151 filters for one image size, with kernels and border index maps precomputed.
#[derive(Debug, Clone)]
pub struct FilterBank {
    width: usize,
    height: usize,
    horizontals: Vec<PassKernel>,
    filters: Vec<Filter>,
    /// The largest x radius: padded rows carry this many reflected columns on each side.
    hpad: usize,
    /// The largest y radius.
    vpad: usize,
    /// Row length of the intermediate images: `width` rounded up to [`FOLD`].
    stride: usize,
    /// Source column of padded column `i`, i.e. the reflection of column `i − hpad`.
    col_map: Vec<usize>,
    /// Source row of padded row `i`, i.e. the reflection of row `i − vpad`.
    row_map: Vec<usize>,
    /// Per scale, the filters computed by folded vertical passes over its two shared x passes.
    scale_groups: Vec<ScaleGroups>,
    /// The order of the map path: which x passes to hold at once and what to compute from them.
    stages: Vec<Stage>,
    /// The pixel path's x passes, two at a time where two kernels can share their loads.
    column_jobs: Vec<ColumnJob>,
}

/// The most x passes a stage holds at once.
const STAGE_SLOTS: usize = 4;

/// A few x passes of the map path and the y passes that read only them.
#[derive(Debug, Clone)]
struct Stage {
    /// The x passes (indices into the bank's horizontals).
    horizontals: Vec<usize>,
    /// The scale whose [`ScaleGroups`] read them, if any.
    scale: Option<usize>,
    /// Filters computed one y pass per term from them.
    per_term: Vec<usize>,
    /// The x passes, paired where two kernels can share their loads (taps in `f32`).
    x_jobs: Vec<RowJob>,
}

/// A [`ColumnJob`] for the map path's rows, with `f32` taps.
#[derive(Debug, Clone)]
enum RowJob {
    /// One kernel on its own.
    Single(usize),
    /// Two kernels in one pass: the horizontals, their folded taps, and whether mirrored.
    Pair([usize; 2], [Vec<f32>; 2], bool),
}

fn column_jobs_f32(horizontals: &[PassKernel], indices: &[usize]) -> Vec<RowJob> {
    column_jobs(horizontals, indices)
        .into_iter()
        .map(|job| match job {
            ColumnJob::Single(k) => RowJob::Single(k),
            ColumnJob::Pair(pair) => RowJob::Pair(
                pair.kernels,
                pair.folded
                    .map(|taps| taps.iter().map(|&v| v as f32).collect()),
                pair.mirrored,
            ),
        })
        .collect()
}

/// One stage per scale for its folded groups, then the other filters in order, a new stage
/// whenever a filter would need more than [`STAGE_SLOTS`] x passes held at once.
fn stages(
    filters: &[Filter],
    horizontals: &[PassKernel],
    scale_groups: &[ScaleGroups],
) -> Vec<Stage> {
    let mut stages: Vec<Stage> = scale_groups
        .iter()
        .enumerate()
        .map(|(i, groups)| Stage {
            horizontals: vec![groups.smooth_source, groups.second_source],
            scale: Some(i),
            per_term: Vec::new(),
            x_jobs: Vec::new(),
        })
        .collect();
    let grouped: Vec<usize> = scale_groups.iter().flat_map(ScaleGroups::maps).collect();
    let mut current = Stage {
        horizontals: Vec::new(),
        scale: None,
        per_term: Vec::new(),
        x_jobs: Vec::new(),
    };
    // By x radius, so that a kernel and its mirror image share a stage (and a pass).
    let mut rest: Vec<usize> = (0..filters.len())
        .filter(|f| !grouped.contains(f))
        .collect();
    let widest = |f: &usize| {
        let terms = filters[*f].terms.iter();
        terms.map(|t| horizontals[t.horizontal].radius()).max()
    };
    rest.sort_by_key(widest);
    for f in rest {
        let filter = &filters[f];
        let mut needed = current.horizontals.clone();
        for term in &filter.terms {
            if !needed.contains(&term.horizontal) {
                needed.push(term.horizontal);
            }
        }
        if needed.len() > STAGE_SLOTS && !current.per_term.is_empty() {
            stages.push(std::mem::replace(
                &mut current,
                Stage {
                    horizontals: Vec::new(),
                    scale: None,
                    per_term: Vec::new(),
                    x_jobs: Vec::new(),
                },
            ));
            needed = filter.terms.iter().map(|t| t.horizontal).collect();
            needed.dedup();
        }
        current.horizontals = needed;
        current.per_term.push(f);
    }
    if !current.per_term.is_empty() {
        stages.push(current);
    }
    stages
}

/// One or two x passes of the pixel path that run down a column together.
#[derive(Debug, Clone)]
enum ColumnJob {
    /// A kernel that pairs with no other.
    Single(usize),
    /// Two kernels of one radius that read the same columns.
    Pair(ColumnPair),
}

/// Two x kernels of equal radius `R` run as one pass over the column pairs `u ± t`: either two
/// symmetric kernels, both applied to `X[u+t] + X[u−t]`, or a kernel and its mirror image,
/// computed as the even part on `X[u+t] + X[u−t]` plus or minus the odd part on
/// `X[u+t] − X[u−t]`.
#[derive(Debug, Clone)]
struct ColumnPair {
    /// The two horizontals, in output order.
    kernels: [usize; 2],
    /// Taps for `t = 0..=R`: of the two symmetric kernels, or the even and odd halves of the
    /// first kernel (whose mirror image is the second).
    folded: [Vec<f64>; 2],
    mirrored: bool,
}

impl ColumnPair {
    /// The pair of `a` and `b` if they share a pass, `None` otherwise.
    fn new(kernels: [usize; 2], a: &PassKernel, b: &PassKernel) -> Option<Self> {
        if a.taps64.len() != b.taps64.len() {
            return None;
        }
        let r = a.radius();
        let half = |k: &PassKernel| -> Vec<f64> { k.taps64[r..].to_vec() };
        if a.symmetric && b.symmetric {
            return Some(Self {
                kernels,
                folded: [half(a), half(b)],
                mirrored: false,
            });
        }
        // Mirror images up to the rounding of their normalisation.
        let scale = a.taps64.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mirrored = a
            .taps64
            .iter()
            .zip(b.taps64.iter().rev())
            .all(|(x, y)| (x - y).abs() <= 1e-15 * scale);
        if a.symmetric || !mirrored {
            return None;
        }
        let (even, odd) = (0..=r)
            .map(|t| {
                let (plus, minus) = (a.taps64[r + t], a.taps64[r - t]);
                if t == 0 {
                    (plus, 0.0)
                } else {
                    (0.5 * (plus + minus), 0.5 * (plus - minus))
                }
            })
            .unzip();
        Some(Self {
            kernels,
            folded: [even, odd],
            mirrored: true,
        })
    }

    fn radius(&self) -> usize {
        self.folded[0].len() - 1
    }
}

/// Pairs the horizontals that can share a pixel-path pass (each at most once, first come).
fn column_jobs(horizontals: &[PassKernel], indices: &[usize]) -> Vec<ColumnJob> {
    let mut taken = vec![false; indices.len()];
    let mut jobs = Vec::new();
    for (n, &i) in indices.iter().enumerate() {
        if taken[n] {
            continue;
        }
        taken[n] = true;
        let partner = (n + 1..indices.len()).find_map(|m| {
            let j = indices[m];
            let pair = ColumnPair::new([i, j], &horizontals[i], &horizontals[j]);
            pair.filter(|_| !taken[m]).map(|pair| (m, pair))
        });
        jobs.push(match partner {
            Some((m, pair)) => {
                taken[m] = true;
                ColumnJob::Pair(pair)
            }
            None => ColumnJob::Single(i),
        });
    }
    jobs
}

/// The filters of one scale `σ_k` whose y kernels are symmetric or mirrored: they all read the
/// x passes `g(σ_k)` and `h(σ_k)`, so one pass over the row pairs `y ± t` serves them all.
#[derive(Debug, Clone)]
struct ScaleGroups {
    /// The shared x pass `g(σ_k)`.
    smooth_source: usize,
    /// The shared x pass `h(σ_k)`.
    second_source: usize,
    /// The long y kernels (skews 1, 2, 3, 4) and the top/bottom shifts.
    long: FoldGroup<4, true>,
    /// The short y kernels (skews 1/4, 1/3, 1/2).
    short: FoldGroup<3, false>,
}

/// `NC` classes of one y scale `σ_y`, each giving a smoothed map `g(σ_y) ∗ G` and a
/// Laplacian-like map `g'(σ_y) ∗ H + h'(σ_y) ∗ G` (the primes carry the squared factors), and,
/// if `SHIFTED`, the top and bottom shifted Gaussians of the scale.
#[derive(Debug, Clone)]
struct FoldGroup<const NC: usize, const SHIFTED: bool> {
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

/// The index that `p` reflects to in `0..n` under BORDER_REFLECT_101 applied repeatedly
/// (period `2(n − 1)`).
fn reflect101(p: isize, n: usize) -> usize {
    if n == 1 {
        return 0;
    }
    let period = 2 * (n as isize - 1);
    let q = p.rem_euclid(period);
    (if q < n as isize { q } else { period - q }) as usize
}

impl FilterBank {
    /// The bank for `width × height` images; the scales follow `width` (DESIGN.md).
    pub fn new(width: usize, height: usize) -> Result<Self, FeatureError> {
        if width < MIN_WIDTH {
            return Err(FeatureError::TooNarrow { width });
        }
        if height == 0 {
            return Err(FeatureError::NoRows);
        }
        let mut horizontals: Vec<Kernel1d> = Vec::new();
        let mut filters = Vec::with_capacity(NUM_FEATURES);
        for spec in filter_specs(width) {
            let mut dc_gain = 0.0;
            let terms = spec
                .terms
                .iter()
                .map(|term| {
                    dc_gain += term.kx.sum() * term.ky.sum();
                    let horizontal = match horizontals.iter().position(|k| *k == term.kx) {
                        Some(i) => i,
                        None => {
                            horizontals.push(term.kx.clone());
                            horizontals.len() - 1
                        }
                    };
                    Term {
                        horizontal,
                        vertical: PassKernel::new(&term.ky),
                    }
                })
                .collect();
            // Derivative filters sum to zero by construction; drop the rounding residue.
            if dc_gain.abs() < 1e-12 {
                dc_gain = 0.0;
            }
            filters.push(Filter { terms, dc_gain });
        }
        let horizontals: Vec<PassKernel> = horizontals.iter().map(PassKernel::new).collect();
        let hpad = horizontals
            .iter()
            .map(PassKernel::radius)
            .max()
            .unwrap_or(0);
        let vpad = filters
            .iter()
            .flat_map(|f| f.terms.iter().map(|t| t.vertical.radius()))
            .max()
            .unwrap_or(0);
        let stride = width.div_ceil(FOLD) * FOLD;
        let col_map = (0..stride + 2 * hpad)
            .map(|i| reflect101(i as isize - hpad as isize, width))
            .collect();
        let row_map = (0..height + 2 * vpad)
            .map(|i| reflect101(i as isize - vpad as isize, height))
            .collect();
        let scale_groups: Vec<ScaleGroups> = (0..NUM_SCALES)
            .map(|k| ScaleGroups::new(&filters, k))
            .collect();
        let mut stages = stages(&filters, &horizontals, &scale_groups);
        let all: Vec<usize> = (0..horizontals.len()).collect();
        let column_jobs = column_jobs(&horizontals, &all);
        for stage in &mut stages {
            stage.x_jobs = column_jobs_f32(&horizontals, &stage.horizontals);
        }
        Ok(Self {
            width,
            height,
            horizontals,
            filters,
            hpad,
            vpad,
            stride,
            col_map,
            row_map,
            scale_groups,
            stages,
            column_jobs,
        })
    }

    /// The image width this bank was built for.
    pub fn width(&self) -> usize {
        self.width
    }

    /// The image height this bank was built for.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The explicit 2-D kernel of filter `index` as `(width, height, taps)`, taps row-major
    /// (`height` rows of `width`), centred; a sum-of-two-separable filter gives the sum.
    pub fn kernel_2d(&self, index: usize) -> Result<(usize, usize, Vec<f64>), FeatureError> {
        let filter = self
            .filters
            .get(index)
            .ok_or(FeatureError::UnknownFeature { index })?;
        let rx = filter
            .terms
            .iter()
            .map(|t| self.horizontals[t.horizontal].radius())
            .max()
            .unwrap_or(0);
        let ry = filter
            .terms
            .iter()
            .map(|t| t.vertical.radius())
            .max()
            .unwrap_or(0);
        let (kw, kh) = (2 * rx + 1, 2 * ry + 1);
        let mut taps = vec![0.0; kw * kh];
        for term in &filter.terms {
            let kx = &self.horizontals[term.horizontal].taps64;
            let ky = &term.vertical.taps64;
            let (ox, oy) = (rx - kx.len() / 2, ry - ky.len() / 2);
            for (i, &y) in ky.iter().enumerate() {
                for (j, &x) in kx.iter().enumerate() {
                    taps[(oy + i) * kw + ox + j] += y * x;
                }
            }
        }
        Ok((kw, kh, taps))
    }

    fn check_saturation(&self, sat: &[f32]) -> Result<(), FeatureError> {
        let expected = self.width * self.height;
        if sat.len() == expected {
            Ok(())
        } else {
            Err(FeatureError::WrongLength {
                what: "saturation image",
                width: self.width,
                height: self.height,
                expected,
                actual: sat.len(),
            })
        }
    }

    /// All 151 response maps of the saturation image `sat` (`height × width`, row-major), as
    /// `151 × height × width` values in C order.
    pub fn response_maps(&self, sat: &[f32]) -> Result<Vec<f32>, FeatureError> {
        self.check_saturation(sat)?;
        let (w, h, s) = (self.width, self.height, self.stride);
        // Filtering `sat − mean` keeps the sum-zero filters' rounding error relative to their
        // own (small) responses; the smoothing filters get `dc_gain · mean` back at the end.
        let offset = (sat.iter().map(|&v| f64::from(v)).sum::<f64>() / sat.len() as f64) as f32;

        let restore: Vec<f32> = self
            .filters
            .iter()
            .map(|filter| (filter.dc_gain * f64::from(offset)) as f32)
            .collect();
        // The image minus its mean, each row padded with its reflection for the x passes.
        let padded_len = s + 2 * self.hpad;
        let mut padded = vec![0f32; h * padded_len];
        for (out, row) in padded.chunks_exact_mut(padded_len).zip(sat.chunks_exact(w)) {
            for (p, &c) in out.iter_mut().zip(&self.col_map) {
                *p = row[c] - offset;
            }
        }
        let frame = Frame {
            width: w,
            height: h,
            stride: s,
            rows: &self.row_map,
            vpad: self.vpad,
        };
        let mut maps = vec![0f32; NUM_FEATURES * h * w];
        // One stage's x passes at a time, so that they stay in cache for their y passes.
        let slots = self.stages.iter().map(|st| st.horizontals.len()).max();
        let mut intermediate = vec![0f32; slots.unwrap_or(0) * h * s];
        for stage in &self.stages {
            let slot = |k: usize| stage.horizontals.iter().position(|&x| x == k).unwrap_or(0);
            let mut images: Vec<&mut [f32]> = intermediate.chunks_exact_mut(h * s).collect();
            for job in &stage.x_jobs {
                match job {
                    RowJob::Single(k) => {
                        let kernel = &self.horizontals[*k];
                        let base = self.hpad - kernel.radius();
                        let rows = padded.chunks_exact(padded_len);
                        for (row, out) in rows.zip(images[slot(*k)].chunks_exact_mut(s)) {
                            correlate_line(kernel, out, false, |t, c0| &row[base + t + c0..]);
                        }
                    }
                    RowJob::Pair(kernels, taps, mirrored) => {
                        let [a, b] = images
                            .get_disjoint_mut(kernels.map(slot))
                            .expect("a pair holds two distinct kernels");
                        let base = self.hpad - (taps[0].len() - 1);
                        let rows = padded.chunks_exact(padded_len);
                        for ((row, a), b) in
                            rows.zip(a.chunks_exact_mut(s)).zip(b.chunks_exact_mut(s))
                        {
                            correlate_pair(taps, *mirrored, &row[base..], [a, b]);
                        }
                    }
                }
            }
            let image = |k: usize| &intermediate[slot(k) * h * s..][..h * s];
            if let Some(groups) = stage.scale.map(|i| &self.scale_groups[i]) {
                let sources = [image(groups.smooth_source), image(groups.second_source)];
                groups.long.run(&frame, sources, &restore, &mut maps);
                groups.short.run(&frame, sources, &restore, &mut maps);
            }
            for &f in &stage.per_term {
                let map = &mut maps[f * h * w..][..h * w];
                for (i, term) in self.filters[f].terms.iter().enumerate() {
                    let src = image(term.horizontal);
                    let r = term.vertical.radius();
                    for (y, out) in map.chunks_exact_mut(w).enumerate() {
                        let rows = &self.row_map[self.vpad + y - r..][..2 * r + 1];
                        correlate_line(&term.vertical, out, i > 0, |t, c0| {
                            &src[rows[t] * s + c0..]
                        });
                    }
                }
                if restore[f] != 0.0 {
                    map.iter_mut().for_each(|v| *v += restore[f]);
                }
            }
        }
        Ok(maps)
    }

    /// The responses of the filters `features` (indices into the 151, in the order given) at
    /// `pixels` (`[u, v]` = `[column, row]`), as `pixels.len() × features.len()` values
    /// row-major, computed in `f64` from only the image rows and columns those filters reach.
    pub fn descriptors(
        &self,
        sat: &[f32],
        pixels: &[[u32; 2]],
        features: &[usize],
    ) -> Result<Vec<f64>, FeatureError> {
        self.check_saturation(sat)?;
        let (w, h) = (self.width, self.height);
        if let Some(&[u, v]) = pixels
            .iter()
            .find(|[u, v]| *u as usize >= w || *v as usize >= h)
        {
            return Err(FeatureError::PixelOutside {
                u,
                v,
                width: w,
                height: h,
            });
        }
        if let Some(&index) = features.iter().find(|&&f| f >= NUM_FEATURES) {
            return Err(FeatureError::UnknownFeature { index });
        }
        if pixels.is_empty() || features.is_empty() {
            return Ok(Vec::new());
        }
        // How far up and down each shared x pass must reach for the asked filters.
        let mut reach: Vec<Option<usize>> = vec![None; self.horizontals.len()];
        for &f in features {
            for term in &self.filters[f].terms {
                let r = term.vertical.radius();
                let slot = &mut reach[term.horizontal];
                *slot = Some(slot.map_or(r, |old| old.max(r)));
            }
        }
        // A pair runs as one pass over the longer reach if either kernel is needed, so that a
        // value never depends on which other features were asked for.
        let mut jobs: Vec<&ColumnJob> = Vec::with_capacity(self.column_jobs.len());
        for job in &self.column_jobs {
            let kernels = match job {
                ColumnJob::Single(k) => std::slice::from_ref(k),
                ColumnJob::Pair(pair) => &pair.kernels[..],
            };
            if let Some(longest) = kernels.iter().filter_map(|&k| reach[k]).max() {
                for &k in kernels {
                    reach[k] = Some(longest);
                }
                jobs.push(job);
            }
        }
        // The image padded on all sides with its reflection and stored column by column, so
        // that an x pass at one column and a run of rows reads contiguous memory.
        let column_len = h + 2 * self.vpad;
        let padded_columns = w + 2 * self.hpad;
        let mut transposed = vec![0f64; padded_columns * column_len + PIXEL_CHUNK];
        for (column, &x) in transposed
            .chunks_exact_mut(column_len)
            .zip(&self.col_map[..padded_columns])
        {
            for (value, &y) in column.iter_mut().zip(&self.row_map) {
                *value = f64::from(sat[y * w + x]);
            }
        }
        let mut columns: Vec<Vec<f64>> = reach
            .iter()
            .map(|r| vec![0.0; r.map_or(0, |r| (2 * r + 1).next_multiple_of(PIXEL_NARROW))])
            .collect();
        let mut out = Vec::with_capacity(pixels.len() * features.len());
        for &[u, v] in pixels {
            let (u, v) = (u as usize, v as usize);
            let start = |kernel_radius: usize, reach: usize| {
                (self.hpad + u - kernel_radius) * column_len + self.vpad + v - reach
            };
            for job in &jobs {
                match job {
                    ColumnJob::Single(k) => {
                        let (kernel, r) = (&self.horizontals[*k], reach[*k].unwrap_or(0));
                        let image = &transposed[start(kernel.radius(), r)..];
                        x_pass_down_column(kernel, image, column_len, &mut columns[*k]);
                    }
                    ColumnJob::Pair(pair) => {
                        let r = reach[pair.kernels[0]].unwrap_or(0);
                        let image = &transposed[start(pair.radius(), r)..];
                        let outs = columns
                            .get_disjoint_mut(pair.kernels)
                            .expect("a pair holds two distinct kernels");
                        pair_pass_down_column(pair, image, column_len, outs);
                    }
                }
            }
            for &f in features {
                let value = self.filters[f]
                    .terms
                    .iter()
                    .map(|term| {
                        let r = reach[term.horizontal].unwrap_or(0);
                        let ry = term.vertical.radius();
                        let column = &columns[term.horizontal][r - ry..][..2 * ry + 1];
                        dot(&term.vertical.taps64, column)
                    })
                    .sum();
                out.push(value);
            }
        }
        Ok(out)
    }
}

/// Where the y passes read and write: row length of the maps and the intermediate images, and
/// the reflected row of each padded row.
struct Frame<'a> {
    width: usize,
    height: usize,
    stride: usize,
    rows: &'a [usize],
    vpad: usize,
}

/// Columns per register-held chunk of a folded y pass (two AVX-512 registers of `f32`).
const FOLD: usize = NARROW;

/// Descriptor indices of the filter families of scale `k` (DESIGN.md order).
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

impl ScaleGroups {
    fn new(filters: &[Filter], k: usize) -> Self {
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
    fn maps(&self) -> impl Iterator<Item = usize> + '_ {
        self.long
            .outputs
            .iter()
            .chain(&self.short.outputs)
            .flatten()
            .copied()
            .chain(self.long.shifted_outputs)
    }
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
    fn run(&self, frame: &Frame, sources: [&[f32]; 2], restore: &[f32], maps: &mut [f32]) {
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

/// Rows per register-held chunk of the pixel path's x passes (four AVX-512 registers of `f64`).
const PIXEL_CHUNK: usize = 32;
/// Rows per chunk at the end of a run (one AVX-512 register of `f64`); the column buffers are a
/// whole number of them.
const PIXEL_NARROW: usize = 8;

/// The x pass of `kernel` at one column for a run of rows: `out[i] = Σ_j taps[j] ·
/// image[j · column_len + i]`, where `image` is column-major and starts at the kernel's leftmost
/// column and the run's first row. `out` is a whole number of [`PIXEL_NARROW`]s; values past the
/// run are computed from whatever follows and are not used.
fn x_pass_down_column(kernel: &PassKernel, image: &[f64], column_len: usize, out: &mut [f64]) {
    let wide = out.len() / PIXEL_CHUNK * PIXEL_CHUNK;
    let (head, tail) = out.split_at_mut(wide);
    for (c, chunk) in head.as_chunks_mut::<PIXEL_CHUNK>().0.iter_mut().enumerate() {
        *chunk = x_pass_chunk(kernel, &image[c * PIXEL_CHUNK..], column_len);
    }
    for (c, chunk) in tail
        .as_chunks_mut::<PIXEL_NARROW>()
        .0
        .iter_mut()
        .enumerate()
    {
        *chunk = x_pass_chunk(kernel, &image[wide + c * PIXEL_NARROW..], column_len);
    }
}

/// [`x_pass_down_column`] for the two kernels of `pair` at once; `outs` are of equal length.
fn pair_pass_down_column(
    pair: &ColumnPair,
    image: &[f64],
    column_len: usize,
    outs: [&mut Vec<f64>; 2],
) {
    let [first, second] = outs;
    let wide = first.len() / PIXEL_CHUNK * PIXEL_CHUNK;
    let (first_head, first_tail) = first.split_at_mut(wide);
    let (second_head, second_tail) = second.split_at_mut(wide);
    let heads = first_head.as_chunks_mut::<PIXEL_CHUNK>().0.iter_mut();
    for (c, (a, b)) in heads.zip(second_head.as_chunks_mut().0).enumerate() {
        [*a, *b] = pair_chunk(pair, &image[c * PIXEL_CHUNK..], column_len);
    }
    let tails = first_tail.as_chunks_mut::<PIXEL_NARROW>().0.iter_mut();
    for (c, (a, b)) in tails.zip(second_tail.as_chunks_mut().0).enumerate() {
        [*a, *b] = pair_chunk(pair, &image[wide + c * PIXEL_NARROW..], column_len);
    }
}

/// `N` rows of [`pair_pass_down_column`], accumulated in registers.
#[inline(always)]
fn pair_chunk<const N: usize>(
    pair: &ColumnPair,
    image: &[f64],
    column_len: usize,
) -> [[f64; N]; 2] {
    if pair.mirrored {
        pair_chunk_of::<N, true>(pair, image, column_len)
    } else {
        pair_chunk_of::<N, false>(pair, image, column_len)
    }
}

/// [`pair_chunk`] for a pair of symmetric kernels or (`MIRRORED`) a kernel and its mirror.
#[inline(always)]
fn pair_chunk_of<const N: usize, const MIRRORED: bool>(
    pair: &ColumnPair,
    image: &[f64],
    column_len: usize,
) -> [[f64; N]; 2] {
    let r = pair.radius();
    let segment = |j: usize| -> &[f64; N] {
        image[j * column_len..]
            .first_chunk()
            .expect("the transposed image carries a chunk of slack")
    };
    let [first, second] = &pair.folded;
    let centre = segment(r);
    let mut a: [f64; N] = std::array::from_fn(|i| first[0] * centre[i]);
    let mut b: [f64; N] = std::array::from_fn(|i| second[0] * centre[i]);
    for (t, (&k1, &k2)) in first.iter().zip(second).enumerate().skip(1) {
        let (lo, hi) = (segment(r - t), segment(r + t));
        for i in 0..N {
            let sum = hi[i] + lo[i];
            let other = if MIRRORED { hi[i] - lo[i] } else { sum };
            a[i] = k1.mul_add(sum, a[i]);
            b[i] = k2.mul_add(other, b[i]);
        }
    }
    if MIRRORED {
        [
            std::array::from_fn(|i| a[i] + b[i]),
            std::array::from_fn(|i| a[i] - b[i]),
        ]
    } else {
        [a, b]
    }
}

/// `N` rows of [`x_pass_down_column`], accumulated in registers.
#[inline(always)]
fn x_pass_chunk<const N: usize>(kernel: &PassKernel, image: &[f64], column_len: usize) -> [f64; N] {
    let taps = &kernel.taps64;
    let last = taps.len() - 1;
    let segment = |j: usize| -> &[f64; N] {
        image[j * column_len..]
            .first_chunk()
            .expect("the transposed image carries a chunk of slack")
    };
    let mut acc = [0f64; N];
    if kernel.symmetric {
        let r = last / 2;
        let centre = segment(r);
        for i in 0..N {
            acc[i] = taps[r] * centre[i];
        }
        for (j, &k) in taps[..r].iter().enumerate() {
            let (a, b) = (segment(j), segment(last - j));
            for i in 0..N {
                acc[i] = k.mul_add(a[i] + b[i], acc[i]);
            }
        }
    } else {
        for (j, &k) in taps.iter().enumerate() {
            let a = segment(j);
            for i in 0..N {
                acc[i] = k.mul_add(a[i], acc[i]);
            }
        }
    }
    acc
}

/// `Σ a[i]·b[i]` over equal-length slices, with eight independent partial sums so that it
/// vectorises.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    const LANES: usize = 8;
    let mut acc = [0f64; LANES];
    let (a8, a_rest) = a.as_chunks::<LANES>();
    let (b8, b_rest) = b.as_chunks::<LANES>();
    for (x, y) in a8.iter().zip(b8) {
        for i in 0..LANES {
            acc[i] = x[i].mul_add(y[i], acc[i]);
        }
    }
    let tail: f64 = a_rest.iter().zip(b_rest).map(|(x, y)| x * y).sum();
    acc.iter().sum::<f64>() + tail
}

/// Correlates one output line with `kernel`: `out[c] (+)= Σ_t taps[t] · line(t, c0)[c − c0]`,
/// where `line(t, c0)` is the input for tap `t` starting at column `c0` (a padded row for the x
/// pass, a source row for the y pass) and holds at least a whole chunk. `accumulate` adds to
/// `out` instead of overwriting it.
fn correlate_line<'a>(
    kernel: &PassKernel,
    out: &mut [f32],
    accumulate: bool,
    line: impl Fn(usize, usize) -> &'a [f32],
) {
    let mut c0 = 0;
    while c0 + WIDE <= out.len() {
        let acc = correlate_chunk::<WIDE>(kernel, |t| line(t, c0));
        store(&mut out[c0..c0 + WIDE], &acc, accumulate);
        c0 += WIDE;
    }
    while c0 < out.len() {
        let acc = correlate_chunk::<NARROW>(kernel, |t| line(t, c0));
        let end = out.len().min(c0 + NARROW);
        store(&mut out[c0..end], &acc, accumulate);
        c0 += NARROW;
    }
}

/// Two x passes of one output row at once (a [`RowJob::Pair`]): `row` starts at the kernels'
/// leftmost tap for column 0 and holds a whole chunk past the row's end.
fn correlate_pair(taps: &[Vec<f32>; 2], mirrored: bool, row: &[f32], outs: [&mut [f32]; 2]) {
    let [first, second] = outs;
    let mut c0 = 0;
    while c0 < first.len() {
        let n = if c0 + WIDE <= first.len() {
            WIDE
        } else {
            NARROW
        };
        let line = &row[c0..];
        let (a, b) = (&mut first[c0..c0 + n], &mut second[c0..c0 + n]);
        match (n == WIDE, mirrored) {
            (true, true) => pair_row_chunk::<WIDE, true>(taps, line, a, b),
            (true, false) => pair_row_chunk::<WIDE, false>(taps, line, a, b),
            (false, true) => pair_row_chunk::<NARROW, true>(taps, line, a, b),
            (false, false) => pair_row_chunk::<NARROW, false>(taps, line, a, b),
        }
        c0 += n;
    }
}

/// `N` columns of [`correlate_pair`], accumulated in registers: the sums `X[c+t] + X[c−t]` feed
/// both kernels, or (`MIRRORED`) the even half while the differences feed the odd half.
#[inline(always)]
fn pair_row_chunk<const N: usize, const MIRRORED: bool>(
    taps: &[Vec<f32>; 2],
    line: &[f32],
    first: &mut [f32],
    second: &mut [f32],
) {
    let [k1, k2] = taps;
    let r = k1.len() - 1;
    let chunk = |j: usize| -> &[f32; N] {
        line[j..]
            .first_chunk()
            .expect("every line holds a whole chunk (stride and padding)")
    };
    let centre = chunk(r);
    let mut a: [f32; N] = std::array::from_fn(|i| k1[0] * centre[i]);
    let mut b: [f32; N] = std::array::from_fn(|i| k2[0] * centre[i]);
    for (t, (&x, &y)) in k1.iter().zip(k2).enumerate().skip(1) {
        let (lo, hi) = (chunk(r - t), chunk(r + t));
        for i in 0..N {
            let sum = hi[i] + lo[i];
            let other = if MIRRORED { hi[i] - lo[i] } else { sum };
            a[i] = x.mul_add(sum, a[i]);
            b[i] = y.mul_add(other, b[i]);
        }
    }
    for ((f, s), (x, y)) in first.iter_mut().zip(second).zip(a.iter().zip(&b)) {
        (*f, *s) = if MIRRORED { (x + y, x - y) } else { (*x, *y) };
    }
}

fn store(out: &mut [f32], acc: &[f32], accumulate: bool) {
    if accumulate {
        out.iter_mut().zip(acc).for_each(|(o, a)| *o += a);
    } else {
        out.iter_mut().zip(acc).for_each(|(o, a)| *o = *a);
    }
}

/// One chunk of `N` columns, accumulated in registers; symmetric kernels add the two mirrored
/// inputs before multiplying.
#[inline(always)]
fn correlate_chunk<'a, const N: usize>(
    kernel: &PassKernel,
    line: impl Fn(usize) -> &'a [f32],
) -> [f32; N] {
    let taps = &kernel.taps32;
    let last = taps.len() - 1;
    let chunk = |t: usize| -> &'a [f32; N] {
        line(t)
            .first_chunk::<N>()
            .expect("every line holds a whole chunk (stride and padding)")
    };
    let mut acc = [0f32; N];
    if kernel.symmetric {
        let r = last / 2;
        let centre = chunk(r);
        for i in 0..N {
            acc[i] = taps[r] * centre[i];
        }
        for (t, &k) in taps[..r].iter().enumerate() {
            let (a, b) = (chunk(t), chunk(last - t));
            for i in 0..N {
                acc[i] = k.mul_add(a[i] + b[i], acc[i]);
            }
        }
    } else {
        for (t, &k) in taps.iter().enumerate() {
            let a = chunk(t);
            for i in 0..N {
                acc[i] = k.mul_add(a[i], acc[i]);
            }
        }
    }
    acc
}

#[cfg(test)]
mod tests {
    use super::reflect101;

    #[test]
    fn reflection_repeats() {
        let got: Vec<usize> = (-6..10).map(|p| reflect101(p, 4)).collect();
        assert_eq!(got, vec![0, 1, 2, 3, 2, 1, 0, 1, 2, 3, 2, 1, 0, 1, 2, 3]);
        assert_eq!(reflect101(-5, 1), 0);
    }
}
