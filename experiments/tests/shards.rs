//! A comparison split in phases, as a batch system runs it, on one machine: `afford compare
//! --only battery`, then `--shard 1/3`, `2/3` and `3/3` one after another, then `afford report`
//! of the three folders gives the same `metrics.csv`, `aggregate.csv`, `summary.md`,
//! `battery.json`, `config.toml` and figures (SVG and PNG) as one `afford compare`, byte for
//! byte; bad shard forms and incomplete or repeated sets of shards are refused in one line. And
//! the library's pieces for schedulers without a shared folder: units run apart into bytes, then
//! stored into one folder, give the same folder as one `afford compare`.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use afford_tests::{TINY_HEAD, afford_ok, arg, files_under, refused};

/// A scratch folder with the tiny config, the battery phase's cache, the three shards, their
/// merge, and one whole comparison (all run once for every test).
struct Fixture {
    root: tempfile::TempDir,
}

impl Fixture {
    fn path(&self, name: &str) -> PathBuf {
        self.root.path().join(name)
    }
    fn config(&self) -> PathBuf {
        self.path("tiny.toml")
    }
    fn cache(&self) -> PathBuf {
        self.path("cache")
    }
    fn shard(&self, k: usize) -> PathBuf {
        self.path(&format!("shard{k}"))
    }
    /// `afford compare` on the tiny config and the shared cache, followed by `extra`.
    fn compare(&self, extra: &[&str]) -> Vec<String> {
        let (config, cache) = (self.config(), self.cache());
        ["compare", "--config", arg(&config), "--cache", arg(&cache)]
            .into_iter()
            .chain(extra.iter().copied())
            .map(String::from)
            .collect()
    }
}

fn strs(args: &[String]) -> Vec<&str> {
    args.iter().map(String::as_str).collect()
}

fn fixture() -> &'static Fixture {
    static FIXTURE: OnceLock<Fixture> = OnceLock::new();
    FIXTURE.get_or_init(|| {
        let f = Fixture {
            root: tempfile::tempdir().unwrap(),
        };
        std::fs::write(f.config(), afford_tests::tiny_compare(TINY_HEAD)).unwrap();
        let built = afford_ok(&strs(&f.compare(&["--only", "battery"])));
        let lines = String::from_utf8(built.stdout).unwrap();
        assert_eq!(lines.lines().count(), 2, "one line per battery: {lines}");
        assert!(!f.path("runs").exists(), "the battery phase wrote a folder");
        for k in 1..=3 {
            let (shard, out) = (format!("{k}/3"), f.shard(k));
            let args = f.compare(&["--shard", &shard, "--out", arg(&out), "--jobs", "1"]);
            afford_ok(&strs(&args));
        }
        let merged = f.path("merged");
        let shards = [f.shard(1), f.shard(2), f.shard(3)];
        let mut report = vec!["report"];
        report.extend(shards.iter().map(|s| arg(s)));
        report.extend(["--out", arg(&merged)]);
        afford_ok(&report);
        let whole = f.path("whole");
        afford_ok(&strs(&f.compare(&["--out", arg(&whole), "--jobs", "2"])));
        f
    })
}

/// The files under `dir`, relative, sorted.
fn files(dir: &Path) -> Vec<PathBuf> {
    files_under(dir).into_keys().collect()
}

