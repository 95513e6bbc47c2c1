//! Domain randomisation: off by default (the default world is untouched), fixed by the seed,
//! recorded in the info, inside its ranges, and felt by the camera and by the physics.

mod common;

use afford_env::{Action, EnvConfig, GraspEnv, Observation, RandomizeConfig};
use common::{centre_successes, env_with, saturation};

/// Every range of `[randomize]`.
fn everything() -> RandomizeConfig {
    RandomizeConfig {
        hue_shift_deg: Some([-40.0, 40.0]),
        saturation_scale: Some([0.5, 1.5]),
        table_colour: Some([[90.0, 90.0, 90.0], [200.0, 180.0, 160.0]]),
        friction_scale: Some([0.8, 1.2]),
        mass_scale: Some([0.5, 2.0]),
        scale: Some([0.85, 1.15]),
        light_azimuth_deg: Some([-60.0, 60.0]),
        light_elevation_deg: Some([40.0, 80.0]),
        camera_distance: Some([0.55, 0.65]),
        camera_pitch_deg: Some([40.0, 50.0]),
        depth_noise: Some([0.0, 0.002]),
    }
}

fn randomised(object: &str, randomize: RandomizeConfig) -> GraspEnv {
    env_with(
        object,
        EnvConfig {
            randomize,
            ..EnvConfig::default()
        },
    )
}

fn bytes(obs: &Observation) -> (Vec<u8>, Vec<u8>, Vec<u32>) {
    (
        obs.rgb.clone(),
        obs.mask.clone(),
        obs.depth.iter().map(|d| d.to_bits()).collect(),
    )
}

#[test]
fn off_by_default_and_then_absent_from_the_info_and_the_written_config() {
    let config = EnvConfig::default();
    assert!(config.randomize.is_off());
    let text = toml::to_string(&config).unwrap();
    assert!(!text.contains("randomize"), "{text}");
    let mut env = GraspEnv::new(config).unwrap();
    let (_, info) = env.reset(Some(3));
    assert_eq!(info.randomization, None);
    assert!(
        !serde_json::to_string(&info)
            .unwrap()
            .contains("randomization")
    );
    // An empty table is off too.
    let empty: EnvConfig = toml::from_str("[randomize]\n").unwrap();
    assert!(empty.randomize.is_off());
}

#[test]
fn the_same_seed_gives_the_same_bytes_and_other_seeds_other_values_in_range() {
    let mut a = randomised("mug", everything());
    let mut b = randomised("mug", everything());
    let mut seen = Vec::new();
    for seed in 0..8 {
        let (obs, info) = a.reset(Some(seed));
        let first = (bytes(obs), info.clone());
        let (obs, again) = b.reset(Some(seed));
        assert_eq!((bytes(obs), again), first, "seed {seed}");
        let r = info.randomization.expect("recorded");
        let inside = |x: Option<f64>, [lo, hi]: [f64; 2]| (lo..=hi).contains(&x.unwrap());
        let c = everything();
        assert!(inside(r.hue_shift_deg, c.hue_shift_deg.unwrap()));
        assert!(inside(r.saturation_scale, c.saturation_scale.unwrap()));
        assert!(inside(r.friction_scale, c.friction_scale.unwrap()));
        assert!(inside(r.mass_scale, c.mass_scale.unwrap()));
        assert!(inside(r.scale, c.scale.unwrap()));
        assert!(inside(r.light_azimuth_deg, c.light_azimuth_deg.unwrap()));
        assert!(inside(
            r.light_elevation_deg,
            c.light_elevation_deg.unwrap()
        ));
        assert!(inside(r.camera_distance, c.camera_distance.unwrap()));
        assert!(inside(r.camera_pitch_deg, c.camera_pitch_deg.unwrap()));
        assert!(inside(r.depth_noise, c.depth_noise.unwrap()));
        let [red, green, blue] = r.table_colour.unwrap();
        assert!((90..=200).contains(&red) && (90..=180).contains(&green));
        assert!((90..=160).contains(&blue));
        seen.push(r);
    }
    seen.dedup();
    assert_eq!(seen.len(), 8, "every seed draws other values");
}

