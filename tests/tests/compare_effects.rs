//! End to end: the paired effects of a tiny `afford compare` (differences, areas under the curves, per-object rows), two entries of one strategy under different names giving the same runs and never separated, and `afford report` rebuilding and merging all of it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use afford_tests::{afford_ok, arg};

/// 3 entries × 2 seeds × 6 trials, `random-again` a second `random` under another name; a
/// `novel` battery of 2 objects and a `known` one of 1, 4 candidates per scene.
const HEAD: &str = r#"
seeds = 2
trials = 6
checkpoints = [0, 3, 6]

[[strategies]]
name = "random"

[[strategies]]
name = "random-again"
kind = "random"

[[strategies]]
name = "ucb-k1"
kind = "ucb"
kappa = 1.0
"#;

/// The whole config: [`HEAD`] and the shared tiny world.
fn tiny() -> String {
    afford_tests::tiny_compare(HEAD)
}

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn text(path: &Path) -> String {
    String::from_utf8(read(path)).unwrap()
}

fn csv_rows(path: &Path) -> Vec<BTreeMap<String, String>> {
    let mut reader = csv::Reader::from_path(path).unwrap();
    reader.deserialize().map(|r| r.unwrap()).collect()
}

/// Runs the tiny comparison into `root/<name>` with `extra` arguments and returns the folder.
fn compare(root: &Path, name: &str, extra: &[&str]) -> PathBuf {
    let config = root.join("tiny.toml");
    std::fs::write(&config, tiny()).unwrap();
    let out = root.join(name);
    let cache = root.join("cache");
    let mut args = vec!["compare", "--config", arg(&config), "--cache", arg(&cache)];
    args.extend(["--out", arg(&out)]);
    args.extend(extra);
    afford_ok(&args);
    out
}

fn value(row: &BTreeMap<String, String>, column: &str) -> f64 {
    row[column].parse().unwrap()
}

