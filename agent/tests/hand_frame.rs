//! Descriptors in the hand's frame on a rendered scene: yaw 0 is today's descriptors bit for
//! bit, the turn is measured through the camera (world −z appears towards the top of the
//! image), and every channel turns alike.

use afford_agent::hand_turn;
use afford_agent::{Channel, FeatureParams, Perception};
use afford_env::{Action, EnvConfig, GraspEnv, Observation};
use afford_learner::features::NUM_FEATURES;
use std::f64::consts::{FRAC_PI_2, PI};

fn observation() -> Observation {
    let mut env = GraspEnv::new(EnvConfig::default()).unwrap();
    env.reset(Some(3));
    env.observation().clone()
}

#[test]
fn yaw_zero_gives_todays_descriptors_and_other_yaws_differ() {
    let obs = observation();
    let perception = Perception::new(obs.width, obs.height, &FeatureParams::default()).unwrap();
    let view = perception.look(&obs).unwrap();
    let centre = obs.mask_centre().unwrap();
    let pixels = [centre, [0, 0], [obs.width - 1, 40], [30, 70]];
    let all: Vec<usize> = (0..NUM_FEATURES).collect();
    let today = perception.describe(&view, &pixels, &all).unwrap();
    // Unturned grasps mixed with turned ones: the unturned rows are today's, bit for bit.
    let actions: Vec<Action> = pixels
        .iter()
        .flat_map(|&p| [Action::at(p), Action::turned(p, FRAC_PI_2)])
        .collect();
    let got = perception.describe_at(&view, &actions, &all).unwrap();
    for (i, row) in got.chunks_exact(NUM_FEATURES).enumerate() {
        let want = &today[(i / 2) * NUM_FEATURES..][..NUM_FEATURES];
        if i % 2 == 0 {
            assert!(
                row.iter()
                    .zip(want)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
            );
        } else {
            assert_ne!(
                row,
                want,
                "a quarter turn changed nothing at {:?}",
                pixels[i / 2]
            );
        }
    }
}

#[test]
fn the_turn_is_measured_through_the_camera() {
    let obs = observation();
    let camera = &obs.camera;
    // Yaw 0 is no turn, exactly.
    assert_eq!(hand_turn(camera, &obs.depth, [10, 10], 0.0), Some(0.0));
    // A quarter turn closes along world −z, away from the camera: towards the top of the
    // image (−v), foreshortened but still a quarter turn of the image near its centre column.
    let centre = [obs.width / 2, obs.height / 2];
    let quarter = hand_turn(camera, &obs.depth, centre, FRAC_PI_2).unwrap();
    assert!((quarter + FRAC_PI_2).abs() < 0.1, "{quarter}");
    // An eighth turn is foreshortened: the camera looks down at a pitch, so world z shrinks
    // in the image and the angle is less than π/4 at the centre.
    let eighth = hand_turn(camera, &obs.depth, centre, PI / 4.0).unwrap();
    assert!(eighth < 0.0 && eighth > -PI / 4.0, "{eighth}");
}

#[test]
fn channels_turn_alike() {
    let obs = observation();
    let both = FeatureParams {
        channels: vec![Channel::Saturation, Channel::Depth],
    };
    let perception = Perception::new(obs.width, obs.height, &both).unwrap();
    let view = perception.look(&obs).unwrap();
    let centre = obs.mask_centre().unwrap();
    let actions = [Action::turned(centre, 1.0), Action::turned([20, 30], 2.5)];
    let all: Vec<usize> = (0..2 * NUM_FEATURES).collect();
    let got = perception.describe_at(&view, &actions, &all).unwrap();
    let turns = view.turns(&actions).unwrap();
    let local: Vec<usize> = (0..NUM_FEATURES).collect();
    for (c, channel) in [Channel::Saturation, Channel::Depth]
        .into_iter()
        .enumerate()
    {
        let image = view.image(channel).unwrap();
        let want = perception
            .bank()
            .turned_descriptors(image, &turns, &local)
            .unwrap();
        for (a, row) in got.chunks_exact(2 * NUM_FEATURES).enumerate() {
            let part = &row[c * NUM_FEATURES..][..NUM_FEATURES];
            assert_eq!(part, &want[a * NUM_FEATURES..][..NUM_FEATURES]);
        }
    }
    assert!(turns.iter().all(|t| t.angle != 0.0));
}