#[test]
fn the_scene_draw_itself_is_kept_so_only_the_randomised_quantities_change() {
    let table_only = RandomizeConfig {
        table_colour: Some([[150.0; 3], [150.0; 3]]),
        ..Default::default()
    };
    // A table of the default grey drawn by randomisation renders the default scene, byte
    // for byte: object, pose, camera and light are drawn as before.
    let mut plain = env_with("mug", EnvConfig::default());
    let mut grey = randomised("mug", table_only);
    for seed in [0, 5, 9] {
        let expected = bytes(plain.reset(Some(seed)).0);
        assert_eq!(bytes(grey.reset(Some(seed)).0), expected, "seed {seed}");
    }
    let green = RandomizeConfig {
        table_colour: Some([[40.0, 160.0, 40.0], [40.0, 160.0, 40.0]]),
        ..Default::default()
    };
    let mut env = randomised("mug", green);
    let (obs, _) = env.reset(Some(0));
    // The bottom-left corner is table: now saturated green, not grey.
    let corner = 3 * ((obs.height - 3) * obs.width + 2) as usize;
    let pixel = &obs.rgb[corner..corner + 3];
    assert!(pixel[1] > pixel[0] && saturation(pixel) > 0.5, "{pixel:?}");
}

#[test]
fn scale_and_depth_noise_reach_the_camera() {
    let pixels = |randomize: RandomizeConfig| {
        let mut env = randomised("pink_box", randomize);
        let (obs, _) = env.reset(Some(4));
        obs.mask.iter().filter(|m| **m != 0).count() as f64
    };
    let fixed = |s: f64| RandomizeConfig {
        scale: Some([s, s]),
        ..Default::default()
    };
    let (small, one, large) = (pixels(fixed(0.8)), pixels(fixed(1.0)), pixels(fixed(1.25)));
    assert!(
        small < 0.8 * one && large > 1.3 * one,
        "{small} {one} {large}"
    );
    let noisy = RandomizeConfig {
        depth_noise: Some([0.01, 0.01]),
        ..Default::default()
    };
    let mut plain = env_with("pink_box", EnvConfig::default());
    let mut env = randomised("pink_box", noisy);
    let (clean, _) = plain.reset(Some(4));
    let clean = clean.clone();
    let (obs, _) = env.reset(Some(4));
    assert_eq!((&obs.rgb, &obs.mask), (&clean.rgb, &clean.mask));
    let diffs: Vec<f64> = obs
        .depth
        .iter()
        .zip(&clean.depth)
        .filter(|(_, c)| c.is_finite())
        .map(|(d, c)| (d - c) as f64)
        .collect();
    let sd = (diffs.iter().map(|d| d * d).sum::<f64>() / diffs.len() as f64).sqrt();
    assert!((0.009..0.011).contains(&sd), "depth noise sd {sd}");
}

#[test]
fn friction_and_mass_reach_the_physics_and_the_truth() {
    let slippery = RandomizeConfig {
        friction_scale: Some([0.0, 0.0]),
        ..Default::default()
    };
    let mut ball = env_with("ball", EnvConfig::default());
    assert!(centre_successes(&mut ball, 6) >= 5);
    let mut env = randomised("ball", slippery);
    assert_eq!(
        centre_successes(&mut env, 6),
        0,
        "a frictionless ball slips"
    );
    let (obs, _) = env.reset(Some(1));
    let pixel = obs.mask_centre().unwrap();
    assert_eq!(env.success_probability(pixel, 8, 0).unwrap().p, 0.0);
    // The mug (0.33 kg) is held at the centre of its mask in most scenes; ten times as heavy,
    // its weight beats the fingers' friction.
    let heavy = RandomizeConfig {
        mass_scale: Some([10.0, 10.0]),
        ..Default::default()
    };
    let mut mug = env_with("mug", EnvConfig::default());
    assert!(centre_successes(&mut mug, 8) >= 5);
    let mut env = randomised("mug", heavy);
    assert_eq!(
        centre_successes(&mut env, 8),
        0,
        "a ten-fold mug is too heavy"
    );
    let (obs, _) = env.reset(Some(2));
    let pixel = obs.mask_centre().unwrap();
    let step = env.step(&Action::at(pixel)).unwrap();
    assert_eq!(step.info.randomization.unwrap().mass_scale, Some(10.0));
}

#[test]
fn bad_ranges_are_refused_naming_the_key() {
    for (text, key) in [
        ("[randomize]\nscale = [1.2, 0.8]\n", "randomize.scale"),
        (
            "[randomize]\nmass_scale = [0.0, 2.0]\n",
            "randomize.mass_scale",
        ),
        (
            "[randomize]\ndepth_noise = [0.0, 1.0]\n",
            "randomize.depth_noise",
        ),
    ] {
        let config: EnvConfig = toml::from_str(text).unwrap();
        let err = config.validate().unwrap_err().to_string();
        assert!(err.contains(key), "{err}");
    }
    let err = toml::from_str::<EnvConfig>("[randomize]\nhue = [0.0, 1.0]\n").unwrap_err();
    assert!(err.to_string().contains("hue"), "{err}");
}
