//! The descriptor channels of the perception on a rendered scene: the depth channel is the
//! height map's direct 2-D correlation with the bank's kernels, and saturation alone gives
//! exactly the bank's descriptors of today.

use afford_agent::{Channel, DepthImage, FeatureParams, Perception};
use afford_env::{EnvConfig, GraspEnv, Observation};
use afford_learner::features::{FilterBank, NUM_FEATURES, feature_names, saturation};

fn observation() -> Observation {
    let mut env = GraspEnv::new(EnvConfig::default()).unwrap();
    env.reset(Some(3));
    env.observation().clone()
}

fn both() -> FeatureParams {
    FeatureParams {
        channels: vec![Channel::Saturation, Channel::Depth],
    }
}

/// OpenCV's BORDER_REFLECT_101, repeated until the index falls inside (as the bank's border).
fn reflect(mut p: i64, n: usize) -> usize {
    let n = n as i64;
    while p < 0 || p >= n {
        p = if p < 0 { -p } else { 2 * (n - 1) - p };
    }
    p as usize
}

/// The direct correlation of `img` (`h × w`) with the bank's kernel of `filter` at (u, v).
fn direct_at(bank: &FilterBank, filter: usize, img: &[f32], [u, v]: [u32; 2]) -> f64 {
    let (w, h) = (bank.width(), bank.height());
    let (cols, rows, taps) = bank.kernel_2d(filter).unwrap();
    let (rx, ry) = ((cols / 2) as i64, (rows / 2) as i64);
    let mut total = 0.0;
    for i in 0..rows {
        let y = reflect(i64::from(v) + i as i64 - ry, h);
        for j in 0..cols {
            let x = reflect(i64::from(u) + j as i64 - rx, w);
            total += taps[i * cols + j] * f64::from(img[y * w + x]);
        }
    }
    total
}

#[test]
fn heights_are_zero_on_the_table_and_positive_on_the_object() {
    let obs = observation();
    let perception = Perception::new(obs.width, obs.height, &both()).unwrap();
    let view = perception.look(&obs).unwrap();
    let heights = view.image(Channel::Depth).unwrap();
    let (mut object, mut table) = (0, 0);
    for (i, &z) in heights.iter().enumerate() {
        if !obs.depth[i].is_finite() {
            assert_eq!(z, 0.0, "a miss is at table height");
        } else if obs.mask[i] == 0 {
            assert!(z.abs() < 1e-4, "table pixel {i} at height {z}");
            table += 1;
        } else {
            assert!(z > 0.0 && z < 0.5, "object pixel {i} at height {z}");
            object += 1;
        }
    }
    assert!(
        object > 50 && table > 50,
        "{object} object, {table} table pixels"
    );
}

