//! End to end: the last checkpoint of a comparison's run is scored on the model its `model.json` saves, after `Explorer::finish()`'s final refit, so `afford eval --model` of that file prints the checkpoint's row byte for byte.

use afford_tests::{afford_ok, arg};

/// One entry × 1 seed × 6 trials; the refit schedule (4, 8, … points) leaves the last 2 points
/// to the final refit, the case where the last row used to be scored on the stale model.
const HEAD: &str = r#"
seeds = 1
trials = 6
checkpoints = [0, 3, 6]

[[strategies]]
name = "thompson"
"#;

#[test]
fn the_last_checkpoint_is_afford_eval_of_the_saved_model() {
    let root = tempfile::tempdir().unwrap();
    let config = root.path().join("last.toml");
    std::fs::write(&config, afford_tests::tiny_compare(HEAD)).unwrap();
    let (out, cache) = (root.path().join("out"), root.path().join("cache"));
    afford_ok(&[
        "compare",
        "--config",
        arg(&config),
        "--cache",
        arg(&cache),
        "--out",
        arg(&out),
    ]);
    let run = out.join("runs").join("thompson__0");
    // The final refit happened: the run's own metrics record a fit on all 6 points, which the
    // schedule (4, 8) does not make.
    let metrics = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
    assert!(metrics.contains("\n6,model/points,6\n"), "{metrics}");
    assert!(metrics.contains("\n6,model/loo_loss,"), "{metrics}");

    let model = run.join("model.json");
    let eval = afford_ok(&[
        "eval",
        "--model",
        arg(&model),
        "--config",
        arg(&config),
        "--cache",
        arg(&cache),
    ]);
    let printed = String::from_utf8(eval.stdout).unwrap();
    let printed = printed.trim();
    let body = printed
        .strip_prefix('{')
        .and_then(|b| b.strip_suffix('}'))
        .unwrap_or_else(|| panic!("not one JSON object: {printed}"));
    // Each `"name":value` pair as afford eval prints it, against the checkpoint row's text.
    let pairs: Vec<(&str, &str)> = body
        .split(',')
        .map(|pair| {
            let (name, value) = pair.split_once(':').unwrap();
            (name.trim_matches('"'), value)
        })
        .collect();
    assert_eq!(pairs.len(), 8, "{printed}");
    let checkpoints = std::fs::read_to_string(run.join("checkpoints.csv")).unwrap();
    for (name, value) in &pairs {
        let row = format!("\n0,6,{name},{value}\n");
        assert!(
            checkpoints.contains(&row),
            "{name}: afford eval prints {value}, checkpoints.csv has\n{checkpoints}"
        );
    }
    // The aggregate table of the comparison carries the same final values.
    let all = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    for (name, value) in &pairs {
        assert!(
            all.contains(&format!("\nthompson,0,6,{name},{value}\n")),
            "{name}"
        );
    }
}
