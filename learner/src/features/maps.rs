//! The map path: all 151 response maps of a whole image in `f32`. Each row is filtered once
//! per distinct x kernel into intermediate images, a stage of a few of them at a time so that
//! they stay in cache, and the y passes of the filters that read only that stage run on them
//! (the folded per-scale passes live in [`super::scale_groups`]). Chunks of columns are
//! accumulated in registers.

use super::bank::{Filter, FilterBank, PassKernel, folded_pair_chunk};
use super::pixels::{ColumnJob, column_jobs};
use super::scale_groups::{Frame, ScaleGroups};
use super::{FeatureError, NUM_FEATURES};

/// Columns per register-held chunk of a pass (four AVX-512 registers of `f32`).
const WIDE: usize = 64;
/// Columns per chunk at the end of a row (two AVX-512 registers of `f32`); intermediate rows
/// are padded to a multiple of it.
pub(super) const NARROW: usize = 32;

/// The most x passes a stage holds at once.
const STAGE_SLOTS: usize = 4;

/// A few x passes of the map path and the y passes that read only them.
#[derive(Debug, Clone)]
pub(super) struct Stage {
    /// The x passes (indices into the bank's horizontals).
    pub(super) horizontals: Vec<usize>,
    /// The scale whose [`ScaleGroups`] read them, if any.
    pub(super) scale: Option<usize>,
    /// Filters computed one y pass per term from them.
    pub(super) per_term: Vec<usize>,
    /// The x passes, paired where two kernels can share their loads (taps in `f32`).
    pub(super) x_jobs: Vec<RowJob>,
}

/// A [`ColumnJob`] for the map path's rows, with `f32` taps.
#[derive(Debug, Clone)]
pub(super) enum RowJob {
    /// One kernel on its own.
    Single(usize),
    /// Two kernels in one pass: the horizontals, their folded taps, and whether mirrored.
    Pair([usize; 2], [Vec<f32>; 2], bool),
}

pub(super) fn column_jobs_f32(horizontals: &[PassKernel], indices: &[usize]) -> Vec<RowJob> {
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
pub(super) fn stages(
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

impl FilterBank {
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

/// `N` columns of [`correlate_pair`], accumulated in registers (see [`folded_pair_chunk`]).
#[inline(always)]
fn pair_row_chunk<const N: usize, const MIRRORED: bool>(
    taps: &[Vec<f32>; 2],
    line: &[f32],
    first: &mut [f32],
    second: &mut [f32],
) {
    let [a, b] = folded_pair_chunk::<f32, N, MIRRORED>([&taps[0], &taps[1]], |j| {
        line[j..]
            .first_chunk()
            .expect("every line holds a whole chunk (stride and padding)")
    });
    first.copy_from_slice(&a[..first.len()]);
    second.copy_from_slice(&b[..second.len()]);
}

fn store(out: &mut [f32], acc: &[f32], accumulate: bool) {
    if accumulate {
        out.iter_mut().zip(acc).for_each(|(o, a)| *o += a);
    } else {
        out.iter_mut().zip(acc).for_each(|(o, a)| *o = *a);
    }
}

/// One chunk of `N` columns of the pass of `kernel` over `line(t)`.
#[inline(always)]
fn correlate_chunk<'a, const N: usize>(
    kernel: &PassKernel,
    line: impl Fn(usize) -> &'a [f32],
) -> [f32; N] {
    kernel.correlate_chunk(|t| {
        line(t)
            .first_chunk::<N>()
            .expect("every line holds a whole chunk (stride and padding)")
    })
}
