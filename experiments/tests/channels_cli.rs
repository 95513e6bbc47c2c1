//! Descriptor channels on the command line: `afford features --channels` on a rendered scene
//! with its depth and camera, and the channel lists of the compare and reproduce configs.

use afford_experiments::io::npy;
use afford_tests::{afford_ok, arg, refused, write_file};
use std::path::{Path, PathBuf};

/// Renders the ball's scene 3 into `dir`: RGB, depth and camera.
fn render(dir: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let (rgb, depth, camera) = (dir.join("rgb.png"), dir.join("d.npy"), dir.join("c.json"));
    afford_ok(&[
        "render",
        "--object",
        "ball",
        "--seed",
        "3",
        "--out",
        arg(&rgb),
        "--depth",
        arg(&depth),
        "--camera",
        arg(&camera),
    ]);
    (rgb, depth, camera)
}

/// `afford features` on the rendered image with its depth and camera, and `extra` arguments.
fn features_with_depth((rgb, depth, camera): (&Path, &Path, &Path), extra: &[&str]) {
    let mut args = vec![
        "features",
        "--image",
        arg(rgb),
        "--depth",
        arg(depth),
        "--camera",
        arg(camera),
    ];
    args.extend_from_slice(extra);
    afford_ok(&args);
}

#[test]
fn depth_maps_follow_the_saturation_maps() {
    let dir = tempfile::tempdir().unwrap();
    let (rgb, depth, camera) = render(dir.path());
    let (alone, both) = (dir.path().join("s.npy"), dir.path().join("sd.npy"));
    afford_ok(&["features", "--image", arg(&rgb), "--out", arg(&alone)]);
    features_with_depth(
        (&rgb, &depth, &camera),
        &["--channels", "saturation,depth", "--out", arg(&both)],
    );
    let (shape_s, maps_s) = npy::read(&alone).unwrap();
    let (shape, maps) = npy::read(&both).unwrap();
    assert_eq!(shape_s, [151, 120, 160]);
    assert_eq!(shape, [302, 120, 160]);
    assert_eq!(
        &maps[..maps_s.len()],
        &maps_s[..],
        "saturation first, unchanged"
    );
    // gauss_s0 of the height map: metres above the table, well below the camera.
    let heights = &maps[151 * 120 * 160..152 * 120 * 160];
    let top = heights.iter().copied().fold(0.0f32, f32::max);
    assert!(top > 0.01 && top < 0.5, "{top}");

    let pixels = write_file(dir.path(), "p.csv", "u,v\n80,60\n3,4\n");
    let csv = dir.path().join("f.csv");
    features_with_depth(
        (&rgb, &depth, &camera),
        &[
            "--channels",
            "depth",
            "--pixels",
            arg(&pixels),
            "--out",
            arg(&csv),
        ],
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert_eq!(header.len(), 2 + 151);
    assert_eq!(header[2], "depth/gauss_s0");
    assert!(header.contains(&"depth/log_s3"));
}

#[test]
fn bad_channel_input_is_refused_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let (rgb, depth, camera) = render(dir.path());
    let out = dir.path().join("out.npy");
    let refuse = |extra: &[&str], needles: &[&str]| {
        let mut args = vec!["features", "--image", arg(&rgb), "--out", arg(&out)];
        args.extend_from_slice(extra);
        refused(&args, needles);
    };
    refuse(&["--channels", "saturation,dpth"], &["--channels", "dpth"]);
    refuse(&["--channels", "depth,depth"], &["--channels", "twice"]);
    refuse(&["--channels", "depth"], &["--depth", "--camera"]);
    let small = dir.path().join("small.npy");
    npy::write(&small, &[10, 10], &[1.0; 100]).unwrap();
    let small_args = [
        "--channels",
        "depth",
        "--depth",
        arg(&small),
        "--camera",
        arg(&camera),
    ];
    refuse(&small_args, &["small.npy", "shape"]);
    let not_json = write_file(dir.path(), "cam.json", "{\"fx\": 1");
    let bad_camera = [
        "--channels",
        "depth",
        "--depth",
        arg(&depth),
        "--camera",
        arg(&not_json),
    ];
    refuse(&bad_camera, &["cam.json"]);
    // A depth is metres along the optical axis: a negative one (or NaN) is refused, naming
    // the file and the pixel; +inf (a miss) is not.
    let (shape, mut values) = npy::read(&depth).unwrap();
    values[3 * shape[1] + 7] = -5.0;
    let negative = dir.path().join("negative.npy");
    npy::write(&negative, &shape, &values).unwrap();
    let negative_args = [
        "--channels",
        "depth",
        "--depth",
        arg(&negative),
        "--camera",
        arg(&camera),
    ];
    refuse(&negative_args, &["negative.npy", "[7, 3]", "-5"]);
    values[3 * shape[1] + 7] = f32::NAN;
    npy::write(&negative, &shape, &values).unwrap();
    refuse(&negative_args, &["negative.npy", "[7, 3]", "NaN"]);
    assert!(!out.exists());

    let compare = write_file(
        dir.path(),
        "c.toml",
        "seeds = 1\n[explore.features]\nchannels = [\"saturation\", \"dpth\"]\n",
    );
    let folder = dir.path().join("cmp");
    refused(
        &["compare", "--config", arg(&compare), "--out", arg(&folder)],
        &["c.toml:3:", "channels", "dpth"],
    );
    let twice = write_file(
        dir.path(),
        "t.toml",
        "[explore.features]\nchannels = [\"depth\", \"depth\"]\n",
    );
    refused(
        &["compare", "--config", arg(&twice), "--out", arg(&folder)],
        &["t.toml:2:", "explore.features.channels", "twice"],
    );
    let reproduce = write_file(dir.path(), "r.toml", "[features]\nchannels = [\"hue\"]\n");
    refused(
        &[
            "reproduce",
            "--config",
            arg(&reproduce),
            "--out",
            arg(&folder),
        ],
        &["r.toml:2:", "channels", "hue"],
    );
    assert!(!folder.exists());
}

#[test]
fn a_depth_model_records_its_channels_and_maps_with_depth() {
    let dir = tempfile::tempdir().unwrap();
    let (rgb, depth, camera) = render(dir.path());
    let config = write_file(
        dir.path(),
        "e.toml",
        "[strategy]\nname = \"random\"\n[features]\nchannels = [\"saturation\", \"depth\"]\n",
    );
    let run = dir.path().join("run");
    afford_ok(&[
        "explore",
        "--config",
        arg(&config),
        "--trials",
        "3",
        "--quiet",
        "--out",
        arg(&run),
    ]);
    let model_file = run.join("model.json");
    let model: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model_file).unwrap()).unwrap();
    assert_eq!(
        model["channels"],
        serde_json::json!(["saturation", "depth"])
    );

    let maps = dir.path().join("maps");
    let map = [
        "map",
        "--model",
        arg(&model_file),
        "--image",
        arg(&rgb),
        "--out",
        arg(&maps),
    ];
    refused(&map, &["model.json", "depth", "--depth", "--camera"]);
    assert!(!maps.exists());
    let with_depth = ["--depth", arg(&depth), "--camera", arg(&camera)];
    afford_ok(&[&map[..], &with_depth[..]].concat());
    let (shape, _) = npy::read(&maps.join("probability.npy")).unwrap();
    assert_eq!(shape, [120, 160]);

    // Scored on saturation batteries, the model is refused by its channels, before any build.
    refused(
        &[
            "eval",
            "--model",
            arg(&model_file),
            "--cache",
            arg(dir.path()),
        ],
        &["model.json", "channels saturation,depth", "saturation"],
    );
}
