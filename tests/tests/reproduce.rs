//! End to end: `afford map` on a synthetic image with a fitted model, and a reduced `afford reproduce`.

use afford_learner::features::{FilterBank, NUM_FEATURES, saturation};
use afford_learner::{Dataset, FitParams};
use afford_tests::{afford, afford_ok, assert_refusal, stdout_json};
use std::path::Path;

/// A 160×120 picture: grey table, a saturated blue disc and a red bar.
fn synthetic_image() -> image::RgbImage {
    image::RgbImage::from_fn(160, 120, |u, v| {
        let (du, dv) = (u as f64 - 55.0, v as f64 - 60.0);
        if du * du + dv * dv < 20.0 * 20.0 {
            image::Rgb([30, 60, 230])
        } else if (100..140).contains(&u) && (50..62).contains(&v) {
            image::Rgb([220, 40, 30])
        } else {
            image::Rgb([140, 140, 140])
        }
    })
}

/// A model fitted on the image: grasps succeed on the disc and fail elsewhere.
fn fitted_model(img: &image::RgbImage) -> afford_learner::SmoothedBeta {
    let (w, h) = (img.width() as usize, img.height() as usize);
    let sat = saturation(img.as_raw(), w, h).unwrap();
    let bank = FilterBank::new(w, h).unwrap();
    let pixels: Vec<[u32; 2]> = (0..60)
        .map(|i| [(i * 37 % 150 + 5) as u32, (i * 53 % 110 + 5) as u32])
        .collect();
    let all: Vec<usize> = (0..NUM_FEATURES).collect();
    let x = bank.descriptors(&sat, &pixels, &all).unwrap();
    let successes: Vec<f64> = pixels
        .iter()
        .map(|&[u, v]| {
            let (du, dv) = (f64::from(u) - 55.0, f64::from(v) - 60.0);
            f64::from(u8::from(du * du + dv * dv < 400.0))
        })
        .collect();
    let failures = successes.iter().map(|s| 1.0 - s).collect();
    let data = Dataset::from_parts(NUM_FEATURES, x, successes, failures).unwrap();
    FitParams::default()
        .restarts(2)
        .standardize(true)
        .max_iter(60)
        .fit(&data)
        .unwrap()
        .model
}

