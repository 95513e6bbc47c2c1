//! `afford features` end to end: list, maps as .npy, descriptors as CSV, pictures, bad input.

use afford_experiments::io::npy;
use afford_tests::{afford_ok, arg, refused};
use std::path::{Path, PathBuf};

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
    let out = afford_ok(&["features", "--list"]);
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
    afford_ok(&["features", "--image", arg(&img), "--out", arg(&npy_path)]);
    let (shape, maps) = npy::read(&npy_path).unwrap();
    assert_eq!(shape, vec![151, 40, 96]);

    std::fs::write(&pix, "u,v\n0,0\n95,39\n30,17\n").unwrap();
    afford_ok(&[
        "features",
        "--image",
        arg(&img),
        "--pixels",
        arg(&pix),
        "--out",
        arg(&csv_path),
    ]);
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
    afford_ok(&["features", "--kernels", arg(&kernels)]);
    afford_ok(&["features", "--image", arg(&img), "--maps", arg(&maps)]);
    for p in [&kernels, &maps] {
        let picture = image::open(p).unwrap();
        assert!(picture.width() > 500 && picture.height() > 500);
    }
}

/// Runs a failing command: refused in one line naming `names`, no output file.
fn assert_refused(args: &[&str], names: &Path, out: &Path) {
    refused(args, &[arg(names)]);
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
            &["features", "--image", arg(image), "--out", arg(&out)],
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
                arg(&good),
                "--pixels",
                arg(&pixels),
                "--out",
                arg(&out),
            ],
            &pixels,
            &out,
        );
    }
}
