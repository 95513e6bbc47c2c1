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
