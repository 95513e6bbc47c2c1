//! End to end: entries of a comparison that override `[explore]` keys (variants) change the world they claim to change, are scored on batteries of their own world, and refuse bad overrides.

use std::path::Path;

use afford_tests::{afford_ok, arg, refused, write_file};

/// The same strategy with a narrow and a wide hand, 1 seed × 4 trials, one tiny battery.
const HANDS: &str = r#"
seeds = 1
trials = 4
checkpoints = [0, 4]

[[strategies]]
name = "narrow"
kind = "random"
explore.env.hand.opening = 0.09

[[strategies]]
name = "wide"
kind = "random"
explore.env.hand.opening = 0.16

[[battery]]
name = "novel"
objects = ["tea_box_1"]
poses = 1
candidates_per_scene = 3
truth_samples = 2

[analysis]
baseline = "narrow"
bootstrap_resamples = 50
"#;

/// The `[env]` table of a run folder's `config.toml`, as an ENV.toml of its own.
fn env_of_run(run: &Path, out: &Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(run.join("config.toml")).unwrap();
    let config: toml::Table = toml::from_str(&text).unwrap();
    let env = config["env"].as_table().unwrap();
    let path = out.join(format!(
        "{}.toml",
        run.file_name().unwrap().to_string_lossy()
    ));
    std::fs::write(&path, toml::to_string(env).unwrap()).unwrap();
    path
}

/// Columns spanned by the pixels where the first frame of a grasp (hand drawn, still open)
/// differs from the scene rendered without the hand.
fn hand_span(env: &Path, dir: &Path) -> u32 {
    let (render, frames) = (dir.join("scene.png"), dir.join("frames"));
    let scene = ["--config", arg(env), "--object", "pink_box", "--seed", "3"];
    afford_ok(&[&["render"], &scene[..], &["--out", arg(&render)]].concat());
    afford_ok(
        &[
            &["grasp"],
            &scene[..],
            &["--pixel", "80,60", "--frames", arg(&frames)],
        ]
        .concat(),
    );
    let scene = image::open(&render).unwrap().to_rgb8();
    let frame = image::open(frames.join("frame_0000.png"))
        .unwrap()
        .to_rgb8();
    let columns: Vec<u32> = frame
        .enumerate_pixels()
        .filter(|(u, v, p)| scene.get_pixel(*u, *v) != *p)
        .map(|(u, _, _)| u)
        .collect();
    columns.iter().max().unwrap() - columns.iter().min().unwrap()
}

#[test]
fn a_wider_hand_variant_opens_wider_and_is_scored_in_its_own_world() {
    let dir = tempfile::tempdir().unwrap();
    let config = write_file(dir.path(), "hands.toml", HANDS);
    let out = dir.path().join("cmp");
    let cache = dir.path().join("cache");
    afford_ok(&[
        "compare",
        "--config",
        arg(&config),
        "--out",
        arg(&out),
        "--cache",
        arg(&cache),
    ]);
    // Each entry's battery was built in its own world: two cache files, named entries.
    let batteries: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("battery.json")).unwrap()).unwrap();
    let batteries = batteries.as_array().unwrap();
    assert_eq!(batteries.len(), 2);
    assert_eq!(batteries[0]["entries"], serde_json::json!(["narrow"]));
    assert_eq!(batteries[1]["entries"], serde_json::json!(["wide"]));
    assert_ne!(batteries[0]["key"], batteries[1]["key"]);
    // Two battery files, and beside each battery its ceiling.
    let cached = |prefix: &str| {
        std::fs::read_dir(&cache)
            .unwrap()
            .filter(|e| {
                let name = e.as_ref().unwrap().file_name();
                name.to_string_lossy().starts_with(prefix)
            })
            .count()
    };
    assert_eq!((cached("battery-"), cached("ceiling-")), (2, 2));
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(
        summary.contains("Built in the world of `wide`"),
        "{summary}"
    );
    // The runs' own configurations hold the hands, and the wide hand draws wider.
    let span = |entry: &str| {
        let run = out.join("runs").join(format!("{entry}__0"));
        let env = env_of_run(&run, dir.path());
        let work = dir.path().join(entry);
        std::fs::create_dir(&work).unwrap();
        hand_span(&env, &work)
    };
    let (narrow, wide) = (span("narrow"), span("wide"));
    assert!(wide > narrow + 5, "hand spans {narrow} and {wide} columns");
}

#[test]
fn bad_overrides_are_refused_with_file_line_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "explore.env.hand.opening = \"wide\"",
            "strategies[1].explore.env.hand.opening",
        ),
        (
            "explore.env.hand.widht = 0.2",
            "strategies[1].explore.env.hand",
        ),
        (
            "explore.learner.restarts = -1",
            "strategies[1].explore.learner.restarts",
        ),
        (
            "explore.env.noise = -0.01",
            "strategies[1].explore.env.noise",
        ),
    ];
    for (i, (line, key)) in cases.into_iter().enumerate() {
        let text = HANDS.replace("explore.env.hand.opening = 0.16", line);
        let config = write_file(dir.path(), &format!("bad{i}.toml"), &text);
        let out = dir.path().join(format!("out{i}"));
        let located = format!("{}:14: {key}", config.display());
        refused(
            &["compare", "--config", arg(&config), "--out", arg(&out)],
            &[&located],
        );
        assert!(!out.exists(), "{line}: {} was written", out.display());
    }
}
