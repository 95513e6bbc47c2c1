//! `afford learner` end to end: the fit → model → predict round trip, the loo output, and each
//! bad input (exit code 2, one line on stderr naming the file and line, no output file).

use std::path::Path;

use afford_tests::{afford, afford_ok, arg, assert_refusal, write_file};

/// A small training set: two features, the first informative.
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

/// `afford learner predict --model M --query Q --out P`, which must succeed.
fn predict_from_model(model: &Path, query: &Path, out: &Path) {
    afford_ok(&[
        "learner",
        "predict",
        "--model",
        arg(model),
        "--query",
        arg(query),
        "--out",
        arg(out),
    ]);
}

#[test]
fn fit_model_predict_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let train = write_file(dir.path(), "train.csv", &training_text());
    let query = write_file(dir.path(), "query.csv", "x0,x1\n0.5,1\n-1.5,2\n100,100\n");
    let model = dir.path().join("model.json");
    let fit = afford_ok(&[
        "learner",
        "fit",
        "--train",
        arg(&train),
        "--seed",
        "3",
        "--out",
        arg(&model),
    ]);
    let fitted: serde_json::Value = serde_json::from_slice(&fit.stdout).unwrap();
    let weights: Vec<f64> = fitted["weights"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_f64().unwrap())
        .collect();
    assert_eq!(weights.len(), 2);
    assert!(fitted["active"].as_array().unwrap().contains(&0.into()));

    // Predicting from the model equals predicting from the data and the printed weights.
    let from_model = dir.path().join("p_model.csv");
    predict_from_model(&model, &query, &from_model);
    let w_file = write_file(
        dir.path(),
        "w.csv",
        &format!("{},{}\n", weights[0], weights[1]),
    );
    let from_data = dir.path().join("p_data.csv");
    afford_ok(&[
        "learner",
        "predict",
        "--train",
        arg(&train),
        "--weights",
        arg(&w_file),
        "--query",
        arg(&query),
        "--out",
        arg(&from_data),
    ]);
    let a = std::fs::read_to_string(&from_model).unwrap();
    assert_eq!(a, std::fs::read_to_string(&from_data).unwrap());
    let lines: Vec<&str> = a.lines().collect();
    assert_eq!(lines[0], "alpha,beta,mean,var");
    assert_eq!(lines.len(), 4);
    // The far query returns the prior.
    assert_eq!(lines[3], "1,1,0.5,0.08333333333333333");

    // loo at the fitted weights reproduces the fit's loss, bit for bit.
    let out = afford_ok(&[
        "learner",
        "loo",
        "--train",
        arg(&train),
        "--weights",
        arg(&w_file),
    ]);
    let loo: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(loo["loss"].as_f64(), fitted["loss"].as_f64());
    assert_eq!(loo["grad"].as_array().unwrap().len(), 2);
}

#[test]
fn a_model_failing_its_own_check_is_named_without_a_line() {
    let dir = tempfile::tempdir().unwrap();
    let train = write_file(dir.path(), "train.csv", &training_text());
    let model = dir.path().join("model.json");
    afford_ok(&[
        "learner",
        "fit",
        "--train",
        arg(&train),
        "--out",
        arg(&model),
    ]);
    let text = std::fs::read_to_string(&model).unwrap();
    let edited = text.replacen("\"afford-smoothed-beta/1\"", "\"bogus\"", 1);
    assert_ne!(edited, text, "the model's format tag moved");
    std::fs::write(&model, edited).unwrap();
    let query = write_file(dir.path(), "query.csv", "x0,x1\n0.5,1\n");
    let out = dir.path().join("p.csv");
    let args = [
        "learner",
        "predict",
        "--model",
        arg(&model),
        "--query",
        arg(&query),
        "--out",
        arg(&out),
    ];
    let expected = format!("{}: not a valid model: ", model.display());
    let line = assert_refusal(&afford(&args), &[&expected, "bogus"], "predict");
    assert!(!line.contains(":0:"), "{line}");
    let image = dir.path().join("i.png");
    let maps = [
        "map",
        "--model",
        arg(&model),
        "--image",
        arg(&image),
        "--out",
        arg(&out),
    ];
    assert_refusal(&afford(&maps), &[&expected], "map");
}