#[test]
fn merged_shards_equal_one_compare_byte_for_byte() {
    let f = fixture();
    let (merged, whole) = (f.path("merged"), f.path("whole"));
    let mut compared = vec![
        PathBuf::from("metrics.csv"),
        PathBuf::from("aggregate.csv"),
        PathBuf::from("summary.md"),
        PathBuf::from("battery.json"),
        PathBuf::from("config.toml"),
    ];
    let figures: Vec<PathBuf> = files(&whole.join("figures"))
        .into_iter()
        .map(|p| Path::new("figures").join(p))
        .collect();
    assert!(
        figures
            .iter()
            .any(|p| p.extension().is_some_and(|e| e == "svg"))
    );
    assert!(
        figures
            .iter()
            .any(|p| p.extension().is_some_and(|e| e == "png"))
    );
    compared.extend(figures);
    for name in &compared {
        let (a, b) = (
            std::fs::read(whole.join(name)),
            std::fs::read(merged.join(name)),
        );
        assert_eq!(a.unwrap(), b.unwrap(), "{} differs", name.display());
    }
    // Each run's folder is the one the whole comparison wrote, in exactly one shard.
    for run in files(&whole.join("runs"))
        .iter()
        .filter(|p| !p.ends_with("meta.json"))
    {
        let holders: Vec<PathBuf> = (1..=3)
            .map(|k| f.shard(k).join("runs").join(run))
            .filter(|p| p.exists())
            .collect();
        assert_eq!(holders.len(), 1, "{}", run.display());
        let (a, b) = (
            std::fs::read(&holders[0]),
            std::fs::read(whole.join("runs").join(run)),
        );
        assert_eq!(a.unwrap(), b.unwrap(), "{} differs", run.display());
    }
}

#[test]
fn units_are_dealt_round_robin_and_recorded() {
    let f = fixture();
    let record = |k: usize| -> serde_json::Value {
        let text = std::fs::read_to_string(f.shard(k).join("shard.json")).unwrap();
        serde_json::from_str(&text).unwrap()
    };
    let runs = |k| record(k)["runs"].clone();
    assert_eq!(runs(1), serde_json::json!(["random__0", "ucb-k1__1"]));
    assert_eq!(runs(2), serde_json::json!(["random__1"]));
    assert_eq!(runs(3), serde_json::json!(["ucb-k1__0"]));
    assert_eq!(
        record(2)["shard"],
        serde_json::json!({"index": 2, "count": 3})
    );
    // A shard holds no report: only `afford report` of the set writes one.
    assert!(!f.shard(1).join("aggregate.csv").exists());
}

#[test]
fn bad_shard_forms_are_refused_writing_nothing() {
    let f = fixture();
    let out = f.path("refused");
    for (shard, needle) in [
        ("0/2", "expected K/N"),
        ("3/2", "expected K/N"),
        ("1/0", "expected K/N"),
        ("junk", "expected K/N"),
        ("1/5", "at most the number of runs"),
    ] {
        let args = f.compare(&["--shard", shard, "--out", arg(&out)]);
        refused(&strs(&args), &[&format!("--shard {shard}"), needle]);
        assert!(!out.exists(), "--shard {shard} wrote {}", out.display());
    }
    let args = f.compare(&["--only", "battery", "--out", arg(&out)]);
    refused(&strs(&args), &["--out does not apply"]);
    refused(&strs(&f.compare(&["--only", "runs"])), &["--only runs"]);
    // A shard folder is resumed as that shard only.
    let shard = f.shard(1);
    let args = f.compare(&["--shard", "2/3", "--out", arg(&shard), "--resume"]);
    refused(&strs(&args), &["holds shard 1/3, not 2/3"]);
    assert!(!out.exists());
}

#[test]
fn incomplete_repeated_or_foreign_sets_of_shards_are_refused() {
    let f = fixture();
    let out = f.path("report-refused");
    let (one, two, three) = (f.shard(1), f.shard(2), f.shard(3));
    let (one, two, three) = (arg(&one), arg(&two), arg(&three));
    refused(
        &["report", one, three, "--out", arg(&out)],
        &["run random__1 is in no shard folder"],
    );
    refused(
        &["report", one, two, three, one, "--out", arg(&out)],
        &["run random__0 is in two shard folders"],
    );
    let whole = f.path("whole");
    refused(
        &["report", one, two, arg(&whole), "--out", arg(&out)],
        &["not a shard folder"],
    );
    // A shard of another configuration (more trials) is not part of the set.
    let other = f.path("other.toml");
    let text = afford_tests::tiny_compare(&TINY_HEAD.replace("trials = 6", "trials = 7"));
    std::fs::write(&other, text).unwrap();
    let foreign = f.path("foreign2");
    let (cache, config) = (f.cache(), other.clone());
    afford_ok(&[
        "compare",
        "--config",
        arg(&config),
        "--cache",
        arg(&cache),
        "--shard",
        "2/3",
        "--out",
        arg(&foreign),
    ]);
    refused(
        &["report", one, arg(&foreign), three, "--out", arg(&out)],
        &["configurations differ at key 'trials'"],
    );
    // A shard scored on another battery (its battery.json edited) is refused, naming it.
    let edited = f.path("edited2");
    for (name, bytes) in files_under(&f.shard(2)) {
        let path = edited.join(&name);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        let text = String::from_utf8_lossy(&bytes);
        let bytes = if name == Path::new("battery.json") {
            text.replacen("\"scenes\": ", "\"scenes\": 1", 1)
                .into_bytes()
        } else {
            bytes
        };
        std::fs::write(path, bytes).unwrap();
    }
    let line = refused(
        &["report", one, arg(&edited), three, "--out", arg(&out)],
        &["edited2", "battery.json differs"],
    );
    assert!(line.contains("different batteries"), "{line}");
    assert!(!out.exists());
}

