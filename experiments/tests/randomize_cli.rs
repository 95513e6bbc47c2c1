//! Domain randomisation end to end: an explorer's `[env.randomize]` recorded per trial in
//! `trials.jsonl` and fixed by the seed, `render --config` honouring an ENV.toml's
//! `[randomize]`, and a comparison's batteries built in the randomised world.

use afford_tests::{afford_ok, arg, refused, write_file};

const RANDOMIZE: &str = "hue_shift_deg = [-30.0, 30.0]\nscale = [0.9, 1.1]\n\
                         table_colour = [[100.0, 100.0, 100.0], [200.0, 200.0, 200.0]]\n";

#[test]
fn an_explorer_records_what_each_scene_drew_and_the_seed_fixes_it() {
    let dir = tempfile::tempdir().unwrap();
    let config = write_file(
        dir.path(),
        "explore.toml",
        &format!("trials = 3\n[strategy]\nname = \"random\"\n[env.randomize]\n{RANDOMIZE}"),
    );
    let run = |name: &str| {
        let out = dir.path().join(name);
        afford_ok(&["explore", "--config", arg(&config), "--out", arg(&out)]);
        std::fs::read_to_string(out.join("trials.jsonl")).unwrap()
    };
    let (a, b) = (run("a"), run("b"));
    assert_eq!(a, b, "the same seed, the same trials");
    let draws: Vec<serde_json::Value> = a
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap()["randomization"].clone())
        .collect();
    assert_eq!(draws.len(), 3);
    for d in &draws {
        let hue = d["hue_shift_deg"].as_f64().unwrap();
        let scale = d["scale"].as_f64().unwrap();
        assert!(
            (-30.0..=30.0).contains(&hue) && (0.9..=1.1).contains(&scale),
            "{d}"
        );
        assert_eq!(d["table_colour"].as_array().unwrap().len(), 3);
        assert!(
            d.get("mass_scale").is_none(),
            "only the given ranges are drawn"
        );
    }
    assert!(
        draws[0] != draws[1] && draws[1] != draws[2],
        "each trial draws anew"
    );
}

#[test]
fn render_takes_randomize_from_an_env_toml_and_refuses_a_bad_range() {
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("plain.png");
    let varied = dir.path().join("varied.png");
    afford_ok(&[
        "render",
        "--object",
        "mug",
        "--seed",
        "2",
        "--out",
        arg(&plain),
    ]);
    let env = write_file(dir.path(), "ENV.toml", &format!("[randomize]\n{RANDOMIZE}"));
    let args = [
        "render",
        "--config",
        arg(&env),
        "--object",
        "mug",
        "--seed",
        "2",
    ];
    afford_ok(&[&args[..], &["--out", arg(&varied)]].concat());
    assert_ne!(
        std::fs::read(&plain).unwrap(),
        std::fs::read(&varied).unwrap()
    );
    let bad = write_file(dir.path(), "bad.toml", "[randomize]\nscale = [2.0, 1.0]\n");
    let out = dir.path().join("bad.png");
    refused(
        &[
            "render",
            "--config",
            arg(&bad),
            "--object",
            "mug",
            "--out",
            arg(&out),
        ],
        &["randomize.scale", "[2, 1]"],
    );
    assert!(!out.exists());
    // A range is two numbers and a table colour two colours, exactly: more are refused at
    // their line, not dropped.
    for (text, line) in [
        (
            "[randomize]\nfriction_scale = [0.8, 1.0, 1.2]\n",
            "bad.toml:2:",
        ),
        (
            "\n[randomize]\nfriction_scale = [0.8, 1.2, 99, 100, 7]\n",
            "bad.toml:3:",
        ),
        (
            "[randomize]\ntable_colour = [[0, 0, 0], [9, 9, 9], [50, 50, 50]]\n",
            "bad.toml:2:",
        ),
        (
            "[randomize]\ntable_colour = [[0, 0, 0], [9, 9, 9, 9]]\n",
            "bad.toml:2:",
        ),
    ] {
        let bad = write_file(dir.path(), "bad.toml", text);
        refused(
            &[
                "render",
                "--config",
                arg(&bad),
                "--object",
                "mug",
                "--out",
                arg(&out),
            ],
            &[line, "invalid length"],
        );
        assert!(!out.exists());
    }
    // A value printed in a message is compact, not 301 digits.
    let bad = write_file(
        dir.path(),
        "bad.toml",
        "[randomize]\nscale = [1.0, 1e300]\n",
    );
    refused(
        &[
            "render",
            "--config",
            arg(&bad),
            "--object",
            "mug",
            "--out",
            arg(&out),
        ],
        &["randomize.scale", "[1, 1e300]"],
    );
}

#[test]
fn a_comparisons_batteries_are_built_in_its_randomised_world() {
    let dir = tempfile::tempdir().unwrap();
    let battery = "[[battery]]\nname = \"novel\"\nobjects = [\"ball\", \"can\"]\nposes = 2\n\
                   candidates_per_scene = 3\ntruth_samples = 4\n";
    let export = |name: &str, extra: &str| {
        let config = write_file(
            dir.path(),
            &format!("{name}.toml"),
            &format!("{battery}{extra}"),
        );
        let out = dir.path().join(name);
        let cache = dir.path().join("cache");
        afford_ok(&[
            "battery",
            "export",
            "--config",
            arg(&config),
            "--cache",
            arg(&cache),
            "--out",
            arg(&out),
        ]);
        std::fs::read_to_string(out.join("novel/candidates.csv")).unwrap()
    };
    let plain = export("plain", "");
    let varied = export("varied", &format!("[explore.env.randomize]\n{RANDOMIZE}"));
    let column = |csv: &str, k: usize| -> Vec<String> {
        csv.lines()
            .skip(1)
            .map(|l| l.split(',').nth(k).unwrap().to_string())
            .collect()
    };
    // The same scene seeds (index,scene,object,scene_seed,...), other scenes seen.
    assert_eq!(column(&plain, 3), column(&varied, 3));
    assert_ne!(plain, varied);
}
