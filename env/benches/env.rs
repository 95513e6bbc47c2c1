//! Criterion benchmarks of the world: whole trials and observations, a new scene each time.

use afford_env::{Action, EnvConfig, GraspEnv};
use criterion::{Criterion, criterion_group, criterion_main};

fn observations(c: &mut Criterion) {
    let mut env = GraspEnv::new(EnvConfig::default()).expect("default config is valid");
    c.bench_function("env/observation_160x120", |b| {
        b.iter(|| env.reset(None));
    });
}

fn trials(c: &mut Criterion) {
    let mut env = GraspEnv::new(EnvConfig::default()).expect("default config is valid");
    c.bench_function("env/trial", |b| {
        b.iter(|| {
            let (obs, _) = env.reset(None);
            let pixel =
                mask_centre(&obs.mask, obs.width).unwrap_or([obs.width / 2, obs.height / 2]);
            env.step(&Action { pixel }).expect("pixel inside the image")
        });
    });
}

/// The pixel nearest the centroid of the object's mask.
fn mask_centre(mask: &[u8], width: u32) -> Option<[u32; 2]> {
    let (mut su, mut sv, mut n) = (0u64, 0u64, 0u64);
    for (i, m) in mask.iter().enumerate() {
        if *m != 0 {
            su += i as u64 % width as u64;
            sv += i as u64 / width as u64;
            n += 1;
        }
    }
    (n > 0).then(|| [(su / n) as u32, (sv / n) as u32])
}

criterion_group!(benches, observations, trials);
criterion_main!(benches);
