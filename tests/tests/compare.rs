//! End to end: a tiny `afford compare` and `afford report`, their outputs, determinism across thread counts, kill-and-resume, merging, bad input, and the batteries exported and scored (`afford battery export`, `afford eval`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use afford_tests::{afford, afford_ok, arg, refused, stdout_json, write_file};

/// The whole config: [`afford_tests::TINY_HEAD`] (2 strategies × 2 seeds × 6 trials) and the
/// shared tiny world.
fn tiny() -> String {
    afford_tests::tiny_compare(afford_tests::TINY_HEAD)
}

/// A scratch folder holding the tiny config, a shared battery cache and the first comparison
/// (run once for all tests, with two threads).
struct Fixture {
    root: tempfile::TempDir,
}

impl Fixture {
    fn config(&self) -> PathBuf {
        self.root.path().join("tiny.toml")
    }
    fn cache(&self) -> PathBuf {
        self.root.path().join("cache")
    }
    fn base(&self) -> PathBuf {
        self.root.path().join("base")
    }
    /// The arguments of `afford compare` on the tiny config and shared cache into `out`,
    /// followed by `extra`.
    fn args(&self, out: &Path, extra: &[&str]) -> Vec<String> {
        let paths = [self.config(), self.cache(), out.to_path_buf()];
        let [config, cache, out] = paths.map(|p| p.to_str().unwrap().to_string());
        ["compare", "--config", &config, "--cache", &cache]
            .into_iter()
            .chain(["--out", &out])
            .chain(extra.iter().copied())
            .map(String::from)
            .collect()
    }

    /// Runs `afford compare` on the tiny config with `extra` arguments into `out`, asserting
    /// success, and returns its standard output.
    fn compare(&self, out: &Path, extra: &[&str]) -> String {
        let args = self.args(out, extra);
        String::from_utf8(afford_ok(&strs(&args)).stdout).unwrap()
    }
}

fn strs(args: &[String]) -> Vec<&str> {
    args.iter().map(String::as_str).collect()
}

fn fixture() -> &'static Fixture {
    static FIXTURE: OnceLock<Fixture> = OnceLock::new();
    FIXTURE.get_or_init(|| {
        let fixture = Fixture {
            root: tempfile::tempdir().unwrap(),
        };
        std::fs::write(fixture.config(), tiny()).unwrap();
        let screen = fixture.compare(&fixture.base(), &["--jobs", "2"]);
        assert!(screen.contains("Folder:"), "{screen}");
        fixture
    })
}

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn csv_rows(path: &Path) -> Vec<BTreeMap<String, String>> {
    let mut reader = csv::Reader::from_path(path).unwrap();
    reader.deserialize().map(|r| r.unwrap()).collect()
}

