//! Helpers for afford's end-to-end tests: running the `afford` binary and checking how it
//! answers, good input and bad.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The path of the `afford` binary of the profile these tests were built with, building it
/// first if it is not there yet.
pub fn afford_bin() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    // target/<profile>/deps/<test> -> target/<profile>
    let profile_dir = exe
        .parent()
        .and_then(|p| p.parent())
        .expect("target/<profile>")
        .to_path_buf();
    let bin = profile_dir.join("afford");
    if !bin.exists() {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let mut cmd = Command::new(cargo);
        cmd.args(["build", "-p", "afford-cli", "--bin", "afford"]);
        if profile_dir.file_name().is_some_and(|n| n == "release") {
            cmd.arg("--release");
        }
        let status = cmd.status().expect("run cargo build");
        assert!(status.success(), "cargo build of afford failed");
    }
    bin
}

/// Runs `afford` with `args` and returns its output.
pub fn afford(args: &[&str]) -> Output {
    Command::new(afford_bin())
        .args(args)
        .output()
        .expect("run afford")
}

/// Runs `afford` with `args`, asserting that it succeeds (its standard error explains a
/// failure).
pub fn afford_ok(args: &[&str]) -> Output {
    let out = afford(args);
    assert!(out.status.success(), "{args:?}: {}", stderr(&out));
    out
}

/// The one JSON object that a successful `afford` run printed.
pub fn stdout_json(out: &Output) -> serde_json::Value {
    assert!(out.status.success(), "{}", stderr(out));
    serde_json::from_slice(&out.stdout).expect("one JSON object on standard output")
}

/// Standard error as text.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Asserts that `out` is a refusal of bad input: exit code 2, nothing on standard output, one
/// line on standard error that is not a panic and contains every one of `needles`. Returns
/// the line; `context` (the arguments, say) leads every failure message.
pub fn assert_refusal(out: &Output, needles: &[&str], context: &str) -> String {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(2), "{context}: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{context}: not one line: {err}"
    );
    assert!(!err.contains("panicked"), "{context}: {err}");
    for needle in needles {
        assert!(err.contains(needle), "{context}: '{needle}' not in: {err}");
    }
    assert!(
        out.stdout.is_empty(),
        "{context}: a refusal printed a result"
    );
    err
}

/// Runs `afford` with `args` and asserts that it refuses them ([`assert_refusal`]).
pub fn refused(args: &[&str], needles: &[&str]) -> String {
    assert_refusal(&afford(args), needles, &format!("{args:?}"))
}

/// Writes `text` to `dir/name` and returns the path.
pub fn write_file(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write a test file");
    path
}

/// A path as a command-line argument (test paths are UTF-8).
pub fn arg(path: &Path) -> &str {
    path.to_str().expect("a UTF-8 path")
}

/// Every file under `dir` (recursively) with its bytes, by its path relative to `dir`; empty
/// when `dir` does not exist.
pub fn files_under(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut files = BTreeMap::new();
    let mut pending = vec![dir.to_path_buf()];
    while let Some(folder) = pending.pop() {
        let Ok(entries) = std::fs::read_dir(&folder) else {
            continue;
        };
        for entry in entries {
            let path = entry.expect("a folder entry").path();
            if path.is_dir() {
                pending.push(path);
            } else {
                let bytes = std::fs::read(&path).expect("read a file");
                let relative = path.strip_prefix(dir).expect("under dir").to_path_buf();
                files.insert(relative, bytes);
            }
        }
    }
    files
}

/// A reduced `afford reproduce` protocol: 8 trials, one map scene at a coarse stride, one grasp per test object.
pub const TINY_REPRODUCE: &str = "\
seed = 3
[collect]
trials = 8
[fit]
restarts = 1
max_iter = 20
[maps]
images = 1
truth_stride = 16
truth_samples = 16
[table2]
grasps = 1
repeats = 1
truth_samples = 2
figures = [\"ball\"]
";

/// The head of the tiny comparison most tests run ([`tiny_compare`]): `random` and `ucb-k1`
/// (kappa 1) × 2 seeds × 6 trials, checkpoints at 0, 3 and 6 trials.
pub const TINY_HEAD: &str = r#"
seeds = 2
trials = 6
checkpoints = [0, 3, 6]

[[strategies]]
name = "random"

[[strategies]]
name = "ucb-k1"
kind = "ucb"
kappa = 1.0
"#;

/// A tiny comparison's config: `head` (its top-level keys and `[[strategies]]`), then a `novel`
/// battery of 2 scenes and a `known` one of 1 scene, 4 candidates each with 4 truth samples,
/// 200 bootstrap resamples and a learner of one start refitted from the 4th trial.
pub fn tiny_compare(head: &str) -> String {
    format!("{head}\n{TINY_COMPARE_WORLD}")
}

const TINY_COMPARE_WORLD: &str = r#"[[battery]]
name = "novel"
objects = ["ball", "tea_box_1"]
poses = 1
candidates_per_scene = 4
truth_samples = 4

[[battery]]
name = "known"
objects = ["mug"]
poses = 1
candidates_per_scene = 4
truth_samples = 4

[analysis]
bootstrap_resamples = 200

[explore.refit]
first = 4

[explore.learner]
restarts = 0
max_iter = 30
"#;