#[test]
fn spreadsheet_and_r_files_give_the_same_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let text = training_text();
    let plain = write_file(d, "plain.csv", &text);
    // A spreadsheet's byte-order mark and CRLF lines; R's write.csv quotes its header.
    let spreadsheet = format!("\u{feff}{}", text.replace('\n', "\r\n"));
    let r_header = "\"x0\",\"x1\",\"successes\",\"failures\"";
    let r_style = text.replacen("x0,x1,successes,failures", r_header, 1);
    let w = write_file(d, "w.csv", "\u{feff}\"w0\",\"w1\"\n0.5,2\n");
    let loo = |train: &Path| {
        afford_ok(&[
            "learner",
            "loo",
            "--train",
            arg(train),
            "--weights",
            arg(&w),
        ])
    };
    let expected = loo(&plain).stdout;
    for (name, text) in [("spreadsheet.csv", spreadsheet), ("r.csv", r_style)] {
        let path = write_file(d, name, &text);
        assert_eq!(loo(&path).stdout, expected, "{name}");
    }
}

#[test]
fn standardized_fit_and_prior_option() {
    let dir = tempfile::tempdir().unwrap();
    let train = write_file(dir.path(), "train.csv", &training_text());
    let model = dir.path().join("m.json");
    afford_ok(&[
        "learner",
        "fit",
        "--train",
        arg(&train),
        "--standardize",
        "--prior",
        "2,3",
        "--restarts",
        "2",
        "--out",
        arg(&model),
    ]);
    let text = std::fs::read_to_string(&model).unwrap();
    assert!(text.contains("\"standardizer\": {"));
    let query = write_file(dir.path(), "q.csv", "x0,x1\n1e9,0\n");
    let pred = dir.path().join("p.csv");
    predict_from_model(&model, &query, &pred);
    assert!(
        std::fs::read_to_string(&pred)
            .unwrap()
            .contains("\n2,3,0.4,")
    );
}

#[test]
fn loo_sample_option() {
    let dir = tempfile::tempdir().unwrap();
    let train = write_file(dir.path(), "train.csv", &training_text());
    let fit = |sample: &str, name: &str| {
        let model = dir.path().join(name);
        let out = afford_ok(&[
            "learner",
            "fit",
            "--train",
            arg(&train),
            "--restarts",
            "2",
            "--loo-sample",
            sample,
            "--out",
            arg(&model),
        ]);
        let stdout = String::from_utf8(out.stdout).unwrap();
        (stdout, std::fs::read_to_string(&model).unwrap())
    };
    let (out, model) = fit("20", "sampled.json");
    let record = "\"loo_sample\": {\n    \"points\": 20,\n    \"of\": 40,\n    \"seed\": 0\n  }";
    assert!(model.contains(record), "{model}");
    assert!(out.contains("\"loo_sample\""), "{out}");
    for exact in ["all", "0", "auto", "40"] {
        let (out, model) = fit(exact, "exact.json");
        assert!(!model.contains("loo_sample") && !out.contains("loo_sample"));
    }
    for bad in ["many", "2.5"] {
        assert_bad(
            dir.path(),
            &[
                "learner",
                "fit",
                "--train",
                arg(&train),
                "--loo-sample",
                bad,
            ],
            &["--loo-sample", bad],
        );
    }
}

#[test]
fn groups_option_leaves_one_group_out() {
    let dir = tempfile::tempdir().unwrap();
    let train = write_file(dir.path(), "train.csv", &training_text());
    let rows = training_text().lines().count() - 1;
    let labels: String = (0..rows).map(|i| format!("object{}\n", i % 4)).collect();
    let groups = write_file(dir.path(), "groups.csv", &format!("group\n{labels}"));
    let own: String = (0..rows).map(|i| format!("{i}\n")).collect();
    let singletons = write_file(dir.path(), "own.csv", &format!("group\n{own}"));
    let fit = |extra: &[&str], name: &str| {
        let model = dir.path().join(name);
        let mut args = vec!["learner", "fit", "--train", arg(&train), "--restarts", "2"];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", arg(&model)]);
        afford_ok(&args);
        std::fs::read_to_string(&model).unwrap()
    };
    let plain = fit(&[], "plain.json");
    assert_eq!(fit(&["--groups", arg(&singletons)], "own.json"), plain);
    assert_ne!(fit(&["--groups", arg(&groups)], "grouped.json"), plain);
    let short = write_file(dir.path(), "short.csv", "group\na\nb\n");
    let fields = write_file(dir.path(), "fields.csv", "group,x\na,1\n");
    let cases: [(&Path, &[&str]); 2] = [
        (
            &short,
            &["short.csv", &format!("2 groups for {rows} training rows")],
        ),
        (&fields, &["fields.csv:1:", "header must be group"]),
    ];
    for (file, expect) in cases {
        let args = [
            "learner",
            "fit",
            "--train",
            arg(&train),
            "--groups",
            arg(file),
        ];
        assert_bad(dir.path(), &args, expect);
    }
}

