//! The Bayesian logistic model end to end: `afford learner fit --model bayes-logistic` →
//! `afford learner predict --model`, a run of `afford explore` learning with it, `afford eval`
//! of that run's model, and each bad input (exit code 2, one line naming the file, key or
//! value, nothing written).

use std::path::Path;

use afford_tests::{
    TINY_HEAD, afford, afford_ok, arg, assert_refusal, refused, stdout_json, tiny_compare,
    write_file,
};

/// A small planted training set: success mostly above `x0 = 0.3`, `x1` noise.
fn training_text() -> String {
    let mut text = String::from("x0,x1,successes,failures\n");
    for i in 0..40 {
        let x0 = -2.0 + 0.1 * i as f64;
        let x1 = ((i * 7) % 11) as f64 / 3.0;
        let success = if x0 > 0.3 { i % 5 != 0 } else { i % 4 == 0 };
        text.push_str(&format!(
            "{x0},{x1},{},{}\n",
            u8::from(success),
            u8::from(!success)
        ));
    }
    text
}

/// `afford learner fit --model bayes-logistic --train train --out out` with `extra`; its JSON.
fn fit(train: &Path, out: &Path, extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "learner",
        "fit",
        "--model",
        "bayes-logistic",
        "--train",
        arg(train),
        "--out",
        arg(out),
    ];
    args.extend_from_slice(extra);
    stdout_json(&afford_ok(&args))
}

fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

/// The rows of a predictions CSV after its header, as `[alpha, beta, mean, var]`.
fn predictions(path: &Path) -> Vec<[f64; 4]> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("alpha,beta,mean,var"));
    lines
        .map(|line| {
            let v: Vec<f64> = line.split(',').map(|f| f.parse().unwrap()).collect();
            [v[0], v[1], v[2], v[3]]
        })
        .collect()
}

#[test]
fn fit_then_predict_gives_beta_moments_and_records_the_model() {
    let dir = tempfile::tempdir().unwrap();
    let train = write_file(dir.path(), "train.csv", &training_text());
    let query = write_file(
        dir.path(),
        "query.csv",
        "x0,x1\n1.5,1\n-1.5,2\n0.3,1\n100,100\n",
    );
    let model = dir.path().join("model.json");
    let printed = fit(&train, &model, &[]);
    assert_eq!(printed["model"], "bayes-logistic");
    assert_eq!(printed["points"], 40);
    assert_eq!(printed["prior_precision_rule"], "evidence");
    assert!(printed["prior_precision"].as_f64().unwrap() > 0.0);

    let file = read_json(&model);
    assert_eq!(file["model"], "bayes-logistic");
    assert_eq!(file["format"], "afford-bayes-logistic/1");
    assert_eq!(file["prior_precision"], printed["prior_precision"]);
    assert_eq!(file["standardizer"]["mean"].as_array().unwrap().len(), 2);
    // Intercept and two weights; the factor is 3 × 3.
    assert_eq!(file["mode"].as_array().unwrap().len(), 3);
    assert_eq!(file["factor"].as_array().unwrap().len(), 9);

    let out = dir.path().join("p.csv");
    afford_ok(&[
        "learner",
        "predict",
        "--model",
        arg(&model),
        "--query",
        arg(&query),
        "--out",
        arg(&out),
    ]);
    let rows = predictions(&out);
    assert_eq!(rows.len(), 4);
    for [alpha, beta, mean, var] in &rows {
        assert!(*alpha > 0.0 && *beta > 0.0, "{rows:?}");
        assert!(*mean > 0.0 && *mean < 1.0, "{rows:?}");
        assert!(*var > 0.0 && *var < mean * (1.0 - mean), "{rows:?}");
        // The Beta of the same two moments.
        assert!((alpha / (alpha + beta) - mean).abs() < 1e-12, "{rows:?}");
    }
    // The planted direction: high x0 succeeds more often than low x0.
    assert!(rows[0][2] > 0.6 && rows[1][2] < 0.4, "{rows:?}");
    // Far from the data the posterior is wider than near it.
    assert!(rows[3][3] > rows[2][3], "{rows:?}");
}

