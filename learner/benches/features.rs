//! Criterion benchmarks of the filter bank: whole maps at two sizes, descriptors at 64 pixels,
//! and turned descriptors as a decision with the hand's yaw asks for them (200 pixels at 8
//! angles, one of them 0, on 12 features spread over the 151).

use afford_learner::features::{FilterBank, NUM_FEATURES, TurnedPixel};
use criterion::{Criterion, criterion_group, criterion_main};
use rand::rngs::ChaCha12Rng;
use rand::{RngExt, SeedableRng};
use std::hint::black_box;

fn random_saturation(width: usize, height: usize, seed: u64) -> Vec<f32> {
    let mut rng = ChaCha12Rng::seed_from_u64(seed);
    (0..width * height)
        .map(|_| rng.random_range(0.0f32..1.0))
        .collect()
}

fn bench_bank(c: &mut Criterion) {
    for (w, h) in [(160, 120), (320, 240)] {
        let bank = FilterBank::new(w, h).expect("valid size");
        let sat = random_saturation(w, h, 1);
        c.bench_function(&format!("features/bank_{w}x{h}"), |b| {
            b.iter(|| black_box(bank.response_maps(black_box(&sat)).expect("valid image")))
        });
    }
    let (w, h) = (160, 120);
    let bank = FilterBank::new(w, h).expect("valid size");
    let sat = random_saturation(w, h, 2);
    let mut rng = ChaCha12Rng::seed_from_u64(3);
    let pixels: Vec<[u32; 2]> = (0..64)
        .map(|_| [rng.random_range(0..w as u32), rng.random_range(0..h as u32)])
        .collect();
    let all: Vec<usize> = (0..NUM_FEATURES).collect();
    c.bench_function("features/pixels64_all", |b| {
        b.iter(|| black_box(bank.descriptors(&sat, &pixels, &all).expect("valid pixels")))
    });
    let turns: Vec<TurnedPixel> = (0..200)
        .flat_map(|_| {
            let pixel = [rng.random_range(0..w as u32), rng.random_range(0..h as u32)];
            (0..8).map(move |k| TurnedPixel {
                pixel,
                angle: k as f64 * std::f64::consts::PI / 8.0,
            })
        })
        .collect();
    let active: Vec<usize> = (0..12).map(|i| i * NUM_FEATURES / 12).collect();
    c.bench_function("features/turned200x8_active12", |b| {
        b.iter(|| {
            black_box(
                bank.turned_descriptors(&sat, &turns, &active)
                    .expect("valid pixels"),
            )
        })
    });
}

criterion_group!(benches, bench_bank);
criterion_main!(benches);