/// Every file of a comparison folder that must come out the same on any machine and thread
/// count (meta.json holds times and is left out).
fn deterministic_files(dir: &Path) -> Vec<PathBuf> {
    let mut files = vec![
        dir.join("config.toml"),
        dir.join("battery.json"),
        dir.join("metrics.csv"),
        dir.join("aggregate.csv"),
        dir.join("summary.md"),
    ];
    let mut figures: Vec<PathBuf> = std::fs::read_dir(dir.join("figures"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    figures.sort();
    files.extend(figures);
    for run in ["random__0", "random__1", "ucb-k1__0", "ucb-k1__1"] {
        for name in [
            "trials.jsonl",
            "train.csv",
            "metrics.csv",
            "model.json",
            "checkpoints.csv",
        ] {
            files.push(dir.join("runs").join(run).join(name));
        }
    }
    files
}

fn assert_same_files(a: &Path, b: &Path) {
    for file in deterministic_files(a) {
        let other = b.join(file.strip_prefix(a).unwrap());
        assert!(read(&file) == read(&other), "{} differs", other.display());
    }
}

#[test]
fn every_output_exists_and_parses() {
    let f = fixture();
    let dir = f.base();
    for file in deterministic_files(&dir) {
        assert!(file.exists(), "{} missing", file.display());
    }
    let config = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    assert!(config.contains("ucb-k1"), "{config}");
    let meta: serde_json::Value = serde_json::from_slice(&read(&dir.join("meta.json"))).unwrap();
    assert!(meta["wall_s"].as_f64().unwrap() > 0.0, "{meta}");
    let batteries: serde_json::Value =
        serde_json::from_slice(&read(&dir.join("battery.json"))).unwrap();
    assert_eq!(batteries[0]["name"], "novel");
    assert_eq!(batteries[0]["scenes"], 2);
    assert_eq!(batteries[1]["name"], "known");
    assert_eq!(batteries[1]["scenes"], 1);
    assert_ne!(
        batteries[0]["key"], batteries[1]["key"],
        "one cache key each"
    );
    for b in batteries.as_array().unwrap() {
        assert!(b["noise_floor"].as_f64().unwrap() >= 0.0);
    }

    let metrics = csv_rows(&dir.join("metrics.csv"));
    let metric_names: std::collections::BTreeSet<&str> =
        metrics.iter().map(|r| r["metric"].as_str()).collect();
    for name in [
        "eval/novel/greedy_p",
        "eval/novel/regret",
        "eval/novel/mse",
        "eval/novel/ece",
        "eval/known/greedy_p",
        "eval/known/regret",
        "eval/known/mse",
        "eval/known/ece",
        "explore/success_rate",
        "model/active_features",
    ] {
        assert!(metric_names.contains(name), "{name} missing");
    }
    // 2 strategies × 2 seeds × (3 checkpoints × (2 × 4 battery metrics + 1) + 2 success rates
    // + greedy_p and mse of each of the 3 battery objects at the last checkpoint).
    assert_eq!(metrics.len(), 2 * 2 * (3 * 9 + 2 + 3 * 2));
    for r in &metrics {
        let v: f64 = r["value"].parse().unwrap();
        assert!(v.is_finite(), "{r:?}");
        if r["metric"].starts_with("eval/") && !r["metric"].ends_with("/mse") {
            assert!((0.0..=1.0).contains(&v), "{r:?}");
        }
    }

    let summary = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    assert!(
        summary.contains("| 1 |") && summary.contains("`ucb-k1`"),
        "{summary}"
    );
    assert!(summary.contains("P(beats random)"), "{summary}");
    assert!(
        summary.contains("ranked by eval/novel/greedy_p")
            && summary.contains("Battery `known`: 1 scenes of 1 objects"),
        "{summary}"
    );

    let figures = dir.join("figures");
    // Per-object metrics (`...@<object>`, the last checkpoint only) have no curve.
    for metric in metric_names.into_iter().filter(|m| !m.contains('@')) {
        let stem = format!("curve_{}", metric.replace('/', "_"));
        let png = image::open(figures.join(format!("{stem}.png"))).unwrap();
        assert!(png.width() > 100 && png.height() > 100);
        let svg = std::fs::read_to_string(figures.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains("random") && svg.contains("ucb-k1"));
    }
}

#[test]
fn aggregates_equal_a_recomputation_from_metrics() {
    let dir = fixture().base();
    let metrics = csv_rows(&dir.join("metrics.csv"));
    let mut cells: BTreeMap<(String, u64, String), Vec<(u64, f64)>> = BTreeMap::new();
    for r in &metrics {
        cells
            .entry((
                r["strategy"].clone(),
                r["trials"].parse().unwrap(),
                r["metric"].clone(),
            ))
            .or_default()
            .push((r["seed"].parse().unwrap(), r["value"].parse().unwrap()));
    }
    let aggregate = csv_rows(&dir.join("aggregate.csv"));
    let mut checked = 0;
    // The areas under the curves and the paired differences are checked in compare_effects.rs.
    let derived = |a: &BTreeMap<String, String>| {
        a["metric"].starts_with("auc/") || a["statistic"].contains("_vs_")
    };
    for a in aggregate.iter().filter(|a| !derived(a)) {
        let key = (
            a["strategy"].clone(),
            a["trials"].parse().unwrap(),
            a["metric"].clone(),
        );
        let value: f64 = a["value"].parse().unwrap();
        let (low, high): (f64, f64) = (a["ci_low"].parse().unwrap(), a["ci_high"].parse().unwrap());
        assert!(low <= value + 1e-12 && value <= high + 1e-12, "{a:?}");
        match a["statistic"].as_str() {
            "mean" | "iqm" => {
                // With two seeds the IQM trims nothing: both are the mean.
                let values = &cells[&key];
                let mean = values.iter().map(|v| v.1).sum::<f64>() / values.len() as f64;
                assert!((value - mean).abs() < 1e-12, "{a:?} vs {mean}");
                assert_eq!(a["n"], values.len().to_string());
                checked += 1;
            }
            "p_beats_random" if key.2 == "eval/novel/greedy_p" => {
                let base = (String::from("random"), key.1, key.2.clone());
                let ours = &cells[&key];
                let theirs = &cells[&base];
                let p = ours
                    .iter()
                    .zip(theirs)
                    .map(|(x, y)| match x.1.total_cmp(&y.1) {
                        std::cmp::Ordering::Greater => 1.0,
                        std::cmp::Ordering::Equal => 0.5,
                        std::cmp::Ordering::Less => 0.0,
                    })
                    .sum::<f64>()
                    / ours.len() as f64;
                assert_eq!(value, p, "{a:?}");
                checked += 1;
            }
            "p_beats_random" => {}
            other => panic!("unexpected statistic {other}"),
        }
    }
    assert_eq!(checked, cells.len() * 2 + 1);

    // `afford report` rebuilds the same aggregate from metrics.csv alone.
    let out = fixture().root.path().join("report_of_base");
    afford_ok(&[
        "report",
        dir.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    for name in ["metrics.csv", "aggregate.csv", "summary.md"] {
        assert!(
            read(&dir.join(name)) == read(&out.join(name)),
            "{name} differs"
        );
    }
}

#[test]
fn one_thread_and_two_threads_give_the_same_bytes() {
    let f = fixture();
    let single = f.root.path().join("single");
    f.compare(&single, &["--jobs", "1"]);
    assert_same_files(&f.base(), &single);
}

#[test]
fn a_killed_compare_resumes_to_the_same_files() {
    let f = fixture();
    let killed = f.root.path().join("killed");
    copy_dir(&f.base(), &killed);
    // One run killed after 2 trials, halfway through writing the third; another finished
    // but not yet recorded as finished; the comparison's own outputs not yet written.
    let run = killed.join("runs").join("ucb-k1__1");
    let log = std::fs::read_to_string(run.join("trials.jsonl")).unwrap();
    let lines: Vec<&str> = log.lines().collect();
    let partial = format!(
        "{}\n{}\n{}",
        lines[0],
        lines[1],
        &lines[2][..lines[2].len() / 2]
    );
    std::fs::write(run.join("trials.jsonl"), partial).unwrap();
    for name in ["checkpoints.csv", "train.csv", "metrics.csv", "model.json"] {
        std::fs::remove_file(run.join(name)).unwrap();
    }
    std::fs::remove_file(
        killed
            .join("runs")
            .join("random__0")
            .join("checkpoints.csv"),
    )
    .unwrap();
    for name in ["metrics.csv", "aggregate.csv", "summary.md"] {
        std::fs::remove_file(killed.join(name)).unwrap();
    }
    std::fs::remove_dir_all(killed.join("figures")).unwrap();
    f.compare(&killed, &["--resume"]);
    assert_same_files(&f.base(), &killed);
}

/// `--resume` without `--config` continues with the folder's own `config.toml` (it once said
/// the configuration differed, from the embedded default).
#[test]
fn a_resume_without_config_uses_the_folders_config() {
    let f = fixture();
    let killed = f.root.path().join("killed-noconfig");
    copy_dir(&f.base(), &killed);
    for name in ["metrics.csv", "aggregate.csv", "summary.md"] {
        std::fs::remove_file(killed.join(name)).unwrap();
    }
    let (cache, out) = (f.cache(), killed.clone());
    afford_ok(&[
        "compare",
        "--cache",
        arg(&cache),
        "--out",
        arg(&out),
        "--resume",
    ]);
    assert_same_files(&f.base(), &killed);
}

/// With `--strategies` naming no baseline, the screen says nothing was compared rather than
/// "paired with random".
#[test]
fn a_comparison_without_its_baseline_says_nothing_was_paired() {
    let f = fixture();
    let out = f.root.path().join("alone");
    let screen = f.compare(&out, &["--strategies", "ucb-k1"]);
    assert!(!screen.contains("Paired with"), "{screen}");
    assert!(
        screen.contains("No paired comparisons: the baseline random did not run"),
        "{screen}"
    );
}

#[test]
fn a_compare_killed_by_a_signal_resumes_to_the_same_files() {
    let f = fixture();
    let dir = f.root.path().join("signalled");
    let args = f.args(&dir, &["--jobs", "1"]);
    let mut child = std::process::Command::new(afford_tests::afford_bin())
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Kill as soon as the first trial of the first run is logged (or when it has finished).
    let log = dir.join("runs").join("random__0").join("trials.jsonl");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
    while std::fs::metadata(&log).map_or(true, |m| m.len() == 0)
        && child.try_wait().unwrap().is_none()
        && std::time::Instant::now() < deadline
    {
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    let _ = child.kill();
    child.wait().unwrap();
    f.compare(&dir, &["--resume"]);
    assert_same_files(&f.base(), &dir);
}

#[test]
fn reports_merge_folders_that_differ_only_in_seeds() {
    let f = fixture();
    let more = f.root.path().join("seed2");
    f.compare(&more, &["--base-seed", "2", "--seeds", "1"]);
    let merged = f.root.path().join("merged");
    afford_ok(&[
        "report",
        f.base().to_str().unwrap(),
        more.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    let seeds: std::collections::BTreeSet<String> = csv_rows(&merged.join("metrics.csv"))
        .into_iter()
        .map(|r| r["seed"].clone())
        .collect();
    assert_eq!(seeds.into_iter().collect::<Vec<_>>(), ["0", "1", "2"]);
    let aggregate = csv_rows(&merged.join("aggregate.csv"));
    assert!(
        aggregate.iter().all(|r| r["n"] == "3"),
        "three seeds in every cell"
    );
    assert!(
        std::fs::read_to_string(merged.join("summary.md"))
            .unwrap()
            .contains("Seeds: 0–2.")
    );

    let output = afford(&[
        "report",
        f.base().to_str().unwrap(),
        more.to_str().unwrap(),
        "--out",
        more.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("one of the merged folders"));

    let longer = f.root.path().join("longer");
    f.compare(&longer, &["--trials", "4", "--seeds", "1"]);
    let output = afford(&[
        "report",
        f.base().to_str().unwrap(),
        longer.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(2));
    let err = String::from_utf8_lossy(&output.stderr);
    assert!(err.contains("'trials'"), "{err}");

    // Folders whose metric names differ (here a battery renamed in one of them) are refused,
    // naming the first difference.
    let renamed = f.root.path().join("renamed");
    copy_dir(&more, &renamed);
    let metrics = std::fs::read_to_string(renamed.join("metrics.csv")).unwrap();
    std::fs::write(
        renamed.join("metrics.csv"),
        metrics.replace("eval/known/", "eval/train/"),
    )
    .unwrap();
    let merged = f.root.path().join("merged_renamed");
    refused(
        &[
            "report",
            f.base().to_str().unwrap(),
            renamed.to_str().unwrap(),
            "--out",
            merged.to_str().unwrap(),
        ],
        &["the metric names differ: 'eval/known/ece' is in"],
    );
    assert!(!merged.exists(), "nothing written for a refused merge");
}

#[test]
fn bad_input_is_refused_in_one_line_and_overwrites_nothing() {
    let f = fixture();
    let scratch = f.root.path().join("bad");
    let out = scratch.join("out");
    let out = out.to_str().unwrap();
    refused(&["compare", "--seeds", "0", "--out", out], &["--seeds 0"]);
    refused(
        &["compare", "--trials", "-3", "--out", out],
        &["--trials -3"],
    );
    refused(
        &["compare", "--strategies", "random,bogus", "--out", out],
        &["unknown strategy 'bogus'; known: random, greedy, thompson"],
    );
    refused(&["compare", "--resume"], &["--resume needs --out"]);
    std::fs::create_dir_all(&scratch).unwrap();
    let bad = scratch.join("bad.toml");
    std::fs::write(&bad, "seeds = 2\n[battery]\nposes = 1\ncolour = 3\n").unwrap();
    refused(
        &["compare", "--config", bad.to_str().unwrap(), "--out", out],
        &["bad.toml:4:"],
    );
    std::fs::write(&bad, "seeds = 2\n\n[battery]\nposes = 0\n").unwrap();
    refused(
        &["compare", "--config", bad.to_str().unwrap(), "--out", out],
        &["bad.toml:4: battery[0].poses"],
    );
    for (text, expected) in [
        (
            "[[battery]]\nname = \"novel\"\n[[battery]]\nname = \"k\"\nobjects = []\n",
            "bad.toml:5: battery[1].objects = []: the list is empty",
        ),
        (
            "[[battery]]\nname = \"novel\"\n[[battery]]\nname = \"k\"\nobjects = [\"mugg\"]\n",
            "bad.toml:5: battery[1].objects: ",
        ),
        (
            "[[battery]]\nname = \"a\"\n[[battery]]\nname = \"a\"\n",
            "bad.toml:4: battery[1].name = a: appears twice",
        ),
        (
            "[[battery]]\nname = \"no vel\"\n",
            "bad.toml:2: battery[0].name = no vel: must be",
        ),
    ] {
        std::fs::write(&bad, text).unwrap();
        refused(
            &["compare", "--config", bad.to_str().unwrap(), "--out", out],
            &[expected],
        );
    }
    std::fs::write(&bad, "[[strategies]]\nname = \"x\"\nkind = \"ucbb\"\n").unwrap();
    refused(
        &["compare", "--config", bad.to_str().unwrap(), "--out", out],
        &["ucbb"],
    );
    assert!(!Path::new(out).exists(), "nothing written for bad input");

    // A folder holding a comparison is neither overwritten nor resumed with another config.
    let base = f.base();
    let before: Vec<Vec<u8>> = deterministic_files(&base).iter().map(|p| read(p)).collect();
    let common = f.args(&base, &[]);
    let common = strs(&common);
    refused(&common, &["--resume"]);
    let mut other = common.clone();
    other.extend(["--resume", "--trials", "5"]);
    refused(&other, &["'trials'"]);
    let after: Vec<Vec<u8>> = deterministic_files(&base).iter().map(|p| read(p)).collect();
    assert!(before == after, "a refused command changed the folder");
}

#[test]
fn a_baseline_naming_no_strategy_is_refused_with_its_line() {
    let scratch = fixture().root.path().join("bad_baseline");
    std::fs::create_dir_all(&scratch).unwrap();
    let bad = scratch.join("bad.toml");
    std::fs::write(&bad, "seeds = 2\n[analysis]\nbaseline = \"randon\"\n").unwrap();
    let out = scratch.join("out");
    refused(
        &["compare", "--config", arg(&bad), "--out", arg(&out)],
        &["bad.toml:3: analysis.baseline = randon: names no strategy"],
    );
    assert!(!out.exists(), "nothing written for bad input");
}

#[test]
fn a_report_refuses_a_truncated_or_non_finite_metrics_csv() {
    let base = fixture().base();
    let text = String::from_utf8(read(&base.join("metrics.csv"))).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let last_value = lines[lines.len() - 1].rsplit_once(',').unwrap().0;
    let cases = [
        (
            "cut",
            text[..text.len() - 2].to_string(),
            format!("metrics.csv:{}: truncated", lines.len()),
        ),
        (
            "short",
            format!("{}\n", lines[..lines.len() - 1].join("\n")),
            "incomplete".to_string(),
        ),
        (
            "nan",
            format!(
                "{}\n{last_value},NaN\n",
                lines[..lines.len() - 1].join("\n")
            ),
            format!(
                "metrics.csv:{}: value = NaN: not a finite number",
                lines.len()
            ),
        ),
    ];
    for (name, metrics, expected) in cases {
        let dir = fixture().root.path().join(format!("report_{name}"));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::copy(base.join("config.toml"), dir.join("config.toml")).unwrap();
        std::fs::write(dir.join("metrics.csv"), metrics).unwrap();
        refused(&["report", arg(&dir)], &[&expected]);
        assert!(
            !dir.join("aggregate.csv").exists(),
            "{name}: a refused report wrote"
        );
    }
}

#[test]
fn the_embedded_default_is_printed_and_loads_back() {
    let output = afford_ok(&["compare", "--print-config"]);
    let text = String::from_utf8(output.stdout).unwrap();
    assert!(text.contains("seeds = 11") && text.contains("name = \"paper\""));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("default.toml");
    std::fs::write(&path, &text).unwrap();
    let output = afford_ok(&[
        "compare",
        "--config",
        path.to_str().unwrap(),
        "--seeds",
        "3",
        "--print-config",
    ]);
    let resolved = String::from_utf8(output.stdout).unwrap();
    assert!(resolved.contains("seeds = 3"), "{resolved}");
}

/// The shape in a `.npy` header and the `float64` values after it.
fn npy_f64(path: &Path) -> (String, Vec<f64>) {
    let bytes = read(path);
    let header_len = usize::from(u16::from_le_bytes([bytes[8], bytes[9]]));
    let header = std::str::from_utf8(&bytes[10..10 + header_len]).unwrap();
    assert!(header.contains("'descr': '<f8'"), "{header}");
    let shape = header.split("'shape': ").nth(1).unwrap();
    let shape = shape[..=shape.find(')').unwrap()].to_string();
    let values = bytes[10 + header_len..]
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect();
    (shape, values)
}

#[test]
fn batteries_export_with_consistent_shapes_and_a_run_model_scores_its_last_checkpoint() {
    let f = fixture();
    let scratch = tempfile::tempdir().unwrap();
    let out = scratch.path().join("export");
    let (config, cache) = (f.config(), f.cache());
    let common = ["--config", arg(&config), "--cache", arg(&cache)];
    let export = [&["battery", "export"][..], &common, &["--out", arg(&out)]].concat();
    stdout_json(&afford_ok(&export));
    for name in ["novel", "known"] {
        let dir = out.join(name);
        let rows = csv_rows(&dir.join("candidates.csv"));
        assert_eq!(csv_rows(&dir.join("features.csv")).len(), 151);
        let (shape, _) = npy_f64(&dir.join("descriptors.npy"));
        assert_eq!(shape, format!("({}, 151)", rows.len()));
        let (shape, truth) = npy_f64(&dir.join("truth.npy"));
        assert_eq!(shape, format!("({},)", rows.len()));
        let p: Vec<f64> = rows.iter().map(|r| r["p"].parse().unwrap()).collect();
        assert_eq!(p, truth);
    }
    // A run's model.json is its model after the final refit; without one (as in the default,
    // whose last scheduled fit sees every trial) it is the model of the last checkpoint.
    let no_final_fit = write_file(
        scratch.path(),
        "no-final-fit.toml",
        &tiny().replace("first = 4", "first = 4\nfinal_fit = false"),
    );
    let compared = scratch.path().join("compare");
    let [config_arg, out_arg] = [&no_final_fit, &compared].map(|p| arg(p));
    let run_args = [
        "compare",
        "--config",
        config_arg,
        "--cache",
        arg(&cache),
        "--seeds",
        "1",
    ];
    afford_ok(&[&run_args[..], &["--out", out_arg]].concat());
    for run in ["random__0", "ucb-k1__0"] {
        let dir = compared.join("runs").join(run);
        let model = dir.join("model.json");
        let scored = stdout_json(&afford_ok(
            &[&["eval", "--model", arg(&model)][..], &run_args[1..5]].concat(),
        ));
        let rows = csv_rows(&dir.join("checkpoints.csv"));
        let last = rows
            .iter()
            .map(|r| r["trials"].parse::<u64>().unwrap())
            .max();
        let expected: BTreeMap<&str, f64> = rows
            .iter()
            .filter(|r| r["trials"].parse::<u64>().ok() == last && r["metric"].starts_with("eval/"))
            .map(|r| (r["metric"].as_str(), r["value"].parse().unwrap()))
            .collect();
        assert_eq!(expected.len(), 8);
        let got: BTreeMap<&str, f64> = scored
            .as_object()
            .unwrap()
            .iter()
            .map(|(k, v)| (k.as_str(), v.as_f64().unwrap()))
            .collect();
        assert_eq!(got, expected, "{run}");
    }
    refused(&export, &["exists and is not empty"]);
    let missing = scratch.path().join("missing.json");
    refused(
        &[&["eval", "--model", arg(&missing)][..], &common].concat(),
        &["missing.json"],
    );
    let depth = scratch.path().join("depth.toml");
    let text = format!(
        "{}\n[explore.features]\nchannels = [\"saturation\", \"depth\"]\n",
        tiny()
    );
    std::fs::write(&depth, text).unwrap();
    let model = f.base().join("runs").join("random__0").join("model.json");
    let wrong = [
        "eval",
        "--model",
        arg(&model),
        "--config",
        arg(&depth),
        "--cache",
        arg(&cache),
    ];
    refused(&wrong, &["model.json", "has 151 features", "novel 302"]);
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}
