//! `afford explore` end to end on the physics world, with tiny budgets: the run folder, its
//! formats, determinism, kill-and-resume, and bad input.

use std::path::Path;
use std::process::{Command, Output};

use afford_experiments::explore_run::RESULT_FILES;
use afford_tests::{afford, afford_bin, assert_refusal, stderr};

fn explore(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["explore", "--quiet", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    afford(&args)
}

fn read(dir: &Path, name: &str) -> Vec<u8> {
    std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

const RUN: [&str; 6] = ["--strategy", "thompson", "--trials", "4", "--seed", "5"];

#[test]
fn a_run_writes_its_folder_deterministically_and_resumes_exactly() {
    let root = tempfile::tempdir().unwrap();
    let a = root.path().join("a");
    let out = explore(&a, &RUN);
    assert!(out.status.success(), "{}", stderr(&out));
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["trials"], 4);
    assert_eq!(summary["strategy"], "thompson");

    // The trial log: one object per line with the documented keys.
    let log = String::from_utf8(read(&a, "trials.jsonl")).unwrap();
    assert_eq!(log.lines().count(), 4);
    for (i, line) in log.lines().enumerate() {
        let r: serde_json::Value = serde_json::from_str(line).unwrap();
        for key in [
            "trial",
            "object",
            "scene_seed",
            "strategy",
            "pixel",
            "actual_pixel",
            "success",
            "reason",
            "mean",
            "var",
            "descriptor",
        ] {
            assert!(r.get(key).is_some(), "line {i} lacks {key}: {line}");
        }
        assert_eq!(r["trial"], i);
        if let Some(x) = r["descriptor"].as_array() {
            assert_eq!(x.len(), 151);
        }
    }
    let config = String::from_utf8(read(&a, "config.toml")).unwrap();
    assert!(
        config.contains("trials = 4") && config.contains("[env]"),
        "{config}"
    );
    let meta: serde_json::Value = serde_json::from_slice(&read(&a, "meta.json")).unwrap();
    assert!(meta["wall_s"].as_f64().is_some());
    let train = String::from_utf8(read(&a, "train.csv")).unwrap();
    assert!(train.starts_with("x0,x1,"));
    assert!(
        train
            .lines()
            .next()
            .unwrap()
            .ends_with(",x150,successes,failures")
    );
    let metrics = String::from_utf8(read(&a, "metrics.csv")).unwrap();
    assert!(metrics.starts_with("trials,metric,value\n"));
    assert!(metrics.contains("\n4,explore/success_rate,"));
    let model: serde_json::Value = serde_json::from_slice(&read(&a, "model.json")).unwrap();
    assert!(model["standardizer"].is_object());

    // Same seed, same bytes, whatever the thread count.
    let b = root.path().join("b");
    let mut args = vec!["explore", "--quiet", "--out", b.to_str().unwrap()];
    args.extend_from_slice(&RUN);
    let single = Command::new(afford_bin())
        .args(&args)
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .unwrap();
    assert!(single.status.success(), "{}", stderr(&single));
    for name in RESULT_FILES {
        assert!(
            read(&a, name) == read(&b, name),
            "{name} differs on one thread"
        );
    }

    // Killed after two trials, halfway through writing the third line.
    let c = root.path().join("c");
    std::fs::create_dir_all(&c).unwrap();
    std::fs::write(c.join("config.toml"), read(&a, "config.toml")).unwrap();
    let lines: Vec<&str> = log.lines().collect();
    let cut = format!(
        "{}\n{}\n{}",
        lines[0],
        lines[1],
        &lines[2][..lines[2].len() / 2]
    );
    std::fs::write(c.join("trials.jsonl"), cut).unwrap();
    let out = explore(&c, &[&RUN[..], &["--resume"]].concat());
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains("truncated"), "{}", stderr(&out));
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["replayed"], 2);
    for name in RESULT_FILES {
        assert!(
            read(&a, name) == read(&c, name),
            "{name} differs after resume"
        );
    }

    // Resuming with another config names the key; a finished folder is not overwritten.
    let out = explore(
        &a,
        &[
            "--strategy",
            "thompson",
            "--trials",
            "4",
            "--seed",
            "6",
            "--resume",
        ],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("'seed'"), "{}", stderr(&out));
    let out = explore(&a, &RUN);
    assert_eq!(out.status.code(), Some(2));
}

/// `afford explore` into a fresh folder with `args` is refused, and creates no folder.
fn refused(args: &[&str], expect: &str) {
    let dir = tempfile::tempdir().unwrap();
    let out = explore(&dir.path().join("x"), args);
    assert_refusal(&out, &[expect], &format!("{args:?}"));
    assert!(
        !dir.path().join("x").exists(),
        "{args:?} created its folder"
    );
}

