//! The hand's yaw on the command line: `grasp --yaw`, `truth --yaw` (at a pixel and for maps),
//! degrees in, radians out, yaw 0 keeping the old bytes, and a bad yaw refused.

use afford_tests::{afford, afford_ok, arg, refused, stdout_json};

/// The bat of scene 3 lies along world x under pixel 80,60: the unturned hand is blocked by
/// its length, the hand turned a quarter closes across it.
const BAT: [&str; 6] = ["--object", "bat", "--seed", "3", "--pixel", "80,60"];

fn with<'a>(command: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![command];
    args.extend_from_slice(&BAT);
    args.extend_from_slice(extra);
    args
}

#[test]
fn grasp_turns_the_hand_by_the_yaw_in_degrees() {
    let unturned = afford_ok(&with("grasp", &[]));
    assert_eq!(
        unturned.stdout,
        afford_ok(&with("grasp", &["--yaw", "0"])).stdout,
        "yaw 0 keeps the bytes"
    );
    let unturned = stdout_json(&unturned);
    assert!(unturned.get("yaw").is_none(), "{unturned}");
    assert_eq!(unturned["success"], false, "{unturned}");
    let turned = stdout_json(&afford(&with("grasp", &["--yaw", "90"])));
    assert_eq!(turned["success"], true, "{turned}");
    assert_eq!(
        turned["yaw"],
        std::f64::consts::FRAC_PI_2,
        "radians in the JSON"
    );
}

#[test]
fn grasp_frames_show_the_turned_hand() {
    let dir = tempfile::tempdir().unwrap();
    let frames_at = |yaw: &str| {
        let folder = dir.path().join(format!("yaw{yaw}"));
        afford_ok(&with("grasp", &["--yaw", yaw, "--frames", arg(&folder)]));
        std::fs::read(folder.join("frame_0000.png")).unwrap()
    };
    assert_ne!(frames_at("0"), frames_at("90"));
}

#[test]
fn truth_turns_the_hand_at_a_pixel_and_over_a_map() {
    let truth = |yaw: &str| {
        stdout_json(&afford(&with("truth", &["--samples", "8", "--yaw", yaw])))["p"]
            .as_f64()
            .unwrap()
    };
    assert_eq!(truth("0"), 0.0);
    assert!(truth("90") >= 0.5, "{}", truth("90"));
    // The turned hand's yaw is echoed (radians), the unturned hand's left out as by `grasp`.
    let echoed =
        |yaw: &str| stdout_json(&afford(&with("truth", &["--samples", "2", "--yaw", yaw])));
    assert_eq!(echoed("90")["yaw"], std::f64::consts::FRAC_PI_2);
    assert!(echoed("0").get("yaw").is_none());
    let dir = tempfile::tempdir().unwrap();
    let map_at = |yaw: &str| {
        let map = dir.path().join(format!("map{yaw}.png"));
        afford_ok(&[
            "truth",
            "--object",
            "bat",
            "--seed",
            "3",
            "--map",
            arg(&map),
            "--stride",
            "20",
            "--samples",
            "2",
            "--yaw",
            yaw,
        ]);
        afford_experiments::io::npy::read(&map.with_extension("npy")).unwrap()
    };
    let (shape, unturned) = map_at("0");
    let (turned_shape, turned) = map_at("90");
    assert_eq!(shape, turned_shape);
    assert_ne!(unturned, turned);
}

#[test]
fn a_bad_yaw_is_one_line_naming_it_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let frames = dir.path().join("frames");
    let map = dir.path().join("map.png");
    for (yaw, named) in [("nan", "NaN"), ("inf", "inf"), ("-5", "-5"), ("180", "180")] {
        let flag = format!("--yaw={yaw}");
        refused(
            &with("grasp", &[&flag, "--frames", arg(&frames)]),
            &[&format!("--yaw {named}")],
        );
        refused(&with("truth", &[&flag]), &[&format!("--yaw {named}")]);
        refused(
            &["truth", "--object", "bat", "--map", arg(&map), &flag],
            &[&format!("--yaw {named}")],
        );
    }
    assert!(!frames.exists() && !map.exists(), "nothing written");
}
