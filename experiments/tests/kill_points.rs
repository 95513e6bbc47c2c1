//! Crash consistency: a run killed at any of its write points resumes to the files of an
//! uninterrupted run.
//!
//! Each command is run once uninterrupted, then, for k = 1, 2, … until it ends by itself, killed
//! at its k-th kill point (`AFFORD_KILL_AT`, see `afford_experiments::io::kill_point`: every torn
//! and finished write, rename and log append, folder and lock) and resumed with `--resume`.
//! Every file of the resumed folder and of its battery cache must equal the uninterrupted
//! run's (`meta.json`, and the wall times of `reproduce`, aside), with no temporary file and
//! no lock file left. The points are shared between two threads, each k in a folder of its own.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use afford_experiments::io::kill_point;
use afford_tests::{
    TINY_HEAD, TINY_REPRODUCE, afford_bin, afford_ok, arg, files_under, stderr, tiny_compare,
    write_file,
};

/// The files under `root` (none if it does not exist) by their relative paths, each as a
/// finished run is compared by: `meta.json` (timestamps) left out, and the wall times of
/// `reproduce`'s `fit.json` and `report.md` masked.
fn contents(root: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    files_under(root)
        .into_iter()
        .filter(|(path, _)| !path.ends_with("meta.json"))
        .map(|(path, bytes)| {
            let timed = path.ends_with("fit.json") || path.ends_with("report.md");
            let bytes = if timed {
                mask_times(&String::from_utf8(bytes).unwrap())
            } else {
                bytes
            };
            (path, bytes)
        })
        .collect()
}

