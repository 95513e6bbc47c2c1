//! The hand's yaw: a turned hand is the same physical trial with the palm and fingers turned
//! about the vertical before the descent. The bat (31 cm long, lying) is the test object: across
//! the closing direction it blocks the fingers, along it it fits between them.

mod common;

use std::f64::consts::{FRAC_PI_2, PI};

use afford_env::{Action, EnvError, GraspEnv};
use common::env_of;

/// Heading of the bat's long axis (its local x) on the table, degrees from world x towards
/// world z, in (-180, 180].
fn bat_heading(env: &GraspEnv) -> f64 {
    let (_, axis_angle) = env.object_pose();
    let angle = axis_angle.iter().map(|a| a * a).sum::<f64>().sqrt();
    if angle == 0.0 {
        return 0.0;
    }
    let k = axis_angle.map(|a| a / angle);
    // Rodrigues' rotation of (1, 0, 0): only the x and z components are needed.
    let (c, s) = (angle.cos(), angle.sin());
    let x = c + k[0] * k[0] * (1.0 - c);
    let z = -k[1] * s + k[2] * k[0] * (1.0 - c);
    z.atan2(x).to_degrees()
}

/// The grasp at the mask centre of scene `seed` with the hand turned by `yaw`.
fn centre_grasp(env: &mut GraspEnv, seed: u64, yaw: f64) -> bool {
    let (obs, _) = env.reset(Some(seed));
    let pixel = obs.mask_centre().expect("object visible");
    env.step(&Action::turned(pixel, yaw))
        .expect("valid action")
        .info
        .success
}

#[test]
fn the_bat_lying_along_x_fails_unturned_and_mostly_succeeds_turned_a_quarter() {
    let mut env = env_of("bat");
    // Scenes whose bat lies within 20° of world x: the unturned hand closes along its length.
    let along_x: Vec<u64> = (0..40)
        .filter(|seed| {
            env.reset(Some(*seed));
            let h = bat_heading(&env);
            h.to_radians().cos().abs() > 20f64.to_radians().cos()
        })
        .collect();
    assert!(along_x.len() >= 5, "{along_x:?}");
    for seed in &along_x {
        assert!(!centre_grasp(&mut env, *seed, 0.0), "seed {seed} at yaw 0");
    }
    let turned = along_x
        .iter()
        .filter(|seed| centre_grasp(&mut env, **seed, FRAC_PI_2))
        .count();
    assert!(
        5 * turned >= 4 * along_x.len(),
        "{turned}/{} at yaw 90°",
        along_x.len()
    );
}

#[test]
fn the_hand_turned_across_the_bat_succeeds_whatever_its_heading() {
    // The fingers close along (cos yaw, 0, -sin yaw): across a heading h at yaw -(h + 90°).
    let mut env = env_of("bat");
    let successes = (0..10u64)
        .filter(|seed| {
            env.reset(Some(*seed));
            let across = (-(bat_heading(&env) + 90.0)).rem_euclid(180.0).to_radians();
            centre_grasp(&mut env, *seed, across)
        })
        .count();
    assert!(successes >= 9, "{successes}/10");
}

#[test]
fn yaw_zero_is_the_unturned_hand() {
    let mut env = env_of("bat");
    let (obs, _) = env.reset(Some(3));
    let pixel = obs.mask_centre().unwrap();
    let unturned = env.step(&Action::at(pixel)).unwrap();
    env.reset(Some(3));
    assert_eq!(env.step(&Action::turned(pixel, 0.0)).unwrap(), unturned);
    assert_eq!(unturned.info.yaw, 0.0);
    let json = serde_json::to_value(&unturned.info).unwrap();
    assert!(json.get("yaw").is_none(), "yaw 0 keeps the old JSON");
    assert_eq!(
        env.success_probability(pixel, 6, 4).unwrap(),
        env.success_probability_at(&Action::at(pixel), 6, 4)
            .unwrap()
    );
}

#[test]
fn unturned_trials_keep_the_bits_recorded_before_the_yaw() {
    // `afford grasp --object O --seed S --pixel 80,60` printed by main's 218f991: a blocked
    // bat and a ball lifted and held to the end.
    for (object, seed, steps, lift) in [
        ("bat", 3, 26, -0.000036947429180145264),
        ("ball", 1, 133, 0.14971378445625305),
    ] {
        let mut env = env_of(object);
        env.reset(Some(seed));
        let step = env.step(&Action::at([80, 60])).unwrap();
        assert_eq!((step.info.steps, step.info.lift), (steps, lift), "{object}");
    }
}

#[test]
fn a_turned_trial_records_its_yaw_and_is_seeded() {
    let mut env = env_of("bat");
    let (obs, _) = env.reset(Some(3));
    let pixel = obs.mask_centre().unwrap();
    let a = env.step(&Action::turned(pixel, FRAC_PI_2)).unwrap();
    env.reset(Some(3));
    assert_eq!(env.step(&Action::turned(pixel, FRAC_PI_2)).unwrap(), a);
    assert_eq!(a.info.yaw, FRAC_PI_2);
    assert_eq!(serde_json::to_value(&a.info).unwrap()["yaw"], FRAC_PI_2);
}

#[test]
fn a_bad_yaw_is_refused_naming_it() {
    let mut env = env_of("bat");
    let (obs, _) = env.reset(Some(3));
    let pixel = obs.mask_centre().unwrap();
    for yaw in [f64::NAN, f64::INFINITY, -0.1, PI, 4.0] {
        let action = Action::turned(pixel, yaw);
        assert!(!env.action_space().contains(&action));
        let err = env.step(&action).unwrap_err();
        assert!(
            matches!(&err, EnvError::InvalidArgument(m) if m.contains(&format!("yaw {yaw}"))),
            "{err}"
        );
        assert!(env.success_probability_at(&action, 4, 0).is_err());
    }
    // Refusals do not end the episode.
    assert!(env.step(&Action::turned(pixel, 3.0)).is_ok());
}

/// Columns spanned by the hand in a frame: pixels changed from the observation and of the
/// hand's bluish grey (red and green alike, blue above them), which neither the table, its
/// shadows nor the bat show.
fn hand_columns(before: &[u8], after: &[u8], width: usize) -> usize {
    let columns: Vec<usize> = before
        .chunks(3)
        .zip(after.chunks(3))
        .enumerate()
        .filter(|(_, (a, b))| {
            a != b && b[0].abs_diff(b[1]) <= 2 && b[2] > b[0] + 2 && b[2] < b[0] + b[0] / 4
        })
        .map(|(i, _)| i % width)
        .collect();
    columns.iter().max().unwrap() - columns.iter().min().unwrap()
}

#[test]
fn frames_show_the_turned_hand() {
    let mut env = env_of("bat");
    let obs = env.reset(Some(3)).0.clone();
    let pixel = obs.mask_centre().unwrap();
    let width = obs.width as usize;
    let first_frame_extent = |env: &mut GraspEnv, yaw| {
        env.reset(Some(3));
        let (_, frames) = env
            .step_with_frames(&Action::turned(pixel, yaw), 10)
            .unwrap();
        hand_columns(&obs.rgb, &frames[0].rgb, width)
    };
    let unturned_columns = first_frame_extent(&mut env, 0.0);
    let turned_columns = first_frame_extent(&mut env, FRAC_PI_2);
    // The open hand spans 13 cm along its closing direction and 8 cm across it: turned a
    // quarter, it covers far fewer image columns (world x runs along the image's rows).
    assert!(
        4 * turned_columns < 3 * unturned_columns,
        "{turned_columns} vs {unturned_columns} columns"
    );
}
