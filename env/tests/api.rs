//! The gym contract, configuration checks, spaces, the vectorised env, ground truth.

mod common;

use afford_env::{Action, EnvConfig, EnvError, GraspEnv, HandConfig, VecEnv, catalogue, check_env};
use common::env_of;
use rand::SeedableRng;
use rand::rngs::ChaCha12Rng;

#[test]
fn check_env_passes() {
    let mut env = GraspEnv::new(EnvConfig::default()).unwrap();
    check_env(&mut env).unwrap();
}

#[test]
fn invalid_actions_are_rejected() {
    let mut env = GraspEnv::new(EnvConfig::default()).unwrap();
    let err = env.step(&Action::at([160, 0])).unwrap_err();
    assert!(matches!(
        err,
        EnvError::ActionOutOfSpace {
            width: 160,
            height: 120,
            ..
        }
    ));
    assert!(err.to_string().contains("160x120"));
    assert!(env.step(&Action::at([0, 120])).is_err());
    assert!(env.success_probability([0, 500], 4, 0).is_err());
    // A valid step still works after the rejections, once.
    assert!(env.step(&Action::at([80, 60])).is_ok());
    assert_eq!(
        env.step(&Action::at([80, 60])).unwrap_err(),
        EnvError::NeedsReset
    );
}

#[test]
fn bad_configs_name_the_value() {
    let cases: Vec<(EnvConfig, &str)> = vec![
        (
            EnvConfig {
                noise: -0.1,
                ..Default::default()
            },
            "noise",
        ),
        (
            EnvConfig {
                hand: HandConfig {
                    closing_force: 0.0,
                    ..Default::default()
                },
                ..Default::default()
            },
            "hand.closing_force",
        ),
        (
            EnvConfig {
                camera: afford_env::CameraConfig {
                    width: 0,
                    ..Default::default()
                },
                ..Default::default()
            },
            "camera.width",
        ),
        (
            EnvConfig {
                dt: 0.02,
                ..Default::default()
            },
            "dt",
        ),
        (
            EnvConfig {
                lift_speed: 0.5,
                ..Default::default()
            },
            "lift_speed",
        ),
        (
            EnvConfig {
                hold_time: 0.1,
                ..Default::default()
            },
            "hold_time",
        ),
        // Values the simulation cannot do: once they wrapped step counts (a 2e17 s hold was
        // a success after 93 steps) or hung (dt = 1e-300).
        (
            EnvConfig {
                hold_time: 2e17,
                ..Default::default()
            },
            "hold_time",
        ),
        (
            EnvConfig {
                dt: 1e-300,
                ..Default::default()
            },
            "dt",
        ),
        (
            EnvConfig {
                lift_height: 1e9,
                ..Default::default()
            },
            "lift_height",
        ),
        (
            EnvConfig {
                hand: HandConfig {
                    closing_force: 1e300,
                    ..Default::default()
                },
                ..Default::default()
            },
            "hand.closing_force",
        ),
        (
            EnvConfig {
                noise: 3.0,
                ..Default::default()
            },
            "noise",
        ),
    ];
    for (config, field) in cases {
        let err = GraspEnv::new(config).unwrap_err();
        assert!(err.to_string().contains(field), "{err}");
    }
    // Lower bounds a real hand can have: a millimetre, a millinewton, a millimetre a second
    // (1e-300 once passed as > 0), printed compactly; the bounds themselves pass.
    type Set = fn(&mut HandConfig, f64);
    let tiny = |set: Set, value: f64| {
        let mut hand = HandConfig::default();
        set(&mut hand, value);
        afford_env::EnvConfig {
            hand,
            ..Default::default()
        }
        .check()
    };
    let setters: [(&str, Set, f64); 6] = [
        ("hand.opening", |h, v| h.opening = v, 0.005),
        ("hand.finger_length", |h, v| h.finger_length = v, 0.005),
        ("hand.finger_width", |h, v| h.finger_width = v, 0.001),
        ("hand.closing_force", |h, v| h.closing_force = v, 0.001),
        ("hand.closing_speed", |h, v| h.closing_speed = v, 0.001),
        ("hand.finger_mass", |h, v| h.finger_mass = v, 0.001),
    ];
    for (field, set, low) in setters {
        let err = tiny(set, 1e-300).unwrap_err().to_string();
        assert!(err.contains(&format!("{field} = 1e-300")), "{err}");
        assert!(err.contains(&format!("[{low}, ")), "{err}");
        assert!(tiny(set, low).is_ok(), "{field} = {low}");
    }
    let err = GraspEnv::new(EnvConfig {
        objects: vec!["teapot".into()],
        ..Default::default()
    })
    .unwrap_err();
    let text = err.to_string();
    assert!(text.contains("teapot") && text.contains("salt_shaker") && text.contains("blue_ball"));
}

