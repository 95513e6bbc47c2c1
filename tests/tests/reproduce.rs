//! End to end: `afford map` on a synthetic image with a fitted model, and a reduced `afford reproduce`.

use afford_learner::features::{FilterBank, NUM_FEATURES, saturation};
use afford_learner::{Dataset, FitParams};
use afford_tests::afford;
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
    let run = afford(&[
        "map",
        "--model",
        model_path.to_str().unwrap(),
        "--image",
        image_path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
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
    assert_eq!(run.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("model.json"), "{stderr}");
    assert!(!out.exists());
}
