//! `afford features` end to end: list, maps as .npy, descriptors as CSV, pictures, bad input.

use afford_experiments::npy;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn afford(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_afford"))
        .args(args)
        .output()
        .expect("afford runs")
}

fn path_str(p: &Path) -> &str {
    p.to_str().expect("utf-8 temp path")
}

/// A deterministic RGB test picture (colour gradients and a block).
fn write_rgb_png(path: &Path, width: u32, height: u32) {
    let image = image::RgbImage::from_fn(width, height, |x, y| {
        let block = (20..40).contains(&x) && (10..25).contains(&y);
        if block {
            image::Rgb([200, 30, 30])
        } else {
            image::Rgb([
                (x * 3 % 256) as u8,
                (y * 5 % 256) as u8,
                ((x + y) % 256) as u8,
            ])
        }
    });
    image.save(path).expect("write PNG");
}

struct Scratch {
    dir: tempfile::TempDir,
}

impl Scratch {
    fn new() -> Self {
        Self {
            dir: tempfile::tempdir().expect("temp dir"),
        }
    }
    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }
}

#[test]
fn list_prints_the_151_filters() {
    let out = afford(&["features", "--list"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 152);
    assert_eq!(lines[0], "index,name,width,height");
    assert_eq!(lines[1], "0,gauss_s0,9,9");
    assert_eq!(lines[151], "150,laplace_2,5,5");
}

#[test]
fn maps_and_descriptors_agree() {
    let s = Scratch::new();
    let (img, npy_path, pix, csv_path) = (
        s.path("in.png"),
        s.path("f.npy"),
        s.path("p.csv"),
        s.path("f.csv"),
    );
    write_rgb_png(&img, 96, 40);
    let out = afford(&[
        "features",
        "--image",
        path_str(&img),
        "--out",
        path_str(&npy_path),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (shape, maps) = npy::read(&npy_path).unwrap();
    assert_eq!(shape, vec![151, 40, 96]);

    std::fs::write(&pix, "u,v\n0,0\n95,39\n30,17\n").unwrap();
    let out = afford(&[
        "features",
        "--image",
        path_str(&img),
        "--pixels",
        path_str(&pix),
        "--out",
        path_str(&csv_path),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut reader = csv::Reader::from_path(&csv_path).unwrap();
    let header = reader.headers().unwrap().clone();
    assert_eq!(header.len(), 153);
    assert_eq!((&header[0], &header[1], &header[2]), ("u", "v", "gauss_s0"));
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 3);
    for row in rows {
        let (u, v): (usize, usize) = (row[0].parse().unwrap(), row[1].parse().unwrap());
        for f in 0..151 {
            let value: f64 = row[f + 2].parse().unwrap();
            let plane = &maps[f * 40 * 96..(f + 1) * 40 * 96];
            let largest = plane.iter().fold(0f32, |m, v| m.max(v.abs()));
            let from_map = f64::from(plane[v * 96 + u]);
            assert!((value - from_map).abs() <= 1e-5 * f64::from(largest).max(1e-3));
        }
    }
}

#[test]
fn pictures_are_written() {
    let s = Scratch::new();
    let (img, kernels, maps) = (s.path("grey.png"), s.path("k.png"), s.path("m.png"));
    // A grey PNG is converted to RGB, not refused.
    image::GrayImage::from_fn(80, 20, |x, y| image::Luma([(x * y % 256) as u8]))
        .save(&img)
        .unwrap();
    assert!(
        afford(&["features", "--kernels", path_str(&kernels)])
            .status
            .success()
    );
    assert!(
        afford(&[
            "features",
            "--image",
            path_str(&img),
            "--maps",
            path_str(&maps)
        ])
        .status
        .success()
    );
    for p in [&kernels, &maps] {
        let picture = image::open(p).unwrap();
        assert!(picture.width() > 500 && picture.height() > 500);
    }
}

/// Runs a failing command: exit 2, one line naming `names`, no output file.
fn assert_refused(args: &[&str], names: &Path, out: &Path) {
    let result = afford(args);
    assert_eq!(result.status.code(), Some(2));
    let stderr = String::from_utf8(result.stderr).unwrap();
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains(path_str(names)), "{stderr}");
    assert!(!out.exists());
}

#[test]
fn bad_input_is_refused_cleanly() {
    let s = Scratch::new();
    let (good, narrow, not_png, out) = (
        s.path("good.png"),
        s.path("narrow.png"),
        s.path("fake.png"),
        s.path("out.csv"),
    );
    write_rgb_png(&good, 100, 30);
    write_rgb_png(&narrow, 79, 30);
    std::fs::write(&not_png, "hello").unwrap();
    for image in [&narrow, &not_png] {
        assert_refused(
            &[
                "features",
                "--image",
                path_str(image),
                "--out",
                path_str(&out),
            ],
            image,
            &out,
        );
    }
    for (name, text) in [
        ("outside.csv", "u,v\n3,4\n100,0\n"),
        ("letters.csv", "u,v\n3,x\n"),
        ("negative.csv", "u,v\n-1,2\n"),
        ("header.csv", "x,y\n3,4\n"),
        ("ragged.csv", "u,v\n3,4,5\n"),
    ] {
        let pixels = s.path(name);
        std::fs::write(&pixels, text).unwrap();
        assert_refused(
            &[
                "features",
                "--image",
                path_str(&good),
                "--pixels",
                path_str(&pixels),
                "--out",
                path_str(&out),
            ],
            &pixels,
            &out,
        );
    }
}
