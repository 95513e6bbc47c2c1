//! Local visual descriptors: the HSV saturation channel and the paper's bank of 151 filters.
//!
//! Every filter of the bank (docs/design.md#the-151-filters) is separable or a sum of two
//! separable terms, so [`FilterBank`] filters each image row once per distinct x kernel (37 of
//! them: a Gaussian, two shifted Gaussians and a second derivative per scale, and the small
//! Sobel/Laplace kernels) and then runs the y passes on those shared intermediate images, a few
//! of them at a time so that they stay in cache. Most kernels are symmetric, so passes work on
//! the sums `X[c+t] + X[c−t]` (half the multiplies); a shifted Gaussian and its mirror image are
//! one pass over the even and odd halves; and for each scale one y pass over the row pairs
//! `y ± t` of its Gaussian and second-derivative x passes feeds all of that scale's Gaussian,
//! anisotropic, LoG and top/bottom filters at once, so each loaded row serves many outputs. The
//! map path works in `f32` on the image minus its mean (which keeps the rounding error of the
//! sum-zero filters far below their responses); the pixel path works in `f64` and computes, for
//! each asked pixel, only the rows and columns the asked filters reach. The turned path
//! ([`FilterBank::turned_descriptors`]) evaluates the filters on a patch of the image turned
//! about each pixel (bilinear, the border reflected), for descriptors in a grasp's own frame.

mod bank;
mod filters;
mod maps;
mod pixels;
mod scale_groups;
mod turned;

pub use bank::FilterBank;
pub use turned::TurnedPixel;

/// The number of filters in the bank, and so the length of a descriptor.
pub const NUM_FEATURES: usize = 151;

/// The narrowest image the bank accepts: below it the finest scale `σ_0 = W/160` would fall
/// under half a pixel.
pub const MIN_WIDTH: usize = 80;

/// Why the bank refused an image, a pixel or a feature.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FeatureError {
    /// The image is narrower than [`MIN_WIDTH`].
    #[error("image is {width} px wide; the filter bank needs at least {MIN_WIDTH} px")]
    TooNarrow {
        /// The image width.
        width: usize,
    },
    /// The image has no rows.
    #[error("image has no rows")]
    NoRows,
    /// A buffer does not hold one value (or one RGB triple) per pixel.
    #[error("{what} has {actual} values; a {width}x{height} image needs {expected}")]
    WrongLength {
        /// Which buffer.
        what: &'static str,
        /// The image width.
        width: usize,
        /// The image height.
        height: usize,
        /// The number of values needed.
        expected: usize,
        /// The number of values given.
        actual: usize,
    },
    /// A pixel lies outside the image.
    #[error("pixel [{u}, {v}] is outside the {width}x{height} image")]
    PixelOutside {
        /// Column.
        u: u32,
        /// Row.
        v: u32,
        /// The image width.
        width: usize,
        /// The image height.
        height: usize,
    },
    /// A turned pixel's angle is not finite.
    #[error("the turn of pixel [{u}, {v}] is not a finite angle")]
    NonFiniteAngle {
        /// Column.
        u: u32,
        /// Row.
        v: u32,
    },
    /// A feature index is not below [`NUM_FEATURES`].
    #[error("feature index {index} is out of range (the bank has {NUM_FEATURES} filters)")]
    UnknownFeature {
        /// The index asked for.
        index: usize,
    },
}

/// HSV saturation `(max − min) / max` of each pixel of a row-major RGB image (`S = 0` where
/// `max = 0`), as `height × width` row-major values in `[0, 1]`.
pub fn saturation(rgb: &[u8], width: usize, height: usize) -> Result<Vec<f32>, FeatureError> {
    let expected = width.saturating_mul(height).saturating_mul(3);
    if rgb.len() != expected {
        return Err(FeatureError::WrongLength {
            what: "RGB buffer",
            width,
            height,
            expected,
            actual: rgb.len(),
        });
    }
    Ok(rgb
        .chunks_exact(3)
        .map(|p| {
            let max = p[0].max(p[1]).max(p[2]);
            let min = p[0].min(p[1]).min(p[2]);
            if max == 0 {
                0.0
            } else {
                (f64::from(max - min) / f64::from(max)) as f32
            }
        })
        .collect())
}

/// The names of the 151 filters in descriptor order (`gauss_s0`, …, `laplace_2`).
pub fn feature_names() -> Vec<String> {
    filters::filter_specs(MIN_WIDTH)
        .into_iter()
        .map(|spec| spec.name)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saturation_of_known_colours() {
        let rgb = [0, 0, 0, 255, 0, 0, 200, 100, 50, 7, 7, 7];
        let s = saturation(&rgb, 2, 2).expect("valid buffer");
        assert_eq!(s, vec![0.0, 1.0, 0.75, 0.0]);
        assert!(matches!(
            saturation(&rgb, 3, 2),
            Err(FeatureError::WrongLength { expected: 18, .. })
        ));
    }
}
