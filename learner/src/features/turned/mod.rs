//! Descriptors in a turned frame: the bank evaluated on the image turned about a pixel.
//!
//! The bank is not rotation-invariant (left/right/top/bottom Gaussians, skews, Sobel
//! orientations), so a grasp whose hand closes along some direction of the image is described
//! in the frame where that direction is the image's x axis. [`FilterBank::turned_descriptors`]
//! takes, for each pixel `p`, an angle `θ` (radians, from the image's +x axis towards +y, i.e.
//! towards the rows below: image coordinates) and evaluates the asked filters at the centre of
//! the turned patch
//!
//! ```text
//! T(a, b) = I(p + a·(cos θ, sin θ) + b·(−sin θ, cos θ)),   a, b integers,
//! ```
//!
//! so the image direction `θ` becomes the patch's +x axis and the patch keeps the image's
//! handedness (at `θ = 0`, `T` is `I` about `p`). `I` at a non-integer place is bilinear in its
//! four neighbouring pixels (pixel centres at integer coordinates), each neighbour's index taken
//! through the bank's border rule (docs/design.md#border-rule: BORDER_REFLECT_101), so the
//! border of a turned patch is the reflected image, as it is for the unturned bank. The patch
//! is only as large as the asked filters' support, never a whole turned image, and only the
//! samples they read are taken: each needed x pass reads its own rectangle (its kernel's
//! columns by its reach in rows), and the patch is the union of those rectangles.
//!
//! A bilinear sample is taken in `f32`, the image's type (its position rounded to `f32` once
//! computed in `f64`), into an `f32` patch; the x passes sum in `f32` too (a symmetric
//! kernel's mirrored samples added before its tap multiplies them), widened to `f64` for the
//! y passes. The wide filters
//! are evaluated on coarse patches ([`coarse`]): a filter whose every Gaussian is at least
//! 2.8 px wide on the image blurred by `g(1.5)` sampled every 2 px, at least 5.6 px wide on
//! the image blurred by `g(3)` every 4 px, each with its filter rebuilt for that sampling; the
//! narrower filters and the stencils (Sobel, Laplace) on the image itself, one pixel apart.
//!
//! The samples and the x passes run several patch rows per vector ([`patch`]; AVX-512 or AVX2
//! where the CPU has it, else a portable twin), each value by the same IEEE operations in the
//! same order as one sample at a time, so every path gives the same bits (the unit tests hold
//! the one-sample definition and compare bit for bit).
//!
//! A pixel with `θ = 0` takes the unturned pixel path ([`FilterBank::descriptors`]), so it gets
//! exactly today's descriptors. At any other angle the bilinear resampling smooths the image
//! slightly: on a smooth image it changes a response by a small fraction of its range (the
//! tests state and check the bound), and the one-pixel filters (Sobel, Laplace) feel it most;
//! the coarse patches change a wide filter's response by less again (bounded in the tests).

use super::bank::{Filter, FilterBank, PassKernel};
use super::{FeatureError, NUM_FEATURES};

mod avx2;
mod avx512;
mod coarse;
mod patch;
#[cfg(test)]
mod tests;

pub(super) use coarse::Coarse;
use patch::{Padded, Path, Workspace};

/// A pixel and the angle its patch is turned by before the bank runs on it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnedPixel {
    /// `[u, v]` = `[column, row]`.
    pub pixel: [u32; 2],
    /// Radians, from the image's +x axis towards +y (rows below); 0 is the unturned image.
    pub angle: f64,
}

/// Which shared x passes the asked filters need, how far up and down each must reach, and the
/// part of the patch that covers them all.
struct Plan {
    /// `(horizontal, reach)` for every needed x pass.
    passes: Vec<(usize, usize)>,
    /// The reach of each shared x pass (0 where it is not needed).
    reach: Vec<usize>,
    /// Half-width and half-height of the patch's bounding box.
    half: [usize; 2],
    /// For each patch column `a + rx` (`a` in `−rx..=rx`), how many rows above and below the
    /// centre row the passes reading that column reach: the union of their rectangles.
    column_reach: Vec<usize>,
}

impl FilterBank {
    /// The responses of the filters `features` (indices into the 151, in the order given) on
    /// the image turned about each of `at`'s pixels by its angle (see the module's doc), as
    /// `at.len() × features.len()` values row-major, in `f64`. Angle 0 gives exactly
    /// [`FilterBank::descriptors`].
    pub fn turned_descriptors(
        &self,
        image: &[f32],
        at: &[TurnedPixel],
        features: &[usize],
    ) -> Result<Vec<f64>, FeatureError> {
        self.turned_descriptors_on(Path::detect(), image, at, features)
    }