#[test]
fn a_fixed_prior_precision_is_recorded_in_the_model_file() {
    let dir = tempfile::tempdir().unwrap();
    let train = write_file(dir.path(), "train.csv", &training_text());
    let model = dir.path().join("model.json");
    let printed = fit(&train, &model, &["--prior-precision", "3"]);
    assert_eq!(printed["prior_precision_rule"], "fixed");
    assert_eq!(printed["prior_precision"].as_f64(), Some(3.0));
    assert_eq!(read_json(&model)["prior_precision"].as_f64(), Some(3.0));
    let evidence = dir.path().join("evidence.json");
    let chosen = fit(&train, &evidence, &["--prior-precision", "evidence"]);
    assert_eq!(chosen["prior_precision_rule"], "evidence");
    assert_ne!(chosen["prior_precision"].as_f64(), Some(3.0));
}

/// An `afford explore` config of `trials` Thompson trials learning with the logistic model,
/// refitted from the 4th trial, with `learner` added to its `[learner]` table.
fn explore_config(trials: usize, learner: &str) -> String {
    format!(
        "trials = {trials}\nseed = 1\n[strategy]\nname = \"thompson\"\n[refit]\nfirst = 4\n\
         [learner]\nmodel = \"bayes-logistic\"\n{learner}"
    )
}

#[test]
fn explore_learns_with_it_and_eval_scores_its_model() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let config = write_file(d, "explore.toml", &explore_config(8, ""));
    let run = d.join("run");
    let summary = stdout_json(&afford_ok(&[
        "explore",
        "--quiet",
        "--config",
        arg(&config),
        "--out",
        arg(&run),
    ]));
    assert_eq!(summary["trials"], 8);
    let model = run.join("model.json");
    let file = read_json(&model);
    assert_eq!(file["model"], "bayes-logistic");
    assert_eq!(file["data"]["d"], 151);
    let written = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(written.contains("model = \"bayes-logistic\""), "{written}");
    let metrics = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
    let precisions: Vec<f64> = metrics
        .lines()
        .filter_map(|l| l.split_once(",model/prior_precision,"))
        .map(|(_, v)| v.parse().unwrap())
        .collect();
    assert!(!precisions.is_empty(), "{metrics}");
    assert!(precisions.iter().all(|&p| p > 0.0 && p.is_finite()));
    assert!(metrics.contains(",model/neg_log_posterior,"), "{metrics}");
    // The last fit's λ is the model file's.
    assert_eq!(
        precisions.last().copied(),
        file["prior_precision"].as_f64(),
        "{metrics}"
    );

    // `afford eval` scores it on a tiny comparison's batteries.
    let compare = write_file(d, "tiny.toml", &tiny_compare(TINY_HEAD));
    let cache = d.join("cache");
    let eval = |model: &Path| {
        vec![
            "eval".to_string(),
            "--model".to_string(),
            arg(model).to_string(),
            "--config".to_string(),
            arg(&compare).to_string(),
            "--cache".to_string(),
            arg(&cache).to_string(),
        ]
    };
    let args = eval(&model);
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let scored = stdout_json(&afford_ok(&refs));
    for battery in ["novel", "known"] {
        for kind in ["greedy_p", "regret", "mse", "ece"] {
            let key = format!("eval/{battery}/{kind}");
            let value = scored[&key].as_f64();
            assert!(value.is_some_and(f64::is_finite), "{key}: {scored}");
        }
    }

    // A logistic model of another channel set, of the battery's 151 features: refused by its
    // channels before any battery is read, with no cache written.
    let mut depth = file.clone();
    depth["channels"] = serde_json::json!(["depth"]);
    let other = d.join("depth.json");
    std::fs::write(&other, serde_json::to_string(&depth).unwrap()).unwrap();
    let fresh = d.join("fresh-cache");
    let mut args = eval(&other);
    *args.last_mut().unwrap() = arg(&fresh).to_string();
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    refused(
        &refs,
        &["depth.json", "channels depth", "novel", "saturation"],
    );
    assert!(!fresh.exists(), "a refused eval wrote its cache");
    // And one of more features than the battery's (saturation and depth), by its count.
    let mut wide = file.clone();
    wide["channels"] = serde_json::json!(["saturation", "depth"]);
    let wider = d.join("wide.json");
    std::fs::write(&wider, serde_json::to_string(&wide).unwrap()).unwrap();
    let args = eval(&wider);
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    refused(&refs, &["wide.json", "channels saturation,depth"]);

    // Bad model files where a model is expected, by predict and by eval.
    let query = write_file(d, "query.csv", "x0\n0\n");
    let edited = |name: &str, edit: &dyn Fn(&mut serde_json::Value)| {
        let mut value = file.clone();
        edit(&mut value);
        let path = d.join(name);
        std::fs::write(&path, serde_json::to_string_pretty(&value).unwrap()).unwrap();
        path
    };
    let forest = edited("forest.json", &|v| v["model"] = "forest".into());
    let short = edited("short.json", &|v| {
        v["factor"].as_array_mut().unwrap().pop();
    });
    let entries = file["factor"].as_array().unwrap().len();
    let (expected, found) = (
        format!("expected {entries} values"),
        format!("found {}", entries - 1),
    );
    let cases: [(&Path, &[&str]); 2] = [
        (
            &forest,
            &["forest.json", "model = \"forest\"", "not a model family"],
        ),
        (&short, &["short.json", "factor", &expected, &found]),
    ];
    for (path, needles) in cases {
        let out = d.join("p.csv");
        refused(
            &[
                "learner",
                "predict",
                "--model",
                arg(path),
                "--query",
                arg(&query),
                "--out",
                arg(&out),
            ],
            needles,
        );
        assert!(!out.exists());
        let mut args = eval(path);
        *args.last_mut().unwrap() = arg(&fresh).to_string();
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        refused(&refs, needles);
        assert!(!fresh.exists());
    }
}

