//! The grasp trial behaves physically: good grasps hold, bad ones and crippled hands fail.

mod common;

use afford_env::{Action, EnvConfig, GraspEnv, HandConfig, Reason, find_object};
use common::{centre_successes, env_of, env_with};

#[test]
fn ball_at_mask_centre_succeeds_in_most_seeds() {
    let mut env = env_of("ball");
    let successes = centre_successes(&mut env, 10);
    assert!(successes >= 9, "{successes}/10");
}

#[test]
fn bare_table_fails() {
    let mut env = env_of("ball");
    for seed in 0..5 {
        let (obs, _) = env.reset(Some(seed));
        // Bottom-left corner: table, far from the workspace.
        let pixel = [2, obs.height - 3];
        assert_eq!(obs.mask[((obs.height - 3) * obs.width + 2) as usize], 0);
        let step = env.step(&Action::at(pixel)).unwrap();
        assert!(!step.info.success);
        assert_eq!(step.info.reason, Reason::Missed);
        assert_eq!(step.reward, 0.0);
    }
}

#[test]
fn frictionless_fingers_fail() {
    let config = EnvConfig {
        hand: HandConfig {
            friction: 0.0,
            ..HandConfig::default()
        },
        ..EnvConfig::default()
    };
    let mut env = env_with("ball", config);
    assert_eq!(centre_successes(&mut env, 6), 0);
}

#[test]
fn negligible_closing_force_fails() {
    let config = EnvConfig {
        hand: HandConfig {
            closing_force: 1e-3,
            ..HandConfig::default()
        },
        ..EnvConfig::default()
    };
    let mut env = env_with("ball", config);
    assert_eq!(centre_successes(&mut env, 6), 0);
}

#[test]
fn a_can_narrow_enough_becomes_graspable() {
    let can = find_object("can").unwrap();
    let mut wide = env_of("can");
    assert_eq!(centre_successes(&mut wide, 6), 0);
    let narrow = can.narrowed(0.5).unwrap();
    let mut env = GraspEnv::with_objects(EnvConfig::default(), vec![narrow]).unwrap();
    assert!(centre_successes(&mut env, 6) >= 4);
}

#[test]
fn outcomes_are_seeded() {
    let mut env = env_of("rubber_duck");
    let run = |env: &mut GraspEnv, seed| {
        let (obs, _) = env.reset(Some(seed));
        let pixel = obs.mask_centre().unwrap();
        env.step(&Action::at(pixel)).unwrap()
    };
    let a = run(&mut env, 5);
    let b = run(&mut env, 5);
    assert_eq!(a, b);
    assert!(a.info.steps > 0);
    assert_eq!(a.info.pixel, Some(env.observation().mask_centre().unwrap()));
}

#[test]
fn frames_show_the_hand() {
    let mut env = env_of("ball");
    let obs = env.reset(Some(1)).0.clone();
    let pixel = obs.mask_centre().unwrap();
    let (step, frames) = env.step_with_frames(&Action::at(pixel), 10).unwrap();
    assert_eq!(frames.len() as u64, step.info.steps / 10);
    assert!(frames.iter().all(|f| f.rgb.len() == obs.rgb.len()));
    assert!(frames[0].rgb != obs.rgb, "the hand is drawn in frames");
    let mut plain = env_of("ball");
    plain.reset(Some(1));
    assert_eq!(plain.step(&Action::at(pixel)).unwrap(), step);
}