#[test]
fn bad_input_gets_one_line_and_exit_code_2() {
    refused(
        &["--strategy", "softmax"],
        "known strategies: random, greedy",
    );
    refused(
        &["--strategy", "greedy", "--objects", "train,teapot"],
        "known objects",
    );
    refused(&["--strategy", "greedy", "--kappa", "3"], "--kappa");
    refused(
        &["--strategy", "epsilon-greedy", "--epsilon", "2"],
        "epsilon",
    );
    refused(&[], "--strategy");
}

#[test]
fn unknown_strategy_keys_in_a_config_are_refused_with_their_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("c.toml");
    for (table, key) in [
        ("name = \"thompson\"\nkappa = 1.0", "kappa"),
        ("name = \"random\"\nfoo = \"bar\"", "foo"),
        ("name = \"ucb\"\nkapa = 1.0", "kapa"),
    ] {
        std::fs::write(&path, format!("trials = 2\n\n[strategy]\n{table}\n")).unwrap();
        let text = format!("unknown field `{key}`");
        refused(&["--config", path.to_str().unwrap()], &text);
    }
}

/// A config file's bad world value is named once, with the file and its line (it was printed
/// twice, without the file), and a flag's is named as the flag.
#[test]
fn world_errors_name_the_config_file_and_line_once() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("c.toml");
    std::fs::write(&path, "trials = 2\n\n[env]\nnoise = nan\n").unwrap();
    let line = {
        let out = explore(
            &dir.path().join("x"),
            &["--strategy", "random", "--config", path.to_str().unwrap()],
        );
        assert_refusal(
            &out,
            &["c.toml:4: env.noise = NaN", "[0, 0.1] metres"],
            "noise",
        )
    };
    assert_eq!(line.matches("must be").count(), 1, "said twice: {line}");
    assert!(!dir.path().join("x").exists());
    std::fs::write(&path, "trials = 2\n[env.hand]\nclosing_force = 1e300\n").unwrap();
    refused(
        &["--strategy", "random", "--config", path.to_str().unwrap()],
        "c.toml:3: env.hand.closing_force = 1e300: must be in [0.001, 1000] newtons",
    );
    refused(&["--strategy", "random", "--noise", "NaN"], "--noise NaN");
    let line = {
        let out = explore(
            &dir.path().join("y"),
            &[
                "--strategy",
                "random",
                "--objects",
                "ball",
                "--catalogue",
                "/nonexistent/c.toml",
            ],
        );
        assert_refusal(&out, &["/nonexistent/c.toml"], "catalogue")
    };
    assert_eq!(line.matches("cannot read").count(), 1, "said twice: {line}");
}

/// Flags fill what the config file lacks: a file of `trials = 3` runs with `--strategy`.
#[test]
fn a_config_without_a_strategy_takes_the_flags() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("c.toml");
    std::fs::write(&path, "trials = 3").unwrap();
    let out = dir.path().join("run");
    let run = explore(
        &out,
        &["--strategy", "thompson", "--config", path.to_str().unwrap()],
    );
    assert!(run.status.success(), "{}", stderr(&run));
    let config = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(
        config.contains("trials = 3") && config.contains("name = \"thompson\""),
        "{config}"
    );
    refused(
        &["--config", path.to_str().unwrap()],
        "missing field `strategy`",
    );
}

/// `--resume` without `--config` continues with the folder's own `config.toml`.
#[test]
fn resume_without_config_uses_the_folders_config() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("c.toml");
    std::fs::write(
        &path,
        "trials = 3\nseed = 4\n[strategy]\nname = \"greedy\"\n[candidates]\nstride = 3\n",
    )
    .unwrap();
    let out = dir.path().join("run");
    let first = explore(&out, &["--config", path.to_str().unwrap()]);
    assert!(first.status.success(), "{}", stderr(&first));
    let before: Vec<Vec<u8>> = RESULT_FILES.iter().map(|f| read(&out, f)).collect();
    let again = explore(&out, &["--resume"]);
    assert!(again.status.success(), "{}", stderr(&again));
    let after: Vec<Vec<u8>> = RESULT_FILES.iter().map(|f| read(&out, f)).collect();
    assert_eq!(before, after);
    let json: serde_json::Value = serde_json::from_slice(&again.stdout).unwrap();
    assert_eq!(json["replayed"], 3);
}

#[test]
fn noise_aware_runs_record_the_noise_averaged_posterior() {
    let dir = tempfile::tempdir().unwrap();
    let out = explore(
        dir.path(),
        &[
            "--strategy",
            "greedy",
            "--trials",
            "2",
            "--noise-aware",
            "--objects",
            "mug,can",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let log = String::from_utf8(read(dir.path(), "trials.jsonl")).unwrap();
    for line in log.lines() {
        let r: serde_json::Value = serde_json::from_str(line).unwrap();
        assert!(r["noisy_mean"].as_f64().is_some(), "{line}");
        assert!(["mug", "can"].contains(&r["object"].as_str().unwrap()));
    }
}