#[test]
fn bad_names_and_precisions_are_refused_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let train = write_file(d, "train.csv", &training_text());
    let out = d.join("m.json");
    let fit_with = |extra: &[&str], needles: &[&str]| {
        let mut args = vec!["learner", "fit", "--train", arg(&train), "--out", arg(&out)];
        args.extend_from_slice(extra);
        assert_refusal(&afford(&args), needles, &format!("{extra:?}"));
        assert!(!out.exists(), "{extra:?}: a model was written");
    };
    fit_with(
        &["--model", "forest"],
        &["--model forest", "not a model family"],
    );
    for bad in ["0", "-1", "nan", "inf", "-inf", "1e101"] {
        fit_with(
            &["--model", "bayes-logistic", "--prior-precision", bad],
            &[&format!("--prior-precision {bad}:"), "finite and positive"],
        );
    }
    fit_with(
        &["--model", "bayes-logistic", "--prior-precision", "lots"],
        &["--prior-precision lots", "a positive number or evidence"],
    );
    // The smoothed Beta has no prior precision.
    fit_with(
        &["--prior-precision", "3"],
        &["--prior-precision 3", "bayes-logistic", "smoothed-beta"],
    );

    // The same in an `afford explore` config, refused before the run folder exists.
    let base = "trials = 4\nseed = 1\n[strategy]\nname = \"thompson\"\n[learner]\n";
    let cases: [(&str, String, &[&str]); 5] = [
        (
            "forest.toml",
            format!("{base}model = \"forest\"\n"),
            &["forest.toml:", "unknown variant `forest`", "bayes-logistic"],
        ),
        (
            "zero.toml",
            explore_config(4, "prior_precision = 0.0\n"),
            &["learner.prior_precision", "0e0", "finite and positive"],
        ),
        (
            "nan.toml",
            explore_config(4, "prior_precision = nan\n"),
            &["learner.prior_precision", "NaN", "finite and positive"],
        ),
        (
            "beta.toml",
            format!("{base}prior_precision = 1.0\n"),
            &["learner.prior_precision", "bayes-logistic", "smoothed-beta"],
        ),
        (
            "named_beta.toml",
            format!("{base}model = \"smoothed-beta\"\nprior_precision = 1.0\n"),
            &["learner.prior_precision", "bayes-logistic", "smoothed-beta"],
        ),
    ];
    for (name, text, needles) in cases {
        let config = write_file(d, name, &text);
        let run = d.join(format!("run-{name}"));
        refused(
            &[
                "explore",
                "--quiet",
                "--config",
                arg(&config),
                "--out",
                arg(&run),
            ],
            needles,
        );
        assert!(!run.exists(), "{name}: the run folder was written");
    }
}
