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
