//! The `features` section of `afford bench`: the whole bank at two sizes and descriptors at 64
//! pixels, one thread, on seeded random saturation images.

use super::{Figure, median_seconds};
use afford_learner::features::{FilterBank, NUM_FEATURES};
use anyhow::Result;
use rand::rngs::ChaCha12Rng;
use rand::{RngExt, SeedableRng};
use std::hint::black_box;

fn random_saturation(width: usize, height: usize, rng: &mut ChaCha12Rng) -> Vec<f32> {
    (0..width * height)
        .map(|_| rng.random_range(0.0f32..1.0))
        .collect()
}

/// Measures the features figures.
pub fn run() -> Result<Vec<Figure>> {
    let mut rng = ChaCha12Rng::seed_from_u64(4);
    let mut figures = Vec::new();
    for (w, h, reps, key, target) in [
        (160, 120, 30, "features.bank_ms_160x120", "<= 10"),
        (320, 240, 9, "features.bank_ms_320x240", "<= 80"),
    ] {
        let bank = FilterBank::new(w, h)?;
        let sat = random_saturation(w, h, &mut rng);
        let seconds = median_seconds(reps, || {
            black_box(bank.response_maps(black_box(&sat)).ok());
        });
        figures.push(Figure::new(key, seconds * 1e3, "ms", Some(target)));
    }
    let (w, h) = (160, 120);
    let bank = FilterBank::new(w, h)?;
    let sat = random_saturation(w, h, &mut rng);
    let pixels: Vec<[u32; 2]> = (0..64)
        .map(|_| [rng.random_range(0..w as u32), rng.random_range(0..h as u32)])
        .collect();
    let all: Vec<usize> = (0..NUM_FEATURES).collect();
    let seconds = median_seconds(100, || {
        black_box(bank.descriptors(black_box(&sat), &pixels, &all).ok());
    });
    figures.push(Figure::new(
        "features.pixels64_ms",
        seconds * 1e3,
        "ms",
        Some("<= 1"),
    ));
    Ok(figures)
}
