//! The filter bank against a slow, direct 2-D correlation of kernels built here from
//! docs/design.md#descriptors.

use afford_learner::features::{FeatureError, FilterBank, NUM_FEATURES, feature_names};
use rand::rngs::ChaCha12Rng;
use rand::{RngExt, SeedableRng};

/// A 2-D kernel: `rows × cols` taps, centred.
struct Kernel2d {
    cols: usize,
    rows: usize,
    taps: Vec<f64>,
}

fn gaussian(sigma: f64, m: f64) -> Vec<f64> {
    // R = ceil(4σ + |m|), taken in exact arithmetic (σ_1·√(1/2) is exactly 1).
    let r = (4.0 * sigma + m.abs() - 1e-9).ceil() as i64;
    let raw: Vec<f64> = (-r..=r)
        .map(|t| (-(t as f64 - m).powi(2) / (2.0 * sigma * sigma)).exp())
        .collect();
    let total: f64 = raw.iter().sum();
    raw.iter().map(|v| v / total).collect()
}

fn second_derivative(sigma: f64) -> Vec<f64> {
    let g = gaussian(sigma, 0.0);
    let r = (g.len() / 2) as f64;
    let t = |i: usize| i as f64 - r;
    let mut h: Vec<f64> = (0..g.len())
        .map(|i| (t(i).powi(2) - sigma.powi(2)) / sigma.powi(4) * g[i])
        .collect();
    let total: f64 = h.iter().sum();
    for i in 0..h.len() {
        h[i] -= total * g[i];
    }
    let half: f64 = 0.5 * (0..h.len()).map(|i| t(i).powi(2) * h[i]).sum::<f64>();
    h.iter().map(|v| v / half).collect()
}

fn scaled(k: &[f64], c: f64) -> Vec<f64> {
    k.iter().map(|v| v * c).collect()
}

/// `Σ ky ⊗ kx` over the terms, each centred in the common frame.
fn sum_of_outer(terms: &[(Vec<f64>, Vec<f64>)]) -> Kernel2d {
    let cols = terms.iter().map(|(kx, _)| kx.len()).max().unwrap();
    let rows = terms.iter().map(|(_, ky)| ky.len()).max().unwrap();
    let mut taps = vec![0.0; cols * rows];
    for (kx, ky) in terms {
        let (ox, oy) = ((cols - kx.len()) / 2, (rows - ky.len()) / 2);
        for (i, y) in ky.iter().enumerate() {
            for (j, x) in kx.iter().enumerate() {
                taps[(oy + i) * cols + ox + j] += y * x;
            }
        }
    }
    Kernel2d { cols, rows, taps }
}

fn explicit_kernel(rows: &[&[f64]]) -> Kernel2d {
    Kernel2d {
        cols: rows[0].len(),
        rows: rows.len(),
        taps: rows.concat(),
    }
}

/// The 151 (name, kernel) pairs in descriptor order, for an image `width` pixels wide.
fn reference_bank(width: usize) -> Vec<(String, Kernel2d)> {
    let sig: Vec<f64> = (0..8)
        .map(|k| 2f64.powf(k as f64 / 2.0) * width as f64 / 160.0)
        .collect();
    let skews: [f64; 6] = [1.0 / 4.0, 1.0 / 3.0, 1.0 / 2.0, 2.0, 3.0, 4.0];
    let g = |s: f64| gaussian(s, 0.0);
    let log = |sx: f64, sy: f64| {
        sum_of_outer(&[
            (scaled(&second_derivative(sx), sx * sx), g(sy)),
            (g(sx), scaled(&second_derivative(sy), sy * sy)),
        ])
    };
    let mut bank = Vec::new();
    for (k, &s) in sig.iter().enumerate() {
        bank.push((format!("gauss_s{k}"), sum_of_outer(&[(g(s), g(s))])));
    }
    for (k, &s) in sig.iter().enumerate() {
        bank.push((
            format!("gauss_top_s{k}"),
            sum_of_outer(&[(g(s), gaussian(s, -s))]),
        ));
    }
    for (k, &s) in sig.iter().enumerate() {
        bank.push((
            format!("gauss_bottom_s{k}"),
            sum_of_outer(&[(g(s), gaussian(s, s))]),
        ));
    }
    for (k, &s) in sig.iter().enumerate() {
        bank.push((
            format!("gauss_left_s{k}"),
            sum_of_outer(&[(gaussian(s, -s), g(s))]),
        ));
    }
    for (k, &s) in sig.iter().enumerate() {
        bank.push((
            format!("gauss_right_s{k}"),
            sum_of_outer(&[(gaussian(s, s), g(s))]),
        ));
    }
    for (k, &s) in sig.iter().enumerate() {
        bank.push((format!("log_s{k}"), log(s, s)));
    }
    for (k, &s) in sig.iter().enumerate() {
        for (j, &sk) in skews.iter().enumerate() {
            let sy = s * f64::sqrt(sk);
            bank.push((
                format!("agauss_s{k}_skew{j}"),
                sum_of_outer(&[(g(s), g(sy))]),
            ));
        }
    }
    for (k, &s) in sig.iter().enumerate() {
        for (j, &sk) in skews.iter().enumerate() {
            bank.push((format!("alog_s{k}_skew{j}"), log(s, s * f64::sqrt(sk))));
        }
    }
    for j in 0..5 {
        let th = j as f64 * std::f64::consts::PI / 5.0;
        let (c, s) = (th.cos(), th.sin());
        bank.push((
            format!("sobel_o{j}"),
            explicit_kernel(&[
                &[-c - s, -2.0 * s, c - s],
                &[-2.0 * c, 0.0, 2.0 * c],
                &[-c + s, 2.0 * s, c + s],
            ]),
        ));
    }
    bank.push((
        "laplace_1".into(),
        explicit_kernel(&[&[0.0, 1.0, 0.0], &[1.0, -4.0, 1.0], &[0.0, 1.0, 0.0]]),
    ));
    let z = [0.0; 5];
    let centre = [0.0, 0.0, 1.0, 0.0, 0.0];
    bank.push((
        "laplace_2".into(),
        explicit_kernel(&[&centre, &z, &[1.0, 0.0, -4.0, 0.0, 1.0], &z, &centre]),
    ));
    bank
}