#[test]
fn config_round_trips_and_refuses_unknown_keys() {
    let config = EnvConfig::default();
    let text = serde_json::to_string(&config).unwrap();
    let back: EnvConfig = serde_json::from_str(&text).unwrap();
    assert_eq!(back, config);
    assert!(serde_json::from_str::<EnvConfig>(r#"{"hand": {"openning": 0.1}}"#).is_err());
    let partial: EnvConfig = serde_json::from_str(r#"{"noise": 0.0}"#).unwrap();
    assert_eq!(partial.noise, 0.0);
    assert_eq!(partial.hand, HandConfig::default());
}

#[test]
fn spaces_sample_and_contain() {
    let env = GraspEnv::new(EnvConfig::default()).unwrap();
    let mut rng = ChaCha12Rng::seed_from_u64(0);
    let actions = env.action_space();
    let observations = env.observation_space();
    for _ in 0..20 {
        assert!(actions.contains(&actions.sample(&mut rng)));
    }
    assert!(observations.contains(&observations.sample(&mut rng)));
    assert!(observations.contains(env.observation()));
    let mut bad = env.observation().clone();
    bad.depth[0] = f32::NAN;
    assert!(!observations.contains(&bad));
    assert!(!actions.contains(&Action::at([160, 5])));
}

#[test]
fn reset_streams_are_reproducible_and_cover_the_objects() {
    let mut env = GraspEnv::new(EnvConfig::default()).unwrap();
    env.reset(Some(99));
    let names: Vec<String> = (0..40).map(|_| env.reset(None).1.object).collect();
    env.reset(Some(99));
    let again: Vec<String> = (0..40).map(|_| env.reset(None).1.object).collect();
    assert_eq!(names, again);
    for train in afford_env::TRAIN_OBJECTS {
        assert!(names.iter().any(|n| n == train), "{train} never drawn");
    }
}

#[test]
fn vec_env_matches_single_envs() {
    let mut vec_env = VecEnv::new(EnvConfig::default(), 3).unwrap();
    let resets = vec_env.reset(&[Some(1), Some(2), Some(3)]).unwrap();
    let actions: Vec<Action> = resets
        .iter()
        .map(|(obs, _)| Action::at(obs.mask_centre().unwrap()))
        .collect();
    let steps = vec_env.step(&actions).unwrap();
    for (i, seed) in [1u64, 2, 3].into_iter().enumerate() {
        let mut env = GraspEnv::new(EnvConfig::default()).unwrap();
        env.reset(Some(seed));
        assert_eq!(env.step(&actions[i]).unwrap(), steps[i]);
    }
    assert!(vec_env.step(&actions[..1]).is_err());
}

#[test]
fn ground_truth_is_deterministic_across_thread_counts() {
    let mut env = env_of("mug");
    let (obs, _) = env.reset(Some(4));
    let pixel = obs.mask_centre().unwrap();
    let on = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| env.success_probability(pixel, 24, 9).unwrap())
    };
    let one = on(1);
    assert_eq!(one, on(2));
    assert_eq!(one.samples, 24);
}

#[test]
fn ground_truth_agrees_with_long_runs() {
    for (name, seed) in [
        ("ball", 0u64),
        ("mug", 1),
        ("rubber_duck", 2),
        ("tea_box_2", 3),
    ] {
        let mut env = env_of(name);
        let (obs, _) = env.reset(Some(seed));
        let centre = obs.mask_centre().unwrap();
        for pixel in [centre, [centre[0] + 6, centre[1]]] {
            let short = env.success_probability(pixel, 48, 1).unwrap();
            let long = env.success_probability(pixel, 240, 2).unwrap();
            let se = (short.stderr.powi(2) + long.stderr.powi(2))
                .sqrt()
                .max(0.02);
            assert!(
                (short.p - long.p).abs() <= 3.0 * se,
                "{name} {pixel:?}: {short:?} vs {long:?}"
            );
        }
    }
}

#[test]
fn catalogue_lists_fifteen_objects() {
    assert_eq!(catalogue().unwrap().len(), 15);
    for spec in catalogue().unwrap() {
        assert!(spec.mass > 0.0 && spec.friction > 0.0, "{}", spec.name);
        assert!(
            spec.size.iter().all(|s| *s > 0.0 && *s < 0.4),
            "{}",
            spec.name
        );
    }
}