/// Runs `args` (with `{dir}` replaced and `--out` appended) and checks the bad-input
/// contract: exit code 2, one line on stderr holding every `expect` part, no output file.
fn assert_bad(dir: &Path, args: &[&str], expect: &[&str]) {
    let out_file = dir.join("out.file");
    let _ = std::fs::remove_file(&out_file);
    let mut full: Vec<String> = args.iter().map(|a| a.replace("{dir}", arg(dir))).collect();
    full.push("--out".into());
    full.push(arg(&out_file).into());
    let refs: Vec<&str> = full.iter().map(String::as_str).collect();
    assert_refusal(&afford(&refs), expect, &format!("{args:?}"));
    assert!(!out_file.exists(), "{args:?}: an output file was written");
}

#[test]
fn bad_training_files() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let w = write_file(d, "w.csv", "1,1\n");
    write_file(d, "q.csv", "x0,x1\n0,0\n");
    let header = "x0,x1,successes,failures\n";
    let cases: &[(&str, String, &[&str])] = &[
        (
            "ragged.csv",
            format!("{header}1,2,1,0\n1,2,1\n"),
            &["ragged.csv:3:", "fields"],
        ),
        (
            "noheader.csv",
            "1,2,1,0\n".into(),
            &["noheader.csv:1:", "header"],
        ),
        (
            "badheader.csv",
            "x0,y1,successes,failures\n1,2,1,0\n".into(),
            &["badheader.csv:1:", "'y1'"],
        ),
        ("empty.csv", String::new(), &["empty.csv:1:", "header"]),
        (
            "nan.csv",
            format!("{header}1,2,1,0\nNaN,2,1,0\n"),
            &["nan.csv:3:", "x0", "not finite"],
        ),
        (
            "inf.csv",
            format!("{header}1,inf,1,0\n"),
            &["inf.csv:2:", "x1", "not finite"],
        ),
        (
            "text.csv",
            format!("{header}1,abc,1,0\n"),
            &["text.csv:2:", "not a number"],
        ),
        (
            "rstyle.csv",
            "\u{feff}\"x0\",\"x1\",\"successes\",\"failures\"\n1,2,1,0\n\n1,abc,1,0\n".into(),
            &["rstyle.csv:4:", "x1", "'abc' is not a number"],
        ),
        (
            "neg.csv",
            format!("{header}1,2,1,0\n1,2,-1,0\n"),
            &["neg.csv:3:", "successes", "negative"],
        ),
        (
            "negu.csv",
            format!("{header}1,2,1,-0.5\n"),
            &["negu.csv:2:", "failures", "negative"],
        ),
    ];
    for (name, text, expect) in cases {
        let path = write_file(d, name, text);
        assert_bad(
            d,
            &[
                "learner",
                "predict",
                "--train",
                arg(&path),
                "--weights",
                arg(&w),
                "--query",
                "{dir}/q.csv",
            ],
            expect,
        );
        assert_bad(d, &["learner", "fit", "--train", arg(&path)], expect);
    }
    assert_bad(
        d,
        &["learner", "fit", "--train", "{dir}/missing.csv"],
        &["missing.csv", "cannot read"],
    );
}

