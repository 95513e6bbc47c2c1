//! The world's subcommands end to end: objects, render, grasp, truth, and their bad input.

use afford_tests::{afford, afford_bin, afford_ok, refused, stderr, stdout_json};

#[test]
fn objects_lists_the_catalogue() {
    let list = stdout_json(&afford(&["objects", "--json"]));
    let list = list.as_array().unwrap();
    assert_eq!(list.len(), 15);
    assert_eq!(list[0]["name"], "blue_ball");
    assert_eq!(list[0]["set"], "train");
    assert_eq!(list[14]["set"], "test");
    assert!(list.iter().all(|o| o["mass"].as_f64().unwrap() > 0.0));
}

#[test]
fn a_reader_that_closes_standard_output_early_ends_the_command_quietly() {
    // As `afford objects | head -0`: the pipe's reader is gone before the first write.
    let mut child = std::process::Command::new(afford_bin())
        .arg("objects")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(out.stderr.is_empty(), "{}", stderr(&out));
}

/// A full disk under standard output is named as standard output, in one line.
#[test]
fn a_full_standard_output_is_named() {
    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
        return;
    };
    for args in [
        &["objects"][..],
        &["objects", "--json"],
        &["features", "--list"],
    ] {
        let out = std::process::Command::new(afford_bin())
            .args(args)
            .stdout(full.try_clone().unwrap())
            .output()
            .unwrap();
        afford_tests::assert_refusal(
            &out,
            &["standard output: cannot write", "No space left on device"],
            &format!("{args:?}"),
        );
    }
}

#[test]
fn render_grasp_and_truth_show_the_same_scene() {
    let dir = tempfile::tempdir().unwrap();
    let rgb = dir.path().join("ball.png");
    let mask = dir.path().join("mask.png");
    let camera = dir.path().join("camera.json");
    afford_ok(&[
        "render",
        "--object",
        "ball",
        "--seed",
        "3",
        "--out",
        rgb.to_str().unwrap(),
        "--mask",
        mask.to_str().unwrap(),
        "--camera",
        camera.to_str().unwrap(),
    ]);
    let mask_img = image::open(&mask).unwrap().to_luma8();
    assert_eq!(mask_img.dimensions(), (160, 120));
    let (mut su, mut sv, mut n) = (0u64, 0u64, 0u64);
    for (u, v, p) in mask_img.enumerate_pixels() {
        if p.0[0] == 255 {
            su += u as u64;
            sv += v as u64;
            n += 1;
        }
    }
    assert!(n > 100);
    let pixel = format!("{},{}", su / n, sv / n);
    let cam: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&camera).unwrap()).unwrap();
    assert_eq!(cam["width"], 160);
    let grasp = |extra: &[&str]| {
        let mut args = vec![
            "grasp", "--object", "ball", "--seed", "3", "--pixel", &pixel,
        ];
        args.extend_from_slice(extra);
        stdout_json(&afford(&args))
    };
    let a = grasp(&[]);
    assert_eq!(a, grasp(&[]), "the seed fixes the control noise");
    assert_eq!(a["success"], true, "{a}");
    assert_eq!(a["reason"], "success");
    assert!(a["lift"].as_f64().unwrap() > 0.1);
    assert!(a["steps"].as_u64().unwrap() > 0);
    let frames = dir.path().join("frames");
    let b = grasp(&["--frames", frames.to_str().unwrap()]);
    assert_eq!(b["success"], a["success"]);
    let written = std::fs::read_dir(&frames).unwrap().count();
    assert_eq!(written as u64, b["frames"].as_u64().unwrap());
    assert!(written > 10);
    let t = stdout_json(&afford(&[
        "truth",
        "--object",
        "ball",
        "--seed",
        "3",
        "--pixel",
        &pixel,
        "--samples",
        "16",
    ]));
    assert_eq!(t["samples"], 16);
    assert!(t["p"].as_f64().unwrap() > 0.5, "{t}");
    let map = dir.path().join("map.png");
    afford_ok(&[
        "truth",
        "--object",
        "ball",
        "--seed",
        "3",
        "--map",
        map.to_str().unwrap(),
        "--stride",
        "20",
        "--samples",
        "4",
    ]);
    assert_eq!(
        image::open(&map).unwrap().to_rgb8().dimensions(),
        (160, 120)
    );
    let (shape, p) = afford_experiments::io::npy::read(&map.with_extension("npy")).unwrap();
    assert_eq!(shape, vec![6, 8]);
    assert!(p.iter().all(|x| (0.0..=1.0).contains(x)));
}

#[test]
fn bad_input_is_one_line_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let out = out.to_str().unwrap();
    refused(
        &["render", "--object", "teapot", "--out", out],
        &["salt_shaker"],
    );
    refused(
        &["grasp", "--object", "ball", "--pixel", "160,3"],
        &["160x120"],
    );
    refused(
        &[
            "grasp", "--object", "ball", "--pixel", "3,3", "--noise", "-0.1",
        ],
        &["--noise"],
    );
    refused(
        &["render", "--object", "ball", "--size", "0x10", "--out", out],
        &["1x1"],
    );
    let config = dir.path().join("ENV.toml");
    for (text, needles) in [
        ("[hand]\nclosing_force = 0.0\n", &["hand.closing_force"][..]),
        ("noise = 0.01\nfingers = 5\n", &["ENV.toml:2:"]),
        // Lower bounds a real hand can have, not (0, max]; values printed compactly.
        (
            "[hand]\nclosing_force = 1e-300\n",
            &["hand.closing_force = 1e-300", "[0.001, 1000] newtons"],
        ),
        (
            "[hand]\nopening = 1e-300\n",
            &["hand.opening = 1e-300", "[0.005, 0.5] metres"],
        ),
        (
            "[hand]\nfinger_thickness = 1e-300\n",
            &["hand.finger_thickness", "[0.001, 0.1] metres"],
        ),
        (
            "[hand]\nclosing_speed = 1e-300\n",
            &["hand.closing_speed", "[0.001, 5] m/s"],
        ),
        (
            "[hand]\nfinger_mass = 1e-300\n",
            &["hand.finger_mass", "[0.001, 10] kilograms"],
        ),
        (
            "[hand]\nclosing_force = 1e300\n",
            &["hand.closing_force = 1e300:"],
        ),
        ("lift_height = 1e-300\n", &["lift_height = 1e-300"]),
        ("[camera]\ndistance = 1e-300\n", &["camera.distance"]),
    ] {
        std::fs::write(&config, text).unwrap();
        let config = config.to_str().unwrap();
        let line = refused(
            &[
                "render", "--object", "ball", "--config", config, "--out", out,
            ],
            needles,
        );
        let longest_number = line
            .split(|c: char| !c.is_ascii_digit())
            .map(str::len)
            .max()
            .unwrap_or(0);
        assert!(longest_number < 20, "{text}: not compact: {line}");
    }
    assert!(
        !std::path::Path::new(out).exists(),
        "no output file on error"
    );
}
