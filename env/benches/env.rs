//! Criterion benchmarks of the world: whole trials and observations, a new scene each time.

use afford_env::{Action, EnvConfig, GraspEnv};
use criterion::{Criterion, criterion_group, criterion_main};

fn observations(c: &mut Criterion) {
    let mut env = GraspEnv::new(EnvConfig::default()).expect("default config is valid");
    c.bench_function("env/observation_160x120", |b| {
        b.iter(|| env.reset(None).1);
    });
}

fn trials(c: &mut Criterion) {
    let mut env = GraspEnv::new(EnvConfig::default()).expect("default config is valid");
    c.bench_function("env/trial", |b| {
        b.iter(|| {
            let (obs, _) = env.reset(None);
            let pixel = obs.mask_centre().unwrap_or([obs.width / 2, obs.height / 2]);
            env.step(&Action::at(pixel))
                .expect("pixel inside the image")
        });
    });
}

criterion_group!(benches, observations, trials);
criterion_main!(benches);