#[test]
fn paired_effects_areas_and_objects_from_a_tiny_comparison() {
    let root = tempfile::tempdir().unwrap();
    let dir = compare(root.path(), "base", &["--jobs", "2"]);

    // Two entries of one strategy under different names run the same explorer: every file of
    // their run folders is identical byte for byte (the entry's name is the folder's, not in
    // its files).
    for seed in 0..2 {
        let a = dir.join("runs").join(format!("random__{seed}"));
        let b = dir.join("runs").join(format!("random-again__{seed}"));
        let mut names: Vec<String> = std::fs::read_dir(&a)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .filter(|n| n != "meta.json")
            .collect();
        names.sort();
        assert!(names.len() >= 6, "{names:?}");
        for name in &names {
            let (x, y) = (text(&a.join(name)), text(&b.join(name)));
            assert!(x == y, "{name} of seed {seed} differs");
        }
    }

    // Per-object rows at the last checkpoint only, named eval/<battery>/<kind>@<object>.
    let metrics = csv_rows(&dir.join("metrics.csv"));
    let per_object: Vec<&BTreeMap<String, String>> = metrics
        .iter()
        .filter(|r| r["metric"].contains('@'))
        .collect();
    // 3 entries × 2 seeds × (2 + 1 objects) × (greedy_p, mse).
    assert_eq!(per_object.len(), 3 * 2 * 3 * 2);
    assert!(per_object.iter().all(|r| r["trials"] == "6"));
    for name in [
        "eval/novel/greedy_p@ball",
        "eval/novel/mse@tea_box_1",
        "eval/known/greedy_p@mug",
    ] {
        assert!(per_object.iter().any(|r| r["metric"] == name), "{name}");
    }
    // The known battery has one object: its per-object values are the battery's own.
    for r in per_object
        .iter()
        .filter(|r| r["metric"] == "eval/known/mse@mug")
    {
        let whole = metrics
            .iter()
            .find(|w| {
                w["metric"] == "eval/known/mse"
                    && w["trials"] == "6"
                    && w["strategy"] == r["strategy"]
                    && w["seed"] == r["seed"]
            })
            .unwrap();
        assert_eq!(value(r, "value"), value(whole, "value"));
    }
    // Per-object metrics have no learning curve.
    let figures: Vec<String> = std::fs::read_dir(dir.join("figures"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert!(
        !figures
            .iter()
            .any(|f| f.contains("ball") || f.contains("auc"))
    );

    let aggregate = csv_rows(&dir.join("aggregate.csv"));
    let find = |s: &str, m: &str, st: &str| {
        aggregate
            .iter()
            .find(|r| r["strategy"] == s && r["metric"] == m && r["statistic"] == st)
            .unwrap_or_else(|| panic!("no {s} {m} {st}"))
    };
    // The area of a run's greedy_p curve, recomputed from metrics.csv: checkpoints 0, 3, 6.
    let curve = |s: &str, seed: &str| -> Vec<f64> {
        metrics
            .iter()
            .filter(|r| r["strategy"] == s && r["seed"] == seed)
            .filter(|r| r["metric"] == "eval/novel/greedy_p")
            .map(|r| value(r, "value"))
            .collect()
    };
    let area = |v: &[f64]| (3.0 * (v[0] + v[1]) / 2.0 + 3.0 * (v[1] + v[2]) / 2.0) / 6.0;
    let areas = [area(&curve("ucb-k1", "0")), area(&curve("ucb-k1", "1"))];
    let mean = find("ucb-k1", "auc/eval/novel/greedy_p", "mean");
    assert!((value(mean, "value") - (areas[0] + areas[1]) / 2.0).abs() < 1e-12);
    let base = [area(&curve("random", "0")), area(&curve("random", "1"))];
    let d = find("ucb-k1", "auc/eval/novel/greedy_p", "diff_vs_random");
    let expected = (areas[0] - base[0] + areas[1] - base[1]) / 2.0;
    assert!((value(d, "value") - expected).abs() < 1e-12, "{d:?}");
    assert_eq!(d["trials"], "6");
    for metric in [
        "eval/novel/greedy_p",
        "eval/known/mse",
        "explore/success_rate",
    ] {
        find("ucb-k1", metric, "p_beats_random");
        find("ucb-k1", metric, "p_value_vs_random");
    }

    // The renamed copy: zero differences with [0, 0] and p = 1; its own rows and intervals
    // are the baseline's, since no bootstrap depends on an entry's name.
    for r in aggregate.iter().filter(|r| r["strategy"] == "random-again") {
        let (v, low, high) = (value(r, "value"), value(r, "ci_low"), value(r, "ci_high"));
        match r["statistic"].as_str() {
            "diff_vs_random" => assert_eq!((v, low, high), (0.0, 0.0, 0.0), "{r:?}"),
            "p_value_vs_random" => assert_eq!(v, 1.0, "{r:?}"),
            "sd_diff_vs_random" => assert_eq!(v, 0.0, "{r:?}"),
            "p_beats_random" => assert_eq!(v, 0.5, "{r:?}"),
            statistic => {
                let own = aggregate
                    .iter()
                    .find(|o| {
                        o["strategy"] == "random"
                            && o["metric"] == r["metric"]
                            && o["statistic"] == statistic
                            && o["trials"] == r["trials"]
                    })
                    .unwrap();
                for column in ["n", "value", "ci_low", "ci_high"] {
                    assert_eq!(r[column], own[column], "{r:?}");
                }
            }
        }
    }

    // The summary: the rule with its count, the copy never separated, the per-object tables.
    let summary = text(&dir.join("summary.md"));
    // 2 entries × (2 batteries × 3 + success rate).
    assert!(
        summary.contains("This summary makes 14 comparisons (2 entries × 7 quantities"),
        "{summary}"
    );
    assert!(summary.contains("Holm's step-down procedure at level 0.050"));
    assert!(!summary.contains("exploits its model best"), "{summary}");
    for line in summary
        .lines()
        .filter(|l| l.starts_with("| `random-again` |"))
    {
        assert!(!line.contains("**"), "{line}");
    }
    let earning = summary.find("### Earning").unwrap();
    let again = summary[earning..]
        .lines()
        .find(|l| l.starts_with("| `random-again` |"))
        .unwrap();
    // Two seeds: no sign-flip p is below 2/2^2 = 0.5, so nothing gets a verdict.
    assert!(
        again.contains("p 1.000: no verdict (2 seeds cannot separate)"),
        "{again}"
    );
    assert!(
        summary.contains("2 seeds cannot separate any pair at this K (K = 14 comparisons)"),
        "{summary}"
    );
    assert!(
        !summary.contains("`random-again` is better")
            && !summary.contains("`random-again` is worse")
    );
    assert!(
        summary.contains("Battery `novel`, eval/novel/greedy_p ↑ by object:")
            && summary.contains("| entry | ball | tea_box_1 |")
            && summary.contains("Battery `known`, eval/known/mse ↓ by object:"),
        "{summary}"
    );

    // Calibration: each run's bins at its last checkpoint, pooled into one reliability
    // diagram per battery and the summary's calibration tables.
    let bins = csv_rows(&dir.join("runs").join("ucb-k1__0").join("reliability.csv"));
    // 2 batteries × 10 bins; the novel battery's 2 scenes × 4 candidates.
    assert_eq!(bins.len(), 20);
    let novel: f64 = bins
        .iter()
        .filter(|r| r["battery"] == "novel")
        .map(|r| value(r, "count"))
        .sum();
    assert_eq!(novel, 8.0);
    for name in [
        "reliability_novel.png",
        "reliability_novel.svg",
        "reliability_known.svg",
    ] {
        assert!(figures.iter().any(|f| f == name), "{name}: {figures:?}");
    }
    assert!(
        summary.contains("## Calibration after 6 trials")
            && summary
                .contains("| entry | eval/novel/ece ↓ | pooled ECE | mean predicted − true |")
            && summary.contains("(figures/reliability_known.png)"),
        "{summary}"
    );

    // `afford report` rebuilds all of it from metrics.csv and the runs' bins, and merges
    // folders.
    let rebuilt = root.path().join("rebuilt");
    afford_ok(&["report", arg(&dir), "--out", arg(&rebuilt)]);
    for name in ["metrics.csv", "aggregate.csv", "summary.md"] {
        assert!(read(&dir.join(name)) == read(&rebuilt.join(name)), "{name}");
    }
    let more = compare(root.path(), "seed2", &["--base-seed", "2", "--seeds", "1"]);
    let merged = root.path().join("merged");
    afford_ok(&["report", arg(&dir), arg(&more), "--out", arg(&merged)]);
    let summary = text(&merged.join("summary.md"));
    assert!(summary.contains("over the 3 seeds"), "{summary}");
    assert!(
        merged
            .join("figures")
            .join("reliability_novel.png")
            .exists()
    );
    assert!(
        summary.contains("| entry | ball | tea_box_1 |"),
        "{summary}"
    );
    let aggregate = csv_rows(&merged.join("aggregate.csv"));
    let d = aggregate
        .iter()
        .find(|r| r["strategy"] == "ucb-k1" && r["statistic"] == "diff_vs_random")
        .unwrap();
    assert_eq!(d["n"], "3");
}

/// The bootstrap's p-value of two seeds whose paired differences share a sign was 0, so a
/// 2-seed comparison "separated" about a third of its pairs after Holm; the sign-flip p of two
/// seeds is at least 0.5, and the summary says that 2 seeds cannot separate anything.
#[test]
fn a_two_seed_comparison_separates_nothing() {
    let root = tempfile::tempdir().unwrap();
    let head = r#"
seeds = 2
trials = 6
checkpoints = [0, 6]

[[strategies]]
name = "random"

[[strategies]]
name = "greedy"

[[strategies]]
name = "max-variance"
"#;
    let config = root.path().join("two.toml");
    std::fs::write(&config, afford_tests::tiny_compare(head)).unwrap();
    let out = root.path().join("two");
    let cache = root.path().join("cache");
    let run = afford_ok(&[
        "compare",
        "--config",
        arg(&config),
        "--cache",
        arg(&cache),
        "--out",
        arg(&out),
    ]);
    let screen = String::from_utf8(run.stdout).unwrap();
    assert!(
        screen.contains("2 seeds cannot separate any pair at this K (K = 14"),
        "{screen}"
    );
    let aggregate = csv_rows(&out.join("aggregate.csv"));
    let p_values: Vec<&BTreeMap<String, String>> = aggregate
        .iter()
        .filter(|r| r["statistic"] == "p_value_vs_random")
        .collect();
    assert!(!p_values.is_empty());
    for r in &p_values {
        assert!(value(r, "value") >= 0.5, "{r:?}");
    }
    // Some comparison has both seeds' differences of one sign (what the bootstrap called
    // p = 0): its sign-flip p is exactly 2/4.
    let metrics = csv_rows(&out.join("metrics.csv"));
    let at_end = |s: &str, seed: &str, m: &str| {
        metrics
            .iter()
            .find(|r| {
                r["strategy"] == s && r["seed"] == seed && r["metric"] == m && r["trials"] == "6"
            })
            .map(|r| value(r, "value"))
    };
    let one_sign = p_values.iter().find(|r| {
        let d = |seed| {
            at_end(&r["strategy"], seed, &r["metric"])
                .zip(at_end("random", seed, &r["metric"]))
                .map_or(0.0, |(x, y)| x - y)
        };
        d("0") * d("1") > 0.0
    });
    let one_sign = one_sign.expect("no comparison with both differences of one sign");
    assert_eq!(value(one_sign, "value"), 0.5, "{one_sign:?}");
    let summary = text(&out.join("summary.md"));
    assert!(
        summary.contains("2 seeds cannot separate any pair at this K (K = 14 comparisons)"),
        "{summary}"
    );
    assert!(
        summary.contains("the smallest attainable p is 0.500"),
        "{summary}"
    );
    assert!(
        !summary.contains("**better**")
            && !summary.contains("**worse**")
            && !summary.contains("Separated after the Holm correction"),
        "{summary}"
    );
}