/// The pieces a cluster scheduler without a shared folder uses (the Ray sweep): each unit run
/// alone from its batteries' cache-file bytes into files in memory, then every result stored
/// into a new comparison folder, which is the one `afford compare` writes.
#[test]
fn units_run_apart_and_stored_give_the_folder_of_one_compare() {
    use afford_experiments::compare::battery::{Cached, cache_path, from_cache_bytes};
    use afford_experiments::compare::config::{Overrides, resolve};
    use afford_experiments::compare::runner::{
        self, Options, run_unit_files, run_with_results, unit_world,
    };
    use afford_experiments::compare::units::run_units;

    let f = fixture();
    let (config, _) = resolve(Some(&f.config()), &Overrides::default()).unwrap();
    let worlds: Vec<Vec<_>> = config
        .worlds()
        .iter()
        .map(|world| {
            world
                .specs
                .iter()
                .map(|spec| {
                    let (key, material) = spec.key().unwrap();
                    let bytes = std::fs::read(cache_path(&f.cache(), &key)).unwrap();
                    match from_cache_bytes(&bytes, &material, &key).unwrap() {
                        Cached::Valid(battery) => battery,
                        other => panic!("battery {key}: {other:?}"),
                    }
                })
                .collect()
        })
        .collect();
    let results: Vec<_> = run_units(&config)
        .iter()
        .map(|unit| {
            let batteries = &worlds[unit_world(&config, unit.entry)];
            run_unit_files(&config, &unit.id, batteries, None).unwrap()
        })
        .collect();
    let whole = f.path("whole");
    for result in &results {
        for (name, bytes) in result
            .files
            .iter()
            .filter(|(p, _)| !p.ends_with("meta.json"))
        {
            let path = whole.join("runs").join(&result.id).join(name);
            assert_eq!(&std::fs::read(&path).unwrap(), bytes, "{}", path.display());
        }
    }
    let assembled = f.path("assembled");
    let options = Options {
        out: &assembled,
        cache: &f.cache(),
        resume: false,
        jobs: 1,
        python: None,
    };
    run_with_results(&config, &options, &results).unwrap();
    let same: Vec<PathBuf> = files(&whole)
        .into_iter()
        .filter(|p| !p.ends_with("meta.json") && !p.ends_with(".lock"))
        .collect();
    assert_eq!(
        same,
        files(&assembled)
            .into_iter()
            .filter(|p| !p.ends_with("meta.json"))
            .collect::<Vec<_>>()
    );
    for name in &same {
        let (a, b) = (
            std::fs::read(whole.join(name)),
            std::fs::read(assembled.join(name)),
        );
        assert_eq!(a.unwrap(), b.unwrap(), "{} differs", name.display());
    }
    // A result that is no unit of the comparison is refused, naming it.
    let mut stray = results[0].clone();
    stray.id = "greedy__9".into();
    let stray_out = f.path("stray");
    let options = Options {
        out: &stray_out,
        ..options
    };
    let error = runner::run_with_results(&config, &options, &[stray]).unwrap_err();
    assert!(
        error.to_string().contains("unit result greedy__9"),
        "{error}"
    );
    assert!(!stray_out.exists(), "a refused result wrote a folder");
}