/// OpenCV's BORDER_REFLECT_101 loop, repeated until the index falls inside.
fn reflect(mut p: i64, n: usize) -> usize {
    let n = n as i64;
    if n == 1 {
        return 0;
    }
    while p < 0 || p >= n {
        if p < 0 {
            p = -p;
        } else {
            p = 2 * (n - 1) - p;
        }
    }
    p as usize
}

/// Direct correlation of `img` (`h × w`) with `k` at pixel (u, v).
fn direct_at(img: &[f64], w: usize, h: usize, k: &Kernel2d, u: usize, v: usize) -> f64 {
    let (rx, ry) = ((k.cols / 2) as i64, (k.rows / 2) as i64);
    let mut total = 0.0;
    for i in 0..k.rows {
        let y = reflect(v as i64 + i as i64 - ry, h);
        for j in 0..k.cols {
            let x = reflect(u as i64 + j as i64 - rx, w);
            total += k.taps[i * k.cols + j] * img[y * w + x];
        }
    }
    total
}

fn random_image(w: usize, h: usize, seed: u64) -> Vec<f32> {
    let mut rng = ChaCha12Rng::seed_from_u64(seed);
    (0..w * h).map(|_| rng.random_range(0.0f32..1.0)).collect()
}

fn widen(img: &[f32]) -> Vec<f64> {
    img.iter().map(|&v| f64::from(v)).collect()
}

fn all_features() -> Vec<usize> {
    (0..NUM_FEATURES).collect()
}

const DERIVATIVES: std::ops::Range<usize> = 40..48;
const ANISOTROPIC_DERIVATIVES: std::ops::Range<usize> = 96..NUM_FEATURES;

fn is_derivative(f: usize) -> bool {
    DERIVATIVES.contains(&f) || ANISOTROPIC_DERIVATIVES.contains(&f)
}

#[test]
fn names_count_and_order() {
    let names = feature_names();
    assert_eq!(names.len(), NUM_FEATURES);
    let reference: Vec<String> = reference_bank(160).into_iter().map(|(n, _)| n).collect();
    assert_eq!(names, reference);
    assert_eq!(names[8], "gauss_top_s0");
    assert_eq!(names[39], "gauss_right_s7");
    assert_eq!(names[48], "agauss_s0_skew0");
    assert_eq!(names[143], "alog_s7_skew5");
    assert_eq!(names[150], "laplace_2");
}

#[test]
fn kernels_match_the_definition() {
    for width in [80, 160, 123] {
        let bank = FilterBank::new(width, 10).unwrap();
        for (f, (name, k)) in reference_bank(width).iter().enumerate() {
            let (cols, rows, taps) = bank.kernel_2d(f).unwrap();
            assert_eq!((cols, rows), (k.cols, k.rows), "{name} at width {width}");
            for (a, b) in taps.iter().zip(&k.taps) {
                assert!((a - b).abs() < 1e-14, "{name}: {a} vs {b}");
            }
        }
    }
    assert_eq!(
        FilterBank::new(160, 120).unwrap().kernel_2d(0).unwrap().0,
        9
    );
}

