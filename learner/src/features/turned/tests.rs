//! The turned descriptors on every path equal, bit for bit, the one-sample-at-a-time
//! definition: the whole bounding-box patch sampled row by row, each x pass a [`dot`] along a
//! patch row (the implementation before the union of rectangles and the vector paths).

use rand::rngs::ChaCha12Rng;
use rand::{RngExt, SeedableRng};

use super::super::pixels::dot;
use super::patch::{Padded, Path};
use super::{FilterBank, NUM_FEATURES, TurnedPixel};

/// The reference: for each pixel, the bounding-box patch row-major, then the passes.
fn reference(bank: &FilterBank, image: &[f32], at: &[TurnedPixel], features: &[usize]) -> Vec<f64> {
    let plan = bank.plan(features);
    let padded = Padded::new(bank, image, plan.pad(), true);
    let [rx, ry] = plan.half;
    let row_len = 2 * rx + 1;
    let mut out = Vec::new();
    for turn in at {
        let (sin, cos) = turn.angle.sin_cos();
        let pad = padded.pad as f64;
        let [u, v] = turn.pixel.map(|c| f64::from(c) + pad);
        let [rxf, ryf] = plan.half.map(|r| r as f64);
        let mut patch = Vec::new();
        for b in 0..=2 * ry {
            let b = b as f64 - ryf;
            let (x0, y0) = (u - rxf * cos - b * sin, v - rxf * sin + b * cos);
            for a in 0..row_len {
                let a = a as f64;
                patch.push(padded.bilinear(x0 + a * cos, y0 + a * sin));
            }
        }
        let mut columns = vec![Vec::new(); bank.horizontals.len()];
        for &(h, reach) in &plan.passes {
            let kernel = &bank.horizontals[h];
            let r = kernel.radius();
            columns[h] = (ry - reach..=ry + reach)
                .map(|b| dot(&kernel.taps64, &patch[b * row_len + rx - r..][..2 * r + 1]))
                .collect();
        }
        for &f in features {
            let value: f64 = bank.filters[f]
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
    out
}

fn paths() -> Vec<Path> {
    let mut paths = vec![Path::Portable];
    if Path::detect() != Path::Portable {
        paths.push(Path::detect());
    }
    paths
}

#[test]
fn every_path_gives_the_reference_bits() {
    let mut rng = ChaCha12Rng::seed_from_u64(18);
    let (w, h) = (160, 120);
    let bank = FilterBank::new(w, h).unwrap();
    let bench_like: Vec<usize> = (0..12).map(|i| i * NUM_FEATURES / 12).collect();
    let all: Vec<usize> = (0..NUM_FEATURES).collect();
    let mut sets = vec![bench_like, all, vec![149], vec![144, 0, 150, 3]];
    for _ in 0..4 {
        let n = rng.random_range(1..20);
        sets.push((0..n).map(|_| rng.random_range(0..NUM_FEATURES)).collect());
    }
    for (s, features) in sets.iter().enumerate() {
        let image: Vec<f32> = (0..w * h).map(|_| rng.random::<f32>()).collect();
        let mut pixels = vec![[0, 0], [159, 119], [80, 60], [2, 118]];
        pixels.extend((0..6).map(|_| [rng.random_range(0..160), rng.random_range(0..120)]));
        let at: Vec<TurnedPixel> = pixels
            .into_iter()
            .map(|pixel| TurnedPixel {
                pixel,
                angle: rng.random_range(-7.0..7.0),
            })
            .collect();
        let want = reference(&bank, &image, &at, features);
        for path in paths() {
            let got = bank
                .turned_descriptors_on(path, &image, &at, features)
                .unwrap();
            assert_eq!(got.len(), want.len());
            for (i, (g, w)) in got.iter().zip(&want).enumerate() {
                assert_eq!(g.to_bits(), w.to_bits(), "set {s}, {path:?}, value {i}");
            }
        }
    }
}

#[test]
fn a_narrow_patch_and_a_tall_image_agree_too() {
    // Runs shorter than a vector (Sobel, Laplace alone) and an image taller than wide.
    let mut rng = ChaCha12Rng::seed_from_u64(19);
    let (w, h) = (80, 200);
    let bank = FilterBank::new(w, h).unwrap();
    let image: Vec<f32> = (0..w * h).map(|_| rng.random::<f32>()).collect();
    let at: Vec<TurnedPixel> = (0..8)
        .map(|k| TurnedPixel {
            pixel: [rng.random_range(0..80), rng.random_range(0..200)],
            angle: k as f64 * 0.4 + 0.1,
        })
        .collect();
    for features in [vec![144], vec![150], vec![145, 146, 149], vec![1, 2]] {
        let want = reference(&bank, &image, &at, &features);
        for path in paths() {
            let got = bank
                .turned_descriptors_on(path, &image, &at, &features)
                .unwrap();
            let same = got
                .iter()
                .zip(&want)
                .all(|(g, w)| g.to_bits() == w.to_bits());
            assert!(same && got.len() == want.len(), "{features:?} on {path:?}");
        }
    }
}