#[test]
fn bad_weights_queries_priors_and_models() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let train = write_file(d, "t.csv", &training_text());
    let q = write_file(d, "q.csv", "x0,x1\n0,0\n");
    let predict = |w: &Path, q: &Path| -> Vec<String> {
        [
            "learner",
            "predict",
            "--train",
            arg(&train),
            "--weights",
            arg(w),
            "--query",
            arg(q),
        ]
        .iter()
        .map(|a| a.to_string())
        .collect()
    };
    let run = |args: Vec<String>, expect: &[&str]| {
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        assert_bad(d, &refs, expect);
    };
    let short = write_file(d, "short.csv", "x0\n1\n");
    run(predict(&short, &q), &["short.csv:2:", "expected 2 weights"]);
    let negative = write_file(d, "neg.csv", "1,-2\n");
    run(
        predict(&negative, &q),
        &["neg.csv:1:", "weight 1", "in [0, 1e100]"],
    );
    // Weights and values so large they would overflow the kernel (once a weight of 5e307 acted
    // as 0 and inputs of 1e308 printed null gradients, with exit code 0).
    let huge_w = write_file(d, "hugew.csv", "w0,w1\n5e307,1\n");
    run(
        predict(&huge_w, &q),
        &["hugew.csv:2:", "weight 0 is 5e307", "1e100"],
    );
    let huge_x = write_file(
        d,
        "hugex.csv",
        &training_text().replacen("\n-2,", "\n1e308,", 1),
    );
    let w1 = write_file(d, "w1.csv", "w0,w1\n1,1\n");
    let loo = [
        "learner",
        "loo",
        "--train",
        arg(&huge_x),
        "--weights",
        arg(&w1),
    ];
    assert_refusal(&afford(&loo), &["hugex.csv", "1e308", "1e100"], "huge loo");
    let nan_w = write_file(d, "nanw.csv", "w0,w1\nnan,1\n");
    run(predict(&nan_w, &q), &["nanw.csv:2:", "not finite"]);
    let good_w = write_file(d, "w.csv", "w0,w1\n1,0\n");
    let wide_q = write_file(d, "wide.csv", "x0,x1,x2\n0,0,0\n");
    run(predict(&good_w, &wide_q), &["wide.csv:1:", "3 features"]);
    let ragged_q = write_file(d, "raggedq.csv", "x0,x1\n0,0\n0\n");
    run(predict(&good_w, &ragged_q), &["raggedq.csv:3:", "fields"]);
    let mut with_prior = predict(&good_w, &q);
    with_prior.extend(["--prior".to_string(), "0,1".to_string()]);
    run(with_prior, &["--prior 0,1", "positive"]);
    let fit_args = |prior: &str| -> Vec<String> {
        ["learner", "fit", "--train", arg(&train), "--prior", prior]
            .iter()
            .map(|a| a.to_string())
            .collect()
    };
    run(fit_args("1,-1"), &["--prior 1,-1", "positive"]);
    let bad_model = write_file(d, "m.json", "{\"format\": 1}");
    let model_args: Vec<String> = [
        "learner",
        "predict",
        "--model",
        arg(&bad_model),
        "--query",
        arg(&q),
    ]
    .iter()
    .map(|a| a.to_string())
    .collect();
    run(model_args, &["m.json:1:", "not a valid model"]);
    // loo prints to stdout rather than writing a file; it still fails with one line.
    let out = afford(&[
        "learner",
        "loo",
        "--train",
        arg(&train),
        "--weights",
        arg(&negative),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    assert!(String::from_utf8_lossy(&out.stderr).contains("neg.csv:1:"));
}

#[test]
fn sinus_writes_its_figures() {
    let dir = tempfile::tempdir().unwrap();
    afford_ok(&[
        "sinus",
        "--n",
        "120",
        "--seed",
        "2",
        "--out",
        arg(dir.path()),
    ]);
    for name in [
        "sinus.png",
        "sinus.svg",
        "posterior.png",
        "posterior.svg",
        "sinus.csv",
    ] {
        assert!(
            dir.path().join(name).metadata().unwrap().len() > 100,
            "{name}"
        );
    }
    let csv = std::fs::read_to_string(dir.path().join("sinus.csv")).unwrap();
    let first: Vec<f64> = csv
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    // At x = -2, far from the data on [-1, 3], the posterior is close to the uniform prior.
    assert!(
        (first[2] - 0.5).abs() < 0.05,
        "mean at x = -2: {}",
        first[2]
    );
}