fn decode_png(path: &Path) -> image::DynamicImage {
    image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn map_round_trip_on_a_synthetic_image() {
    let dir = tempfile::tempdir().unwrap();
    let img = synthetic_image();
    let image_path = dir.path().join("scene.png");
    img.save(&image_path).unwrap();
    let model = fitted_model(&img);
    let model_path = dir.path().join("model.json");
    std::fs::write(&model_path, serde_json::to_string(&model).unwrap()).unwrap();
    let out = dir.path().join("maps");
    let run = afford_ok(&[
        "map",
        "--model",
        model_path.to_str().unwrap(),
        "--image",
        image_path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let summary: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(summary["width"], 160);
    assert_eq!(summary["height"], 120);
    let [u, v] = [0, 1].map(|k| summary["best_pixel"][k].as_f64().unwrap());
    assert!(
        (u - 55.0).powi(2) + (v - 60.0).powi(2) < 22.0 * 22.0,
        "best pixel {u},{v} is off the disc"
    );
    assert!(summary["mean_max"].as_f64().unwrap() > 0.5);
    for name in ["probability.png", "variance.png"] {
        let png = decode_png(&out.join(name));
        assert!(png.width() >= 480 && png.height() >= 360, "{name}");
    }
    for name in ["probability.npy", "variance.npy"] {
        let bytes = std::fs::read(out.join(name)).unwrap();
        assert!(bytes.starts_with(b"\x93NUMPY"), "{name}");
        let start = 10 + usize::from(u16::from_le_bytes([bytes[8], bytes[9]]));
        let header = String::from_utf8_lossy(&bytes[10..start]);
        assert!(header.contains("'shape': (120, 160)"), "{name}: {header}");
        assert_eq!(bytes.len(), start + 4 * 160 * 120, "{name}");
        let values: Vec<f32> = bytes[start..]
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        assert!(values.iter().all(|v| (0.0..=1.0).contains(v)), "{name}");
    }

    // Two models side by side: one panel each, the maps stacked, one summary per model.
    let both = dir.path().join("both");
    let run = afford_ok(&[
        "map",
        "--model",
        model_path.to_str().unwrap(),
        "--model",
        model_path.to_str().unwrap(),
        "--label",
        "left",
        "--label",
        "right",
        "--image",
        image_path.to_str().unwrap(),
        "--out",
        both.to_str().unwrap(),
    ]);
    let summaries: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(summaries[1]["best_pixel"], summary["best_pixel"]);
    let (one, two) = (
        decode_png(&out.join("probability.png")),
        decode_png(&both.join("probability.png")),
    );
    assert!(
        two.width() > one.width() * 3 / 2,
        "{} vs {}",
        two.width(),
        one.width()
    );
    let stacked = std::fs::read(both.join("probability.npy")).unwrap();
    let single = std::fs::read(out.join("probability.npy")).unwrap();
    let body = |b: &[u8]| b[10 + usize::from(u16::from_le_bytes([b[8], b[9]]))..].to_vec();
    assert_eq!(body(&stacked), [body(&single), body(&single)].concat());
}

#[test]
fn map_refuses_bad_input_in_one_line_writing_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let bad_model = dir.path().join("model.json");
    std::fs::write(&bad_model, "{\"format\": 3}").unwrap();
    let image_path = dir.path().join("scene.png");
    synthetic_image().save(&image_path).unwrap();
    let out = dir.path().join("maps");
    let run = afford(&[
        "map",
        "--model",
        bad_model.to_str().unwrap(),
        "--image",
        image_path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_refusal(&run, &["model.json"], "map with a bad model");
    assert!(!out.exists());
}

/// A reduced protocol: few trials, one map scene per object, two grasps per test object.
const SMALL: &str = "\
seed = 3
[collect]
trials = 30
[fit]
restarts = 2
max_iter = 40
[maps]
images = 1
truth_stride = 8
truth_samples = 16
[table2]
grasps = 2
repeats = 3
truth_samples = 4
figures = [\"ball\", \"can\"]
";

/// Runs `afford reproduce` on `config` into `out` with `threads` rayon threads (0: rayon's
/// default) and returns its printed summary.
fn run_reproduce(config: &Path, out: &Path, threads: usize) -> serde_json::Value {
    let run = std::process::Command::new(afford_tests::afford_bin())
        .args(["reproduce", "--config"])
        .arg(config)
        .arg("--out")
        .arg(out)
        .env("RAYON_NUM_THREADS", threads.to_string())
        .output()
        .expect("run afford");
    stdout_json(&run)
}

#[test]
fn reduced_reproduce_writes_every_output_and_is_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("small.toml");
    std::fs::write(&config, SMALL).unwrap();
    let out = dir.path().join("run");
    let summary = run_reproduce(&config, &out, 0);
    assert_eq!(summary["trials"], 30);

    let read = |name: &str| {
        std::fs::read_to_string(out.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
    };
    let trials: Vec<serde_json::Value> = read("trials.jsonl")
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(trials.len(), 30);
    assert!(trials.iter().all(|t| t["strategy"] == "random"));
    let model: afford_learner::SmoothedBeta = serde_json::from_str(&read("model.json")).unwrap();
    assert_eq!(model.d(), NUM_FEATURES);
    let features_text = read("features.csv");
    let mut features = csv::Reader::from_reader(features_text.as_bytes());
    assert_eq!(features.headers().unwrap(), vec!["index", "name", "weight"]);
    let active: Vec<usize> = features
        .records()
        .map(|r| r.unwrap()[0].parse().unwrap())
        .collect();
    assert_eq!(active, model.active_features());
    let meta: serde_json::Value = serde_json::from_str(&read("meta.json")).unwrap();
    assert!(meta["wall_s"].as_f64().unwrap() > 0.0);

    let table_text = read("table2.csv");
    let mut table = csv::Reader::from_reader(table_text.as_bytes());
    assert_eq!(
        table.headers().unwrap(),
        vec![
            "object",
            "trials",
            "predicted",
            "observed",
            "truth",
            "observed_100",
            "paper_predicted",
            "paper_observed"
        ]
    );
    let rows: Vec<csv::StringRecord> = table.records().map(Result::unwrap).collect();
    let objects: Vec<&str> = rows.iter().map(|r| &r[0]).collect();
    assert_eq!(objects, afford_env::TEST_OBJECTS);
    for row in &rows {
        for k in 2..8 {
            let v: f64 = row[k].parse().unwrap();
            assert!((0.0..=1.0).contains(&v), "{row:?}");
        }
    }
    assert_eq!(&rows[0][6], "0.91");
    let md = read("table2.md");
    assert_eq!(
        md.lines().filter(|l| l.starts_with("| ")).count(),
        10,
        "{md}"
    );

    let report = read("report.md");
    let mut pictures = 0;
    for entry in std::fs::read_dir(out.join("maps")).unwrap() {
        let path = entry.unwrap().path();
        let png = decode_png(&path);
        assert!(png.width() > 400, "{}", path.display());
        let name = format!("maps/{}", path.file_name().unwrap().to_str().unwrap());
        assert!(report.contains(&name), "report.md does not link {name}");
        pictures += 1;
    }
    assert_eq!(
        pictures,
        3 + 2,
        "three Fig. 7 objects and two Fig. 8 objects"
    );
    for name in [
        "table2.csv",
        "features.csv",
        "trials.jsonl",
        "model.json",
        "config.toml",
    ] {
        assert!(
            report.contains(&format!("({name})")),
            "report.md does not link {name}"
        );
    }

    // The resolved config.toml loads back and gives the same table, on one thread too.
    let again = dir.path().join("again");
    run_reproduce(&out.join("config.toml"), &again, 1);
    assert_eq!(
        std::fs::read(out.join("table2.csv")).unwrap(),
        std::fs::read(again.join("table2.csv")).unwrap()
    );
    assert_eq!(
        read("trials.jsonl"),
        std::fs::read_to_string(again.join("trials.jsonl")).unwrap()
    );
}

#[test]
fn reproduce_refuses_a_bad_config_in_one_line_writing_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    for (text, expected) in [
        ("[maps]\nimages = 1\ncolour = 2\n", "bad.toml:3:"),
        ("[table2]\ngrasps = 0\n", "table2.grasps"),
        ("[maps]\nobjects = [\"teapot\"]\n", "teapot"),
    ] {
        let config = dir.path().join("bad.toml");
        std::fs::write(&config, text).unwrap();
        let run = afford(&[
            "reproduce",
            "--config",
            config.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_refusal(&run, &[expected], text);
        assert!(!out.exists());
    }
}
