//! `afford session new | ask | tell` end to end on a rendered image: the printed grasp, the
//! folder it keeps, and each bad input refused in one line with exit code 2 and the folder
//! unchanged.

use std::collections::BTreeMap;
use std::path::Path;

use afford_tests::{afford_ok, arg, refused, stdout_json};

/// Every file under `dir` but the lock (which a refused command takes and gives back), with
/// its bytes.
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut files = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            let name = path.strip_prefix(dir).unwrap().display().to_string();
            if path.is_dir() {
                stack.push(path);
            } else if name != ".lock" {
                files.insert(name, std::fs::read(&path).unwrap());
            }
        }
    }
    files
}

/// Runs `args`, which must be refused naming `needles`, and checks the folder is unchanged.
fn refused_unchanged(dir: &Path, args: &[&str], needles: &[&str]) {
    let before = snapshot(dir);
    refused(args, needles);
    assert!(before == snapshot(dir), "{args:?} changed the folder");
}

#[test]
fn a_session_asks_and_tells_through_the_command_line_and_refuses_bad_input() {
    let root = tempfile::tempdir().unwrap();
    let scene = root.path().join("scene");
    std::fs::create_dir_all(&scene).unwrap();
    let (rgb, depth, camera) = (
        scene.join("rgb.png"),
        scene.join("d.npy"),
        scene.join("c.json"),
    );
    afford_ok(&[
        "render",
        "--object",
        "mug",
        "--out",
        arg(&rgb),
        "--depth",
        arg(&depth),
        "--camera",
        arg(&camera),
    ]);
    let small = scene.join("small.png");
    image::RgbImage::new(100, 80).save(&small).unwrap();
    let out = root.path().join("session");
    let dir = arg(&out);
    let created = stdout_json(&afford_ok(&[
        "session",
        "new",
        "--out",
        dir,
        "--strategy",
        "thompson",
        "--seed",
        "3",
        "--trials",
        "2",
    ]));
    assert_eq!(created["strategy"], "thompson");
    // A batch of grasps is a round of several worlds; a session has one.
    let batched = root.path().join("batched.toml");
    std::fs::write(
        &batched,
        "trials = 4\nbatch = 2\n[strategy]\nname = \"ucb\"\n",
    )
    .unwrap();
    let unbatched = root.path().join("unbatched");
    refused(
        &[
            "session",
            "new",
            "--out",
            arg(&unbatched),
            "--config",
            arg(&batched),
        ],
        &["batch = 2", "one grasp at a time"],
    );
    assert!(!unbatched.exists(), "a refused session leaves no folder");
    // Every option of `afford explore` sets up a session.
    let turning = root.path().join("turning");
    afford_ok(&[
        "session",
        "new",
        "--out",
        arg(&turning),
        "--strategy",
        "ucb",
        "--yaws",
        "2",
        "--model",
        "bayes-logistic",
        "--channels",
        "saturation,depth",
    ]);
    let config = std::fs::read_to_string(turning.join("config.toml")).unwrap();
    for needle in ["yaws = 2", "model = \"bayes-logistic\"", "\"depth\""] {
        assert!(config.contains(needle), "{needle}: {config}");
    }
    assert!(out.join("config.toml").is_file());
    refused_unchanged(
        &out,
        &["session", "tell", "--out", dir, "--success", "1"],
        &["no ask awaits"],
    );
    refused_unchanged(
        &out,
        &[
            "session",
            "ask",
            "--out",
            dir,
            "--image",
            arg(&rgb),
            "--depth",
            arg(&depth),
        ],
        &["--depth needs --camera"],
    );

    let asked = stdout_json(&afford_ok(&[
        "session",
        "ask",
        "--out",
        dir,
        "--image",
        arg(&rgb),
        "--depth",
        arg(&depth),
        "--camera",
        arg(&camera),
    ]));
    for key in ["u", "v", "yaw", "mean", "var"] {
        assert!(asked[key].is_number(), "{key}: {asked}");
    }
    assert!(out.join("pending.json").is_file());
    assert!(out.join("images/000000.png").is_file());
    refused_unchanged(
        &out,
        &["session", "ask", "--out", dir, "--image", arg(&rgb)],
        &["awaits its outcome"],
    );
    for bad in ["2", "yes", "-1"] {
        refused_unchanged(
            &out,
            &["session", "tell", "--out", dir, "--success", bad],
            &["--success", "1", "0"],
        );
    }
    refused_unchanged(
        &out,
        &[
            "session",
            "tell",
            "--out",
            dir,
            "--success",
            "1",
            "--reason",
            "missed",
        ],
        &["contradicts"],
    );
    let told = stdout_json(&afford_ok(&[
        "session",
        "tell",
        "--out",
        dir,
        "--success",
        "0",
        "--reason",
        "slipped",
    ]));
    assert_eq!(
        (told["trial"].as_u64(), told["done"].as_bool()),
        (Some(0), Some(false))
    );
    assert!(!out.join("pending.json").exists());
    for name in ["trials.jsonl", "train.csv", "metrics.csv", "model.json"] {
        assert!(out.join(name).is_file(), "{name}");
    }
    refused_unchanged(
        &out,
        &["session", "ask", "--out", dir, "--image", arg(&small)],
        &["100×80", "160×120"],
    );
    refused_unchanged(
        &out,
        &["session", "tell", "--out", dir, "--success", "1"],
        &["no ask awaits"],
    );
    // The second and last trial: the model is finished and the folder reads as a run's.
    afford_ok(&["session", "ask", "--out", dir, "--image", arg(&rgb)]);
    let told = stdout_json(&afford_ok(&[
        "session",
        "tell",
        "--out",
        dir,
        "--success",
        "1",
    ]));
    assert_eq!(told["done"], true);
    refused_unchanged(
        &out,
        &["session", "ask", "--out", dir, "--image", arg(&rgb)],
        &["all its 2 trials"],
    );
    let model = out.join("model.json");
    let map = root.path().join("map");
    afford_ok(&[
        "map",
        "--model",
        arg(&model),
        "--image",
        arg(&rgb),
        "--out",
        arg(&map),
    ]);
}
