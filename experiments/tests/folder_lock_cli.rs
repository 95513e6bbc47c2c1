//! One writer per folder: while a process holds a folder's lock, `explore`, `compare` and
//! `reproduce` into it are refused naming that process, and change nothing there; a lock file
//! left by a dead process blocks nothing, and a finished run leaves no lock file.

use std::fs::File;
use std::io::Write;
use std::path::Path;

use afford_experiments::io::folder_lock::LOCK_FILE;
use afford_tests::{afford, afford_ok, arg, assert_refusal, files_under};

/// Holds `dir`'s lock as a running afford would: the file locked, this process's pid in it.
fn hold_lock(dir: &Path) -> File {
    std::fs::create_dir_all(dir).unwrap();
    let mut file = File::create(dir.join(LOCK_FILE)).unwrap();
    file.try_lock().unwrap();
    writeln!(file, "{}", std::process::id()).unwrap();
    file
}

const EXPLORE: [&str; 7] = [
    "explore",
    "--quiet",
    "--strategy",
    "random",
    "--trials",
    "2",
    "--out",
];

#[test]
fn a_second_writer_is_refused_naming_the_folder_and_the_pid_and_changes_nothing() {
    let root = tempfile::tempdir().unwrap();
    let run = root.path().join("run");
    let mut explore = EXPLORE.to_vec();
    explore.push(arg(&run));
    afford_ok(&explore);
    assert!(
        !run.join(LOCK_FILE).exists(),
        "a finished run left its lock"
    );

    let _held = hold_lock(&run);
    let before = files_under(&run);
    let pid = format!("pid {}", std::process::id());
    let cache = root.path().join("cache");
    let compare = [
        "compare",
        "--seeds",
        "1",
        "--trials",
        "1",
        "--cache",
        arg(&cache),
        "--out",
        arg(&run),
    ];
    let reproduce = ["reproduce", "--out", arg(&run)];
    let mut resume = explore.clone();
    resume.push("--resume");
    for args in [&explore[..], &resume, &compare, &reproduce] {
        let out = afford(args);
        assert_refusal(&out, &[arg(&run), &pid], &format!("{args:?}"));
        assert_eq!(files_under(&run), before, "{args:?} changed the folder");
    }
    assert!(!cache.exists(), "a refused compare touched its cache");
}

#[test]
fn a_lock_file_left_by_a_killed_run_blocks_nothing() {
    let root = tempfile::tempdir().unwrap();
    let run = root.path().join("run");
    std::fs::create_dir_all(&run).unwrap();
    std::fs::write(run.join(LOCK_FILE), "4000000\n").unwrap();
    let mut explore = EXPLORE.to_vec();
    explore.push(arg(&run));
    afford_ok(&explore);
    assert!(!run.join(LOCK_FILE).exists());
    assert!(run.join("trials.jsonl").exists());
}
