//! Graspability comes from the objects' parts: some objects have readily graspable points, some
//! defeat the hand, and on most the ground truth varies strongly from point to point.

mod common;

use afford_env::catalogue;
use common::{env_of, mask_pixels};

/// Ground truth of scene `seed` of `name` on a grid of mask pixels: (best point's p
/// re-estimated with fresh samples, highest scan p, lowest scan p).
fn scan(name: &str, seed: u64) -> (f64, f64, f64) {
    let mut env = env_of(name);
    let (obs, _) = env.reset(Some(seed));
    let pixels = mask_pixels(obs, 7);
    assert!(!pixels.is_empty(), "{name}");
    let scanned: Vec<(f64, [u32; 2])> = pixels
        .iter()
        .map(|p| (env.success_probability(*p, 12, 1).unwrap().p, *p))
        .collect();
    let (high, best) = scanned
        .iter()
        .copied()
        .fold((-1.0, [0, 0]), |a, b| if b.0 > a.0 { b } else { a });
    let low = scanned.iter().map(|s| s.0).fold(1.0, f64::min);
    let confirmed = env.success_probability(best, 48, 2).unwrap().p;
    (confirmed, high, low)
}

#[test]
fn best_points_and_variation_follow_the_hand() {
    let mut varied = Vec::new();
    for spec in catalogue().unwrap() {
        let (best, high, low) = scan(&spec.name, 0);
        match spec.name.as_str() {
            "ball" | "tea_box_1" | "tea_box_2" => {
                assert!(best > 0.8, "{}: best point p = {best}", spec.name)
            }
            "salt_shaker" | "can" => {
                assert!(high < 0.3, "{}: best point p = {high}", spec.name)
            }
            _ => {}
        }
        // Whether a part is graspable depends on the pose too (a box lying along the closing
        // direction is too long everywhere), so variation is looked for in two scenes.
        let varies = best - low >= 0.5 || {
            let (best, _, low) = scan(&spec.name, 1);
            best - low >= 0.5
        };
        if varies {
            varied.push(spec.name.clone());
        }
    }
    assert!(
        varied.len() * 2 > catalogue().unwrap().len(),
        "strong variation only on {varied:?}"
    );
}
