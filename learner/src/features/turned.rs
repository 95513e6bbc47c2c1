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
//! through the bank's border rule (DESIGN.md: BORDER_REFLECT_101, applied repeatedly), so the
//! border of a turned patch is the reflected image, as it is for the unturned bank. The patch
//! is only as large as the asked filters' support (the largest x radius by the largest y reach
//! among them), never a whole turned image.
//!
//! A pixel with `θ = 0` takes the unturned pixel path ([`FilterBank::descriptors`]), so it gets
//! exactly today's descriptors. At any other angle the bilinear resampling smooths the image
//! slightly: on a smooth image it changes a response by a small fraction of its range (the
//! tests state and check the bound), and the one-pixel filters (Sobel, Laplace) feel it most.

use super::bank::{FilterBank, reflect101};
use super::pixels::dot;
use super::{FeatureError, NUM_FEATURES};

/// A pixel and the angle its patch is turned by before the bank runs on it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnedPixel {
    /// `[u, v]` = `[column, row]`.
    pub pixel: [u32; 2],
    /// Radians, from the image's +x axis towards +y (rows below); 0 is the unturned image.
    pub angle: f64,
}

/// Which shared x passes the asked filters need, how far up and down each must reach, and the
/// patch that covers them all.
struct Plan {
    /// `(horizontal, reach)` for every needed x pass.
    passes: Vec<(usize, usize)>,
    /// The reach of each shared x pass (0 where it is not needed).
    reach: Vec<usize>,
    /// Half-width and half-height of the patch.
    half: [usize; 2],
}

impl Plan {
    /// The reflected border a turned patch needs: no sample lies farther from its pixel than
    /// the patch's half-diagonal, and bilinear reads one pixel beyond.
    fn pad(&self) -> usize {
        let [rx, ry] = self.half.map(|r| r as f64);
        rx.hypot(ry).ceil() as usize + 2
    }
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
        let plan = self.plan(features);
        // Only turned pixels read the padded copy; with none, an empty one is never read.
        let turned = at.iter().any(|t| t.angle != 0.0) && !features.is_empty();
        let padded = self.padded(image, if turned { plan.pad() } else { 0 }, turned);
        let mut patch = Vec::new();
        let mut columns: Vec<Vec<f64>> = vec![Vec::new(); self.horizontals.len()];
        let mut out = Vec::with_capacity(at.len() * features.len());
        for turn in at {
            if features.is_empty() {
                break;
            }
            if turn.angle == 0.0 {
                out.extend_from_slice(exact.next().expect("one exact row per unturned pixel"));
                continue;
            }
            Self::sample_patch(&padded, *turn, plan.half, &mut patch);
            let [rx, ry] = plan.half;
            let row_len = 2 * rx + 1;
            for &(h, reach) in &plan.passes {
                let kernel = &self.horizontals[h];
                let r = kernel.radius();
                let column = &mut columns[h];
                column.clear();
                column.extend((ry - reach..=ry + reach).map(|b| {
                    let row = &patch[b * row_len + rx - r..][..2 * r + 1];
                    dot(&kernel.taps64, row)
                }));
            }
            for &f in features {
                let value = self.filters[f]
                    .terms
                    .iter()
                    .map(|term| {
                        let reach = plan.reach[term.horizontal];
                        let ty = term.vertical.radius();
                        let column = &columns[term.horizontal][reach - ty..][..2 * ty + 1];
                        dot(&term.vertical.taps64, column)
                    })
                    .sum();
                out.push(value);
            }
        }
        Ok(out)
    }

    /// The x passes `features` need, with their reaches, and the patch covering them.
    fn plan(&self, features: &[usize]) -> Plan {
        let mut reach: Vec<Option<usize>> = vec![None; self.horizontals.len()];
        for &f in features.iter().filter(|&&f| f < NUM_FEATURES) {
            for term in &self.filters[f].terms {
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
            .map(|&(h, _)| self.horizontals[h].radius())
            .max()
            .unwrap_or(0);
        let ry = passes.iter().map(|&(_, r)| r).max().unwrap_or(0);
        Plan {
            reach: reach.iter().map(|r| r.unwrap_or(0)).collect(),
            passes,
            half: [rx, ry],
        }
    }

    /// `image` in `f64` with a border of `pad` reflected pixels on every side (row-major,
    /// rows of `width + 2·pad`), so that a turned patch samples it without index checks; no
    /// pixels unless `needed`.
    fn padded(&self, image: &[f32], pad: usize, needed: bool) -> Padded {
        let (w, h) = (self.width, self.height);
        let stride = w + 2 * pad;
        if !needed {
            return Padded {
                data: Vec::new(),
                stride,
                pad,
            };
        }
        let columns: Vec<usize> = (0..stride)
            .map(|x| reflect101(x as isize - pad as isize, w))
            .collect();
        let mut data = Vec::with_capacity(stride * (h + 2 * pad));
        for y in 0..h + 2 * pad {
            let row = &image[reflect101(y as isize - pad as isize, h) * w..][..w];
            data.extend(columns.iter().map(|&x| f64::from(row[x])));
        }
        Padded { data, stride, pad }
    }

    /// The turned patch `T(a, b)` for `a` in `−rx..=rx`, `b` in `−ry..=ry`, row-major (rows of
    /// `2rx + 1`), into `patch`, sampled from the padded image (whose border covers every
    /// sample: see [`Plan::pad`]).
    fn sample_patch(image: &Padded, turn: TurnedPixel, half: [usize; 2], patch: &mut Vec<f64>) {
        let (sin, cos) = turn.angle.sin_cos();
        let pad = image.pad as f64;
        let [u, v] = turn.pixel.map(|c| f64::from(c) + pad);
        let [rx, ry] = half.map(|r| r as f64);
        patch.clear();
        for b in 0..=2 * half[1] {
            let b = b as f64 - ry;
            // Row b starts at a = −rx and steps by (cos, sin) per column.
            let (x0, y0) = (u - rx * cos - b * sin, v - rx * sin + b * cos);
            patch.extend((0..=2 * half[0]).map(|a| {
                let a = a as f64;
                let (x, y) = (x0 + a * cos, y0 + a * sin);
                let (fx, fy) = (x.floor(), y.floor());
                let (tx, ty) = (x - fx, y - fy);
                let i = fy as usize * image.stride + fx as usize;
                let top = &image.data[i..i + 2];
                let bottom = &image.data[i + image.stride..i + image.stride + 2];
                let upper = top[0] + tx * (top[1] - top[0]);
                let lower = bottom[0] + tx * (bottom[1] - bottom[0]);
                upper + ty * (lower - upper)
            }));
        }
    }
}

/// An image in `f64` with a reflected border (see [`FilterBank::padded`]).
struct Padded {
    data: Vec<f64>,
    stride: usize,
    pad: usize,
}