/// Every map within 1e-5 of its filter's largest absolute response, and the pixel path equal to
/// the direct correlation, on random images; 80×20 is shorter than the tallest kernel (93 rows),
/// so the border is reflected more than once.
#[test]
fn maps_and_pixels_match_direct_correlation() {
    for (w, h, seed) in [(80, 36, 1), (80, 20, 2), (97, 13, 3)] {
        let sat = random_image(w, h, seed);
        let img = widen(&sat);
        let bank = FilterBank::new(w, h).unwrap();
        let maps = bank.response_maps(&sat).unwrap();
        let reference = reference_bank(w);
        let pixels: Vec<[u32; 2]> = vec![
            [0, 0],
            [w as u32 - 1, 0],
            [0, h as u32 - 1],
            [w as u32 - 1, h as u32 - 1],
            [w as u32 / 2, h as u32 / 3],
            [7, h as u32 - 2],
        ];
        let desc = bank.descriptors(&sat, &pixels, &all_features()).unwrap();
        for (f, (name, k)) in reference.iter().enumerate() {
            let direct: Vec<f64> = (0..h * w)
                .map(|i| direct_at(&img, w, h, k, i % w, i / w))
                .collect();
            let largest = direct.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let map = &maps[f * h * w..(f + 1) * h * w];
            let worst = map
                .iter()
                .zip(&direct)
                .map(|(a, b)| (f64::from(*a) - b).abs())
                .fold(0.0, f64::max);
            assert!(
                worst <= 1e-5 * largest,
                "{name} on {w}x{h}: error {worst} vs largest {largest}"
            );
            for (p, &[u, v]) in pixels.iter().enumerate() {
                let got = desc[p * NUM_FEATURES + f];
                let want = direct[v as usize * w + u as usize];
                assert!(
                    (got - want).abs() <= 1e-12 * largest.max(1.0),
                    "{name} at [{u}, {v}] of {w}x{h}: pixel path {got} vs {want}"
                );
                let from_map = f64::from(map[v as usize * w + u as usize]);
                assert!((got - from_map).abs() <= 1e-5 * largest);
            }
        }
    }
}

#[test]
fn subsets_follow_the_asked_order() {
    let (w, h) = (90, 40);
    let sat = random_image(w, h, 4);
    let bank = FilterBank::new(w, h).unwrap();
    let pixels = [[3, 5], [89, 39], [40, 20]];
    let full = bank.descriptors(&sat, &pixels, &all_features()).unwrap();
    let subset = [150, 3, 77, 3, 120];
    let part = bank.descriptors(&sat, &pixels, &subset).unwrap();
    for p in 0..pixels.len() {
        for (i, &f) in subset.iter().enumerate() {
            assert_eq!(part[p * subset.len() + i], full[p * NUM_FEATURES + f]);
        }
    }
    assert!(bank.descriptors(&sat, &pixels, &[]).unwrap().is_empty());
    assert!(bank.descriptors(&sat, &[], &subset).unwrap().is_empty());
}

#[test]
fn flat_images_give_zero_derivatives() {
    let (w, h) = (96, 30);
    let level = 0.37f32;
    let sat = vec![level; w * h];
    let bank = FilterBank::new(w, h).unwrap();
    let maps = bank.response_maps(&sat).unwrap();
    let pixels = [[0, 0], [50, 12], [95, 29]];
    let desc = bank.descriptors(&sat, &pixels, &all_features()).unwrap();
    for f in 0..NUM_FEATURES {
        let want = if is_derivative(f) {
            0.0
        } else {
            f64::from(level)
        };
        for &v in &maps[f * h * w..(f + 1) * h * w] {
            assert!((f64::from(v) - want).abs() < 1e-6, "feature {f}: {v}");
        }
        for p in 0..pixels.len() {
            assert!(
                (desc[p * NUM_FEATURES + f] - want).abs() < 1e-12,
                "feature {f}"
            );
        }
    }
}