#[test]
fn depth_descriptors_are_the_direct_correlation_of_the_height_map() {
    let obs = observation();
    let perception = Perception::new(obs.width, obs.height, &both()).unwrap();
    assert_eq!(perception.num_features(), 2 * NUM_FEATURES);
    let view = perception.look(&obs).unwrap();
    let heights = view.image(Channel::Depth).unwrap();
    let centre = obs.mask_centre().unwrap();
    let pixels = [[0, 0], centre, [obs.width - 1, obs.height - 1], [7, 60]];
    let all: Vec<usize> = (0..2 * NUM_FEATURES).collect();
    let desc = perception.describe(&view, &pixels, &all).unwrap();
    let bank = perception.bank();
    for f in 0..NUM_FEATURES {
        for (p, &pixel) in pixels.iter().enumerate() {
            let want = direct_at(bank, f, heights, pixel);
            let got = desc[p * all.len() + NUM_FEATURES + f];
            assert!(
                (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                "depth/{} at {pixel:?}: {got} vs direct {want}",
                feature_names()[f]
            );
        }
    }
    // The maps of each channel follow one another, within the f32 maps' precision.
    let maps = perception.response_maps(&view).unwrap();
    let size = (obs.width * obs.height) as usize;
    assert_eq!(maps.len(), 2 * NUM_FEATURES * size);
    let [u, v] = centre;
    let at = v as usize * obs.width as usize + u as usize;
    for f in 0..2 * NUM_FEATURES {
        let exact = desc[all.len() + f];
        assert!((f64::from(maps[f * size + at]) - exact).abs() <= 1e-5 * exact.abs().max(1.0));
    }
}

#[test]
fn saturation_alone_gives_todays_descriptors_and_names() {
    let obs = observation();
    let alone = Perception::new(obs.width, obs.height, &FeatureParams::default()).unwrap();
    let view = alone.look(&obs).unwrap();
    let (w, h) = (obs.width as usize, obs.height as usize);
    let bank = FilterBank::new(w, h).unwrap();
    let sat = saturation(&obs.rgb, w, h).unwrap();
    let pixels = [[10, 10], obs.mask_centre().unwrap(), [100, 70]];
    let all: Vec<usize> = (0..NUM_FEATURES).collect();
    let today = bank.descriptors(&sat, &pixels, &all).unwrap();
    assert_eq!(alone.describe(&view, &pixels, &all).unwrap(), today);
    assert_eq!(
        alone.response_maps(&view).unwrap(),
        bank.response_maps(&sat).unwrap()
    );
    assert_eq!(alone.feature_names(), feature_names());
    // With depth after it, the saturation columns are the same numbers, and a subset in any
    // order reads the full descriptor's columns.
    let two = Perception::new(obs.width, obs.height, &both()).unwrap();
    let view2 = two.look(&obs).unwrap();
    let full = two
        .describe(&view2, &pixels, &(0..2 * NUM_FEATURES).collect::<Vec<_>>())
        .unwrap();
    let subset = [160, 3, 301, 3, 150];
    let part = two.describe(&view2, &pixels, &subset).unwrap();
    for p in 0..pixels.len() {
        assert_eq!(
            &full[p * 2 * NUM_FEATURES..p * 2 * NUM_FEATURES + NUM_FEATURES],
            &today[p * NUM_FEATURES..(p + 1) * NUM_FEATURES]
        );
        for (i, &f) in subset.iter().enumerate() {
            assert_eq!(part[p * subset.len() + i], full[p * 2 * NUM_FEATURES + f]);
        }
    }
    let names = two.feature_names();
    assert_eq!(names.len(), 2 * NUM_FEATURES);
    assert_eq!(names[0], "saturation/gauss_s0");
    assert_eq!(names[NUM_FEATURES + 150], "depth/laplace_2");
    assert!(two.describe(&view2, &pixels, &[302]).is_err());
}

#[test]
fn channel_lists_are_checked_and_depth_needs_a_depth_image() {
    assert_eq!(
        FeatureParams::from_list("saturation").unwrap(),
        FeatureParams::default()
    );
    assert_eq!(
        FeatureParams::from_list("saturation, depth").unwrap(),
        both()
    );
    let unknown = FeatureParams::from_list("saturation,dpth")
        .unwrap_err()
        .to_string();
    assert!(
        unknown.contains("dpth") && unknown.contains("depth"),
        "{unknown}"
    );
    assert!(FeatureParams::from_list("depth,depth").is_err());
    assert!(FeatureParams { channels: vec![] }.check().is_err());
    let toml_error = toml::from_str::<FeatureParams>("channels = [\"saturation\", \"hue\"]")
        .unwrap_err()
        .to_string();
    assert!(
        toml_error.contains("channels") && toml_error.contains("hue"),
        "{toml_error}"
    );

    let obs = observation();
    let depth_only = FeatureParams {
        channels: vec![Channel::Depth],
    };
    let perception = Perception::new(obs.width, obs.height, &depth_only).unwrap();
    assert!(perception.look_at(&obs.rgb, None).is_err());
    let short = DepthImage {
        depth: &obs.depth[1..],
        camera: &obs.camera,
    };
    assert!(perception.look_at(&obs.rgb, Some(short)).is_err());
    let view = perception
        .look_at(
            &obs.rgb,
            Some(DepthImage {
                depth: &obs.depth,
                camera: &obs.camera,
            }),
        )
        .unwrap();
    assert_eq!(perception.feature_names()[3], "depth/gauss_s3");
    assert_eq!(
        view.image(Channel::Saturation).unwrap().len(),
        obs.rgb.len() / 3
    );
}
