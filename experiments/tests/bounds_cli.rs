//! Sizes have bounds: a size that cannot fit is refused in one line naming the value, exit
//! code 2, before anything is written (once they grew memory until the process aborted, or
//! spawned threads that never started).

use afford_tests::{arg, refused, write_file};

#[test]
fn sizes_beyond_their_bounds_are_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = arg(&out);
    let train = write_file(dir.path(), "t.csv", "x0,successes,failures\n0,1,0\n1,0,1\n");
    let model = dir.path().join("m.json");
    let png = dir.path().join("out.png");
    let cases: [(&[&str], &[&str]); 7] = [
        (
            &["compare", "--seeds", "1000000000000", "--out", o],
            &["--seeds 1000000000000", "[1, 10000]"],
        ),
        (
            &["compare", "--trials", "100000000", "--out", o],
            &["--trials 100000000", "[1, 1000000]"],
        ),
        (
            &["compare", "--jobs", "100000", "--out", o],
            &["--jobs 100000", "[1, 256]"],
        ),
        (
            &[
                "explore",
                "--strategy",
                "random",
                "--trials",
                "100000000",
                "--out",
                o,
            ],
            &["trials", "100000000", "1000000"],
        ),
        (
            &[
                "learner",
                "fit",
                "--train",
                arg(&train),
                "--restarts",
                "1000000000",
                "--out",
                arg(&model),
            ],
            &["restarts", "1000000000", "1000"],
        ),
        (
            &["sinus", "--n", "100000000", "--out", o],
            &["--n 100000000", "[2, 20000]"],
        ),
        (
            &[
                "render",
                "--object",
                "mug",
                "--size",
                "100000x100000",
                "--out",
                arg(&png),
            ],
            &["100000x100000", "8192"],
        ),
    ];
    for (args, needles) in cases {
        refused(args, needles);
        assert!(
            !out.exists() && !model.exists() && !png.exists(),
            "{args:?} wrote output"
        );
    }
    let config = write_file(
        dir.path(),
        "battery.toml",
        "[[battery]]\nname = \"novel\"\ntruth_samples = 100000000\n",
    );
    refused(
        &["compare", "--config", arg(&config), "--out", o],
        &[
            "battery.toml:3:",
            "battery[0].truth_samples = 100000000",
            "[2, 100000]",
        ],
    );
    assert!(!out.exists());
}

/// Every count a user gives has an upper bound checked before any work: these once aborted on
/// allocation after tens of seconds, or ran for ever.
#[test]
fn counts_of_features_and_truth_are_bounded_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("k.png");
    let started = std::time::Instant::now();
    refused(
        &["features", "--list", "--width", "1000000000"],
        &["--width 1000000000", "at most 8192"],
    );
    refused(
        &["features", "--kernels", arg(&png), "--width", "1000000"],
        &["--width 1000000", "at most 2048"],
    );
    refused(
        &[
            "truth",
            "--object",
            "ball",
            "--pixel",
            "80,60",
            "--samples",
            "1000000000",
        ],
        &["--samples 1000000000", "at most 100000"],
    );
    assert!(!png.exists());
    assert!(
        started.elapsed() < std::time::Duration::from_secs(20),
        "the refusals took {:?}",
        started.elapsed()
    );
}

/// A multi-output command writes all its outputs or none: a comparison whose battery cache
/// cannot be written is refused before its folder is, and a truth map whose `.npy` path is a
/// folder leaves no picture.
#[test]
fn an_unwritable_cache_or_a_folder_in_an_outputs_place_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("C");
    // /proc takes no new file, even from root (whom a read-only mode does not stop).
    if std::path::Path::new("/proc/self").exists() {
        let config = write_file(
            dir.path(),
            "tiny.toml",
            "seeds = 1\ntrials = 2\ncheckpoints = [0, 2]\n[[battery]]\nname = \"novel\"\n\
             objects = [\"ball\"]\nposes = 1\ncandidates_per_scene = 2\ntruth_samples = 2\n",
        );
        refused(
            &[
                "compare",
                "--config",
                arg(&config),
                "--strategies",
                "random",
                "--cache",
                "/proc/afford-unwritable/cc",
                "--out",
                arg(&out),
            ],
            &["/proc/afford-unwritable/cc", "cannot be written", "novel"],
        );
        assert!(!out.exists(), "compare wrote its folder");
    }
    let map = dir.path().join("t.png");
    std::fs::create_dir(dir.path().join("t.npy")).unwrap();
    refused(
        &[
            "truth",
            "--object",
            "ball",
            "--map",
            arg(&map),
            "--stride",
            "40",
            "--samples",
            "2",
        ],
        &["t.npy", "folder"],
    );
    assert!(!map.exists(), "truth wrote its picture without its .npy");
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    assert!(
        names.iter().all(|n| !n.contains(".tmp")),
        "staged files left: {names:?}"
    );
}

#[test]
fn what_can_be_checked_is_checked_before_the_first_byte_and_many_files_are_all_or_none() {
    let dir = tempfile::tempdir().unwrap();
    let file = write_file(dir.path(), "a_file", "");
    let out = dir.path().join("out");
    let o = arg(&out);
    // Once these left config.toml and meta.json behind, and the plain rerun was refused.
    refused(
        &[
            "explore",
            "--strategy",
            "random",
            "--stride",
            "1000000",
            "--trials",
            "2",
            "--out",
            o,
        ],
        &["candidates.stride", "1000000", "smaller side"],
    );
    assert!(!out.exists(), "explore wrote its folder");
    refused(
        &[
            "compare",
            "--seeds",
            "1",
            "--trials",
            "2",
            "--cache",
            arg(&file),
            "--out",
            o,
        ],
        &["a_file", "--cache must be a folder"],
    );
    assert!(!out.exists(), "compare wrote its folder");
    // render: the image is not written when the mask cannot be.
    let png = dir.path().join("rgb.png");
    let mask = file.join("mask.png");
    refused(
        &[
            "render",
            "--object",
            "mug",
            "--out",
            arg(&png),
            "--mask",
            arg(&mask),
        ],
        &["a_file"],
    );
    assert!(!png.exists(), "render wrote its image without its mask");
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|name| name.contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "staged files left: {leftovers:?}");
}