    /// [`FilterBank::turned_descriptors`] with the turned patches on `path`.
    fn turned_descriptors_on(
        &self,
        path: Path,
        image: &[f32],
        at: &[TurnedPixel],
        features: &[usize],
    ) -> Result<Vec<f64>, FeatureError> {
        self.check_saturation(image)?;
        if let Some(t) = at.iter().find(|t| !t.angle.is_finite()) {
            let [u, v] = t.pixel;
            return Err(FeatureError::NonFiniteAngle { u, v });
        }
        if let Some([u, v]) = at
            .iter()
            .map(|t| t.pixel)
            .find(|[u, v]| *u as usize >= self.width || *v as usize >= self.height)
        {
            return Err(FeatureError::PixelOutside {
                u,
                v,
                width: self.width,
                height: self.height,
            });
        }
        if let Some(&index) = features.iter().find(|&&f| f >= NUM_FEATURES) {
            return Err(FeatureError::UnknownFeature { index });
        }
        let unturned: Vec<[u32; 2]> = at
            .iter()
            .filter(|t| t.angle == 0.0)
            .map(|t| t.pixel)
            .collect();
        let exact = self.descriptors(image, &unturned, features)?;
        let mut exact = exact.chunks_exact(features.len().max(1));
        // Only turned pixels read the padded images; with none, empty ones are never read.
        let turned = at.iter().any(|t| t.angle != 0.0);
        // Each asked filter at the coarsest level that has its twin, or the bank's own.
        let level_of = |f: usize| self.coarse.iter().rposition(|c| c.filters[f].is_some());
        let fine = (0..features.len())
            .filter(|&i| level_of(features[i]).is_none())
            .map(|i| (i, &self.filters[features[i]]));
        let mut parts = vec![Part::new(
            self,
            &self.horizontals,
            fine.collect(),
            image,
            1.0,
            turned,
        )];
        for (l, level) in self.coarse.iter().enumerate() {
            let filters: Vec<(usize, &Filter)> = (0..features.len())
                .filter(|&i| level_of(features[i]) == Some(l))
                .filter_map(|i| Some((i, level.filters[features[i]].as_ref()?)))
                .collect();
            let blurred = if turned && !filters.is_empty() {
                level.blurred(image, self.width, self.height)
            } else {
                Vec::new()
            };
            let spacing = level.sampling.spacing;
            parts.push(Part::new(
                self,
                &level.horizontals,
                filters,
                &blurred,
                spacing,
                turned,
            ));
        }
        let mut out = Vec::with_capacity(at.len() * features.len());
        let mut row = vec![0.0; features.len()];
        for turn in at {
            if features.is_empty() {
                break;
            }
            if turn.angle == 0.0 {
                out.extend_from_slice(exact.next().expect("one exact row per unturned pixel"));
                continue;
            }
            for part in &mut parts {
                part.describe(path, *turn, &mut row);
            }
            out.extend_from_slice(&row);
        }
        Ok(out)
    }
}

/// The filters of one sampling of the turned patches (the bank's own, or the coarse twins),
/// with their places among the asked features, the image they sample and their buffers.
struct Part<'a> {
    horizontals: &'a [PassKernel],
    filters: Vec<(usize, &'a Filter)>,
    plan: Plan,
    image: Padded,
    work: Workspace,
    spacing: f64,
}

impl<'a> Part<'a> {
    /// `filters` over `horizontals`, sampling `image` (of `bank`'s size) every `spacing`
    /// pixels; the padded copy is only made if some pixel is `turned`.
    fn new(
        bank: &FilterBank,
        horizontals: &'a [PassKernel],
        filters: Vec<(usize, &'a Filter)>,
        image: &[f32],
        spacing: f64,
        turned: bool,
    ) -> Self {
        let plan = Plan::new(horizontals, filters.iter().map(|&(_, f)| f));
        let needed = turned && !filters.is_empty();
        let image = Padded::new(
            bank,
            image,
            if needed { plan.pad(spacing) } else { 0 },
            needed,
        );
        Self {
            horizontals,
            work: Workspace::new(horizontals.len(), &plan),
            filters,
            plan,
            image,
            spacing,
        }
    }

    /// Writes this part's filters on the patch of `turn` into their places of `row`.
    fn describe(&mut self, path: Path, turn: TurnedPixel, row: &mut [f64]) {
        if self.filters.is_empty() {
            return;
        }
        let (plan, image) = (&self.plan, &self.image);
        self.work
            .x_passes(path, self.horizontals, plan, image, turn, self.spacing);
        for &(i, filter) in &self.filters {
            row[i] = self.work.y_passes(plan, filter);
        }
    }
}

impl Plan {
    /// The x passes `filters` need (over the shared x kernels `horizontals`), with their
    /// reaches, and the patch covering them.
    fn new<'f>(horizontals: &[PassKernel], filters: impl Iterator<Item = &'f Filter>) -> Self {
        let mut reach: Vec<Option<usize>> = vec![None; horizontals.len()];
        for filter in filters {
            for term in &filter.terms {
                let r = term.vertical.radius();
                let slot = &mut reach[term.horizontal];
                *slot = Some(slot.map_or(r, |old| old.max(r)));
            }
        }
        let passes: Vec<(usize, usize)> = reach
            .iter()
            .enumerate()
            .filter_map(|(h, r)| r.map(|r| (h, r)))
            .collect();
        let rx = passes
            .iter()
            .map(|&(h, _)| horizontals[h].radius())
            .max()
            .unwrap_or(0);
        let ry = passes.iter().map(|&(_, r)| r).max().unwrap_or(0);
        let column_reach = (0..=2 * rx)
            .map(|column| {
                let a = column.abs_diff(rx);
                passes
                    .iter()
                    .filter(|&&(h, _)| horizontals[h].radius() >= a)
                    .map(|&(_, reach)| reach)
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        Plan {
            reach: reach.iter().map(|r| r.unwrap_or(0)).collect(),
            passes,
            half: [rx, ry],
            column_reach,
        }
    }

    /// The reflected border a turned patch needs at `spacing` pixels between samples: no
    /// sample lies farther from its pixel than the patch's half-diagonal, and bilinear reads
    /// one pixel beyond.
    fn pad(&self, spacing: f64) -> usize {
        let [rx, ry] = self.half.map(|r| r as f64);
        (spacing * rx.hypot(ry)).ceil() as usize + 2
    }
}
