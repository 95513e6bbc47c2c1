//! The turned descriptors on every path equal, bit for bit, the one-sample-at-a-time
//! definition: the whole bounding-box patch sampled row by row, each x pass the bank's
//! `correlate_chunk` on one patch row at a time, each y pass a [`dot`] (the implementation before the union of
//! rectangles and the vector paths).

use rand::rngs::ChaCha12Rng;
use rand::{RngExt, SeedableRng};

use super::super::bank::{Filter, PassKernel};
use super::super::pixels::dot;
use super::patch::{Padded, Path};
use super::{FilterBank, NUM_FEATURES, Plan, TurnedPixel};

/// The reference: for each pixel, the bounding-box patch row-major, then the passes; each
/// wide filter on the image blurred for its coarsest level, with its twin there.
fn reference(bank: &FilterBank, image: &[f32], at: &[TurnedPixel], features: &[usize]) -> Vec<f64> {
    let level_of = |f: usize| bank.coarse.iter().rposition(|c| c.filters[f].is_some());
    let blurred: Vec<Vec<f32>> = (bank.coarse.iter())
        .map(|level| level.blurred(image, bank.width, bank.height))
        .collect();
    let mut out = Vec::new();
    for turn in at {
        let mut values = vec![0.0; features.len()];
        let fine: Vec<usize> = (0..features.len())
            .filter(|&i| level_of(features[i]).is_none())
            .collect();
        let filters: Vec<&Filter> = fine.iter().map(|&i| &bank.filters[features[i]]).collect();
        let got = part(bank, &bank.horizontals, &filters, image, 1.0, turn);
        for (&i, v) in fine.iter().zip(got) {
            values[i] = v;
        }
        for (l, level) in bank.coarse.iter().enumerate() {
            let wide: Vec<usize> = (0..features.len())
                .filter(|&i| level_of(features[i]) == Some(l))
                .collect();
            let filters: Vec<&Filter> = (wide.iter())
                .filter_map(|&i| level.filters[features[i]].as_ref())
                .collect();
            let spacing = level.sampling.spacing;
            let got = part(
                bank,
                &level.horizontals,
                &filters,
                &blurred[l],
                spacing,
                turn,
            );
            for (&i, v) in wide.iter().zip(got) {
                values[i] = v;
            }
        }
        out.extend(values);
    }
    out
}

/// `filters` on the patch of `turn` sampled every `spacing` pixels of `image`.
fn part(
    bank: &FilterBank,
    horizontals: &[PassKernel],
    filters: &[&Filter],
    image: &[f32],
    spacing: f64,
    turn: &TurnedPixel,
) -> Vec<f64> {
    let plan = Plan::new(horizontals, filters.iter().copied());
    let padded = Padded::new(bank, image, plan.pad(spacing), true);
    let [rx, ry] = plan.half;
    let row_len = 2 * rx + 1;
    let (sin, cos) = turn.angle.sin_cos();
    let (sin, cos) = (sin * spacing, cos * spacing);
    let pad = padded.pad as f64;
    let [u, v] = turn.pixel.map(|c| f64::from(c) + pad);
    let [rxf, ryf] = plan.half.map(|r| r as f64);
    let mut patch = Vec::new();
    for b in 0..=2 * ry {
        let b = b as f64 - ryf;
        // Positions in f64, then each term in the samples' f32.
        let (x0, y0) = (u - rxf * cos - b * sin, v - rxf * sin + b * cos);
        let (x0, y0) = (x0 as f32, y0 as f32);
        for a in 0..row_len {
            let a = a as f64;
            let (dx, dy) = ((a * cos) as f32, (a * sin) as f32);
            patch.push(padded.bilinear(x0 + dx, y0 + dy));
        }
    }
    let mut columns = vec![Vec::new(); horizontals.len()];
    for &(h, reach) in &plan.passes {
        let kernel = &horizontals[h];
        let r = kernel.radius();
        columns[h] = (ry - reach..=ry + reach)
            .map(|b| {
                let row = &patch[b * row_len + rx - r..];
                let [sum] = kernel.correlate_chunk::<f32, 1>(|t| {
                    row[t..].first_chunk().expect("a tap inside the row")
                });
                f64::from(sum)
            })
            .collect();
    }
    let one = |filter: &Filter| -> f64 {
        (filter.terms.iter())
            .map(|term| {
                let reach = plan.reach[term.horizontal];
                let ty = term.vertical.radius();
                let column = &columns[term.horizontal][reach - ty..][..2 * ty + 1];
                dot(&term.vertical.taps64, column)
            })
            .sum()
    };
    filters.iter().map(|f| one(f)).collect()
}

/// Every path this CPU runs (AVX2 too where AVX-512 is the one detected).
fn paths() -> Vec<Path> {
    let mut paths = vec![Path::Portable];
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        paths.push(Path::Avx2);
        if std::arch::is_x86_feature_detected!("avx512f") {
            paths.push(Path::Avx512);
        }
    }
    paths
}

