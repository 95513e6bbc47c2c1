//! Descriptors in a turned frame: angle 0 is the unturned pixel path bit for bit, and an image
//! turned by θ described at angle θ gives the unturned image's descriptors within the
//! resampling error of bilinear interpolation.

use afford_learner::features::{FeatureError, FilterBank, NUM_FEATURES, TurnedPixel};
use rand::rngs::ChaCha12Rng;
use rand::{RngExt, SeedableRng};

const SIDE: usize = 160;

/// A smooth, strongly oriented image: elongated Gaussian blobs near the centre `c`, zero far
/// from it, evaluated exactly at `c + R(−θ)(q − c)` for each pixel `q` (the image turned by θ).
fn blobs_turned(theta: f64) -> Vec<f32> {
    // (centre offset x, y, σ along, σ across, orientation, amplitude)
    let blobs = [
        (-6.0, 3.0, 9.0, 3.0, 0.3, 0.9),
        (8.0, -5.0, 5.0, 3.0, 1.4, 0.6),
        (2.0, 9.0, 4.0, 4.0, 0.0, 0.5),
    ];
    let c = (SIDE / 2) as f64;
    let (sin, cos) = theta.sin_cos();
    let mut image = vec![0f32; SIDE * SIDE];
    for (i, value) in image.iter_mut().enumerate() {
        let (qx, qy) = ((i % SIDE) as f64 - c, (i / SIDE) as f64 - c);
        // The unturned position that lands on q once turned by θ.
        let (x, y) = (qx * cos + qy * sin, -qx * sin + qy * cos);
        let sum: f64 = blobs
            .iter()
            .map(|&(bx, by, along, across, phi, amplitude)| {
                let (s, c) = f64::sin_cos(phi);
                let (dx, dy) = (x - bx, y - by);
                let (p, q) = (dx * c + dy * s, -dx * s + dy * c);
                amplitude * (-0.5 * (p * p / (along * along) + q * q / (across * across))).exp()
            })
            .sum();
        *value = sum as f32;
    }
    image
}

#[test]
fn angle_zero_is_the_unturned_path_bit_for_bit() {
    let (w, h) = (160, 120);
    let bank = FilterBank::new(w, h).unwrap();
    let mut rng = ChaCha12Rng::seed_from_u64(18);
    let image: Vec<f32> = (0..w * h).map(|_| rng.random::<f32>()).collect();
    let pixels: Vec<[u32; 2]> = [[0, 0], [159, 119], [80, 60], [3, 117], [150, 2]]
        .into_iter()
        .chain((0..20).map(|_| [rng.random_range(0..160), rng.random_range(0..120)]))
        .collect();
    let all: Vec<usize> = (0..NUM_FEATURES).collect();
    let subset = [149, 3, 40, 97, 144, 7, 30];
    for features in [&all[..], &subset[..]] {
        let want = bank.descriptors(&image, &pixels, features).unwrap();
        let at: Vec<TurnedPixel> = pixels
            .iter()
            .map(|&pixel| TurnedPixel { pixel, angle: 0.0 })
            .collect();
        let got = bank.turned_descriptors(&image, &at, features).unwrap();
        assert_eq!(got.len(), want.len());
        assert!(
            got.iter()
                .zip(&want)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
    }
}

/// The unturned and turned descriptors at the centre, and each feature's largest response to
/// the unturned image over a few angles (the scale the error is measured against).
#[test]
fn a_turned_image_described_at_its_angle_gives_the_unturned_descriptors() {
    let bank = FilterBank::new(SIDE, SIDE).unwrap();
    let features: Vec<usize> = (0..NUM_FEATURES).collect();
    let centre = [(SIDE / 2) as u32; 2];
    let want = bank
        .descriptors(&blobs_turned(0.0), &[centre], &features)
        .unwrap();
    // The scale of each filter family's responses: the largest |response| of its members.
    let family_scale = |f: usize| -> f64 {
        let family = match f {
            0..=7 => 0..8,
            8..=39 => 8..40,
            40..=47 => 40..48,
            48..=95 => 48..96,
            96..=143 => 96..144,
            144..=148 => 144..149,
            _ => 149..151,
        };
        family.map(|g| want[g].abs()).fold(0.0, f64::max)
    };
    for degrees in [30.0f64, 90.0, 135.0, -60.0, 200.0] {
        let theta = degrees.to_radians();
        let at = [TurnedPixel {
            pixel: centre,
            angle: theta,
        }];
        let got = bank
            .turned_descriptors(&blobs_turned(theta), &at, &features)
            .unwrap();
        for f in 0..NUM_FEATURES {
            // Bilinear resampling of blobs of σ ≥ 3 px: within 2% of the family's scale for
            // every filter of σ_0 or more and for Sobel (measured: at most 1.2%), within 15% for
            // the two Laplacians, whose one- and two-pixel second differences feel the
            // interpolation's averaging of neighbours most (measured: at most 10.5%).
            let bound = if f >= 149 { 0.15 } else { 0.02 };
            let error = (got[f] - want[f]).abs() / family_scale(f);
            assert!(
                error <= bound,
                "feature {f} at {degrees}°: {} against {} ({error})",
                got[f],
                want[f]
            );
        }
    }
}

#[test]
fn channels_and_bad_input() {
    let bank = FilterBank::new(160, 120).unwrap();
    let image = vec![0.5f32; 160 * 120];
    let turn = |pixel, angle| TurnedPixel { pixel, angle };
    // A constant image turned is the same constant: only the border rule could tell (to the
    // x passes' f32 sums of taps, about 1e-7 of it).
    let got = bank
        .turned_descriptors(&image, &[turn([0, 0], 1.0)], &[0, 7, 15])
        .unwrap();
    for value in got {
        assert!((value - 0.5).abs() < 1e-6, "{value}");
    }
    assert_eq!(
        bank.turned_descriptors(&image, &[turn([3, 4], f64::NAN)], &[0]),
        Err(FeatureError::NonFiniteAngle { u: 3, v: 4 })
    );
    assert!(matches!(
        bank.turned_descriptors(&image, &[turn([160, 4], 0.5)], &[0]),
        Err(FeatureError::PixelOutside { .. })
    ));
    assert!(matches!(
        bank.turned_descriptors(&image, &[turn([1, 4], 0.5)], &[151]),
        Err(FeatureError::UnknownFeature { index: 151 })
    ));
}