/// On `a·((x − cx)² + (y − cy)²)` the normalisation promises LoG = `4aσ²`, the anisotropic one
/// `2a(sx² + sy²)`, and the discrete Laplacians `4a` and `16a`.
#[test]
fn parabola_gives_the_promised_laplacians() {
    let (w, h, cx, cy) = (80usize, 101usize, 40.0, 50.0);
    let a = 1.0 / 4100.0;
    let sat: Vec<f32> = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f64, (i / w) as f64);
            (a * ((x - cx).powi(2) + (y - cy).powi(2))) as f32
        })
        .collect();
    let bank = FilterBank::new(w, h).unwrap();
    let maps = bank.response_maps(&sat).unwrap();
    let desc = bank
        .descriptors(&sat, &[[40, 50]], &all_features())
        .unwrap();
    let names = feature_names();
    let skews: [f64; 6] = [1.0 / 4.0, 1.0 / 3.0, 1.0 / 2.0, 2.0, 3.0, 4.0];
    let sigma = |k: usize| 2f64.powf(k as f64 / 2.0) * w as f64 / 160.0;
    let mut expected: Vec<(usize, f64)> = vec![(149, 4.0 * a), (150, 16.0 * a)];
    for k in 0..8 {
        expected.push((40 + k, 4.0 * a * sigma(k).powi(2)));
        for (j, s) in skews.iter().enumerate() {
            let (sx, sy) = (sigma(k), sigma(k) * s.sqrt());
            expected.push((96 + 6 * k + j, 2.0 * a * (sx * sx + sy * sy)));
        }
    }
    // The input itself is rounded to f32, so compare at its precision.
    for (f, want) in expected {
        let got = desc[f];
        assert!(
            (got - want).abs() <= 1e-6 * want,
            "{}: {got} vs {want}",
            names[f]
        );
        let from_map = f64::from(maps[f * h * w + 50 * w + 40]);
        assert!(
            (from_map - want).abs() <= 1e-4 * want + 1e-7,
            "{} map: {from_map} vs {want}",
            names[f]
        );
    }
}

/// The shifted Gaussians average σ pixels away from the pixel; at an edge the mirror makes the
/// two opposite shifts see the same pixels.
#[test]
fn shifts_point_where_named_and_mirror_at_borders() {
    let (w, h) = (80usize, 80usize);
    let names = feature_names();
    let index = |n: &str| names.iter().position(|x| x == n).unwrap();
    let sigma = |k: usize| 2f64.powf(k as f64 / 2.0) * w as f64 / 160.0;
    // Rows: value = row / h, so a shift by m rows moves the mean by m / h.
    let ramp: Vec<f32> = (0..w * h)
        .map(|i| ((i / w) as f64 / h as f64) as f32)
        .collect();
    let bank = FilterBank::new(w, h).unwrap();
    let (u, v) = (40u32, 40u32);
    let f: Vec<usize> = (0..8)
        .flat_map(|k| ["top", "bottom", "left", "right"].map(|s| index(&format!("gauss_{s}_s{k}"))))
        .collect();
    let got = bank.descriptors(&ramp, &[[u, v]], &f).unwrap();
    for k in 0..8 {
        let s = sigma(k);
        let centre = f64::from(v) / h as f64;
        let want = [centre - s / h as f64, centre + s / h as f64, centre, centre];
        for side in 0..4 {
            // A sampled Gaussian's mean sits within 1e-3 px of its centre for σ ≥ 0.5.
            let off_px = (got[4 * k + side] - want[side]).abs() * h as f64;
            assert!(off_px < 1e-3, "{}: {off_px} px off", names[f[4 * k + side]]);
        }
    }

    let sat = random_image(w, 30, 5);
    let bank = FilterBank::new(w, 30).unwrap();
    let maps = bank.response_maps(&sat).unwrap();
    let at = |f: usize, u: usize, v: usize| f64::from(maps[f * 30 * w + v * w + u]);
    for k in 0..8 {
        let [top, bottom, left, right] =
            ["top", "bottom", "left", "right"].map(|s| index(&format!("gauss_{s}_s{k}")));
        for u in [0, 33, w - 1] {
            for v in [0, 29] {
                assert!((at(top, u, v) - at(bottom, u, v)).abs() < 1e-6);
            }
        }
        for v in [0, 17, 29] {
            for u in [0, w - 1] {
                assert!((at(left, u, v) - at(right, u, v)).abs() < 1e-6);
            }
        }
        // Away from the edge the two sides differ on a random image.
        assert!((at(left, 40, 15) - at(right, 40, 15)).abs() > 1e-4);
    }
}

#[test]
fn bad_input_is_refused() {
    assert_eq!(
        FilterBank::new(79, 50).unwrap_err(),
        FeatureError::TooNarrow { width: 79 }
    );
    assert_eq!(FilterBank::new(100, 0).unwrap_err(), FeatureError::NoRows);
    let bank = FilterBank::new(100, 10).unwrap();
    let sat = vec![0.5; 1000];
    assert!(matches!(
        bank.response_maps(&sat[..999]),
        Err(FeatureError::WrongLength {
            expected: 1000,
            actual: 999,
            ..
        })
    ));
    assert!(matches!(
        bank.descriptors(&sat, &[[100, 0]], &[0]),
        Err(FeatureError::PixelOutside { u: 100, v: 0, .. })
    ));
    assert!(matches!(
        bank.descriptors(&sat, &[[0, 10]], &[0]),
        Err(FeatureError::PixelOutside { .. })
    ));
    assert_eq!(
        bank.descriptors(&sat, &[[0, 0]], &[151]).unwrap_err(),
        FeatureError::UnknownFeature { index: 151 }
    );
    assert!(bank.kernel_2d(151).is_err());
}