#[test]
fn every_path_gives_the_reference_bits() {
    let mut rng = ChaCha12Rng::seed_from_u64(18);
    let (w, h) = (160, 120);
    let bank = FilterBank::new(w, h).unwrap();
    let bench_like: Vec<usize> = (0..12).map(|i| i * NUM_FEATURES / 12).collect();
    let all: Vec<usize> = (0..NUM_FEATURES).collect();
    let mut sets = vec![bench_like, all, vec![149], vec![144, 0, 150, 3]];
    for _ in 0..4 {
        let n = rng.random_range(1..20);
        sets.push((0..n).map(|_| rng.random_range(0..NUM_FEATURES)).collect());
    }
    for (s, features) in sets.iter().enumerate() {
        let image: Vec<f32> = (0..w * h).map(|_| rng.random::<f32>()).collect();
        let mut pixels = vec![[0, 0], [159, 119], [80, 60], [2, 118]];
        pixels.extend((0..6).map(|_| [rng.random_range(0..160), rng.random_range(0..120)]));
        let at: Vec<TurnedPixel> = pixels
            .into_iter()
            .map(|pixel| TurnedPixel {
                pixel,
                angle: rng.random_range(-7.0..7.0),
            })
            .collect();
        let want = reference(&bank, &image, &at, features);
        for path in paths() {
            let got = bank
                .turned_descriptors_on(path, &image, &at, features)
                .unwrap();
            assert_eq!(got.len(), want.len());
            for (i, (g, w)) in got.iter().zip(&want).enumerate() {
                assert_eq!(g.to_bits(), w.to_bits(), "set {s}, {path:?}, value {i}");
            }
        }
    }
}

#[test]
fn a_narrow_patch_and_a_tall_image_agree_too() {
    // Runs shorter than a vector (Sobel, Laplace alone) and an image taller than wide.
    let mut rng = ChaCha12Rng::seed_from_u64(19);
    let (w, h) = (80, 200);
    let bank = FilterBank::new(w, h).unwrap();
    let image: Vec<f32> = (0..w * h).map(|_| rng.random::<f32>()).collect();
    let at: Vec<TurnedPixel> = (0..8)
        .map(|k| TurnedPixel {
            pixel: [rng.random_range(0..80), rng.random_range(0..200)],
            angle: k as f64 * 0.4 + 0.1,
        })
        .collect();
    for features in [vec![144], vec![150], vec![145, 146, 149], vec![1, 2]] {
        let want = reference(&bank, &image, &at, &features);
        for path in paths() {
            let got = bank
                .turned_descriptors_on(path, &image, &at, &features)
                .unwrap();
            let same = got
                .iter()
                .zip(&want)
                .all(|(g, w)| g.to_bits() == w.to_bits());
            assert!(same && got.len() == want.len(), "{features:?} on {path:?}");
        }
    }
}

/// The coarse patches against the bank's own filters sampled one pixel apart, on the same
/// turned patches: the largest change of a wide filter's response, as a fraction of that
/// filter's range over the sampled pixels. On white noise the coarse twins differ by up to a
/// tenth of the (small) range: its power above the folding frequency is what they leave out,
/// and no camera image holds such noise; that case is not asserted.
#[test]
fn coarse_patches_stay_close_to_the_one_pixel_rule() {
    let mut rng = ChaCha12Rng::seed_from_u64(7);
    let (w, h) = (160, 120);
    let bank = FilterBank::new(w, h).unwrap();
    let smooth: Vec<f32> = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f64, (i / w) as f64);
            ((x / 9.0).sin() * (y / 7.0).cos() * 0.4 + 0.5) as f32
        })
        .collect();
    // Flat rectangles: steps as sharp as a rendered object's edge.
    let mut edges = vec![0.1f32; w * h];
    for _ in 0..12 {
        let (x0, y0) = (rng.random_range(0..140), rng.random_range(0..100));
        let (dx, dy, v) = (
            rng.random_range(5..40),
            rng.random_range(5..40),
            rng.random::<f32>(),
        );
        for y in y0..(y0 + dy).min(h) {
            for x in x0..(x0 + dx).min(w) {
                edges[y * w + x] = v;
            }
        }
    }
    let turns: Vec<TurnedPixel> = (0..20)
        .map(|k| TurnedPixel {
            pixel: [rng.random_range(0..160), rng.random_range(0..120)],
            angle: 0.3 * k as f64 + 0.05,
        })
        .collect();
    for (name, image, bound) in [("smooth", &smooth, 0.01), ("edges", &edges, 0.025)] {
        let mut coarse_filters = 0;
        for f in 0..NUM_FEATURES {
            if bank.coarse.iter().all(|c| c.filters[f].is_none()) {
                continue;
            }
            coarse_filters += 1;
            let got = bank.turned_descriptors(image, &turns, &[f]).unwrap();
            let exact: Vec<f64> = turns
                .iter()
                .map(|turn| {
                    part(
                        &bank,
                        &bank.horizontals,
                        &[&bank.filters[f]],
                        image,
                        1.0,
                        turn,
                    )[0]
                })
                .collect();
            let (lo, hi) = exact
                .iter()
                .fold((f64::MAX, f64::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
            let error = got
                .iter()
                .zip(&exact)
                .map(|(g, e)| (g - e).abs())
                .fold(0.0, f64::max);
            assert!(
                error <= bound * (hi - lo),
                "{name}: filter {f} off by {error:.3e} of a range {:.3e}",
                hi - lo
            );
        }
        // Every filter with a Gaussian of σ ≥ 2.8 px: the wide half of the bank.
        assert!(coarse_filters > 50, "{coarse_filters} coarse filters");
    }
}