/// `text` with every line that tells a wall time (`"wall_s": 1.23` in `fit.json`; "wall
/// time 4.5 s (collect …)" and "Fit time 0.1 s." in `report.md`) replaced by `T`.
fn mask_times(text: &str) -> Vec<u8> {
    text.lines()
        .map(|line| {
            if line.contains("wall_s") || line.contains(" time ") {
                "T"
            } else {
                line
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        .into_bytes()
}

/// One command under test: its arguments, to which `--out` and (when it has a battery cache)
/// `--cache` are added.
struct Case {
    name: &'static str,
    args: Vec<String>,
    cache: bool,
}

impl Case {
    fn new(name: &'static str, args: &[&str], cache: bool) -> Self {
        let args = args.iter().map(|a| a.to_string()).collect();
        Self { name, args, cache }
    }

    fn command(&self, out: &Path, cache: &Path) -> Command {
        let mut command = Command::new(afford_bin());
        command.args(&self.args).arg("--out").arg(out);
        if self.cache {
            command.arg("--cache").arg(cache);
        }
        command
    }
}

/// Kills `case` at every one of its kill points and checks each resumed folder against an
/// uninterrupted run; returns how many points there were.
fn every_kill_point_resumes(case: &Case, scratch: &Path) -> u64 {
    let (base, base_cache) = (scratch.join("base"), scratch.join("base-cache"));
    let done = case.command(&base, &base_cache).output().unwrap();
    assert!(done.status.success(), "{}: {}", case.name, stderr(&done));
    let expected = (contents(&base), contents(&base_cache));
    let threads = 2;
    let points: Vec<u64> = std::thread::scope(|scope| {
        let workers: Vec<_> = (1..=threads)
            .map(|first| {
                let expected = &expected;
                scope.spawn(move || {
                    let mut k = first;
                    loop {
                        let (out, cache) =
                            (scratch.join(format!("k{k}")), scratch.join(format!("c{k}")));
                        let killed = case
                            .command(&out, &cache)
                            .env(kill_point::VARIABLE, k.to_string())
                            .output()
                            .unwrap();
                        if killed.status.success() {
                            return k - 1;
                        }
                        assert_eq!(
                            killed.status.code(),
                            Some(kill_point::KILLED),
                            "{} at point {k}: {}",
                            case.name,
                            stderr(&killed)
                        );
                        let mut resume = case.command(&out, &cache);
                        let resumed = resume.arg("--resume").output().unwrap();
                        assert!(
                            resumed.status.success(),
                            "{} killed at point {k} does not resume: {}",
                            case.name,
                            stderr(&resumed)
                        );
                        let found = (contents(&out), contents(&cache));
                        for (what, want, got) in [
                            ("folder", &expected.0, &found.0),
                            ("cache", &expected.1, &found.1),
                        ] {
                            let names = |m: &BTreeMap<PathBuf, Vec<u8>>| {
                                m.keys().cloned().collect::<Vec<_>>()
                            };
                            assert_eq!(
                                names(got),
                                names(want),
                                "{} killed at point {k}: the {what}'s files",
                                case.name
                            );
                            for (path, bytes) in want {
                                assert!(
                                    got[path] == *bytes,
                                    "{} killed at point {k}: {} differs after the resume",
                                    case.name,
                                    path.display()
                                );
                            }
                        }
                        std::fs::remove_dir_all(&out).unwrap();
                        let _ = std::fs::remove_dir_all(&cache);
                        k += threads;
                    }
                })
            })
            .collect();
        workers.into_iter().map(|w| w.join().unwrap()).collect()
    });
    // Each thread stops at the first point past the last one; the larger of the two is exact.
    let points = points.into_iter().max().unwrap();
    #[allow(clippy::print_stderr)]
    {
        eprintln!(
            "{}: {points} kill points, each resumed to the uninterrupted files",
            case.name
        );
    }
    points
}

#[test]
fn a_compare_killed_at_any_write_resumes_to_the_uninterrupted_files() {
    let dir = tempfile::tempdir().unwrap();
    let config = write_file(dir.path(), "tiny.toml", &tiny_compare(TINY_HEAD));
    // One seed of the tiny comparison: 2 runs of 6 trials.
    let args = [
        "compare",
        "--config",
        arg(&config),
        "--seeds",
        "1",
        "--jobs",
        "1",
    ];
    let points = every_kill_point_resumes(&Case::new("compare", &args, true), dir.path());
    assert!(points >= 50, "only {points} kill points in a compare");
}

#[test]
fn an_explore_killed_at_any_write_resumes_to_the_uninterrupted_files() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "explore",
        "--strategy",
        "thompson",
        "--trials",
        "6",
        "--seed",
        "5",
        "--quiet",
    ];
    let points = every_kill_point_resumes(&Case::new("explore", &args, false), dir.path());
    assert!(points >= 20, "only {points} kill points in an explore");
}

#[test]
fn a_batch_explore_killed_at_any_write_resumes_to_the_uninterrupted_files() {
    let dir = tempfile::tempdir().unwrap();
    // Rounds of 4 grasps, the last of 2, on the kriging believer.
    let args = [
        "explore",
        "--strategy",
        "ucb",
        "--batch",
        "4",
        "--trials",
        "10",
        "--seed",
        "5",
        "--quiet",
    ];
    let points = every_kill_point_resumes(&Case::new("explore --batch", &args, false), dir.path());
    assert!(points >= 20, "only {points} kill points in an explore");
}

#[test]
fn a_reproduce_killed_at_any_write_resumes_to_the_uninterrupted_files() {
    let dir = tempfile::tempdir().unwrap();
    let config = write_file(dir.path(), "small.toml", TINY_REPRODUCE);
    let args = ["reproduce", "--config", arg(&config)];
    let points = every_kill_point_resumes(&Case::new("reproduce", &args, false), dir.path());
    assert!(points >= 30, "only {points} kill points in a reproduce");
}

/// The old refusal this test found: a folder killed while its `config.toml` was staged held
/// only the lock and the temporary file, and `--resume` refused it ("no config.toml in it").
#[test]
fn a_folder_killed_before_its_config_resumes_and_keeps_no_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    std::fs::create_dir(&out).unwrap();
    write_file(&out, ".lock", "4000000\n");
    write_file(&out, ".config.toml.tmp4000000", "seed = ");
    afford_ok(&[
        "explore",
        "--strategy",
        "random",
        "--trials",
        "2",
        "--quiet",
        "--resume",
        "--out",
        arg(&out),
    ]);
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert!(names.contains(&"config.toml".to_string()), "{names:?}");
    assert!(!names.iter().any(|n| n.starts_with('.')), "{names:?}");
}
