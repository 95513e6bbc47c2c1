//! The headroom of a battery: how far a learner on these descriptors can go when it is handed
//! the truth, so that a summary can say what share of that room each entry closes.
//!
//! For each object of a battery, a Bayesian logistic model (prior precision by the evidence)
//! is fitted to the Monte-Carlo truth of every candidate of every *other* object of the
//! batteries built in the same world (each candidate weighted as `p` successes and `1 − p`
//! failures), and the object's scenes are scored by it: the ceiling is the battery's greedy_p
//! under those leave-one-object-out models. It is computed once per battery and cached beside
//! it (`ceiling-<hash>.json`, keyed by the world's battery keys and this code's version).

use std::path::{Path, PathBuf};

use afford_learner::{BayesLogisticParams, Dataset, Model};
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use super::battery::Battery;
use crate::io::write_json_atomic;

/// Changes whenever the ceiling's rule does, so older cache files are recomputed.
const CEILING_VERSION: &str = "ceiling/1: bayes-logistic, evidence, leave one object out";

/// A battery's ceiling as cached.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct CeilingFile {
    /// What the hash was computed from.
    key_material: String,
    /// The battery's greedy_p under the leave-one-object-out models; none when some object
    /// has no other object to learn from.
    greedy_p: Option<f64>,
}

/// The ceiling of `world[index]`, from the cache folder `cache` or computed and cached there;
/// none when an object of it has no other object in the world's batteries to learn from.
pub fn ceiling(world: &[Battery], index: usize, cache: &Path) -> Result<Option<f64>> {
    let material = format!(
        "{CEILING_VERSION}\n{}\n{}",
        world[index].name,
        world
            .iter()
            .map(|b| b.key.as_str())
            .collect::<Vec<_>>()
            .join(",")
    );
    let path = cache_path(cache, &material);
    if let Ok(text) = std::fs::read_to_string(&path)
        && let Ok(file) = serde_json::from_str::<CeilingFile>(&text)
        && file.key_material == material
        && file.greedy_p.is_none_or(f64::is_finite)
    {
        return Ok(file.greedy_p);
    }
    let greedy_p = compute(world, index)
        .with_context(|| format!("the ceiling of battery {}", world[index].name))?;
    write_json_atomic(
        &path,
        &CeilingFile {
            key_material: material,
            greedy_p,
        },
    )?;
    Ok(greedy_p)
}

fn cache_path(dir: &Path, material: &str) -> PathBuf {
    dir.join(format!(
        "ceiling-{:016x}.json",
        afford_seeds::fnv1a(material.as_bytes())
    ))
}

/// The ceiling without the cache.
fn compute(world: &[Battery], index: usize) -> Result<Option<f64>> {
    let target = &world[index];
    let d = target.descriptor_len();
    let mut objects: Vec<&str> = target.scenes.iter().map(|s| s.object.as_str()).collect();
    objects.sort_unstable();
    objects.dedup();
    let mut means = vec![0.0; target.len()];
    for object in objects {
        let mut data = Dataset::new(d);
        for battery in world {
            for scene in battery.scenes.iter().filter(|s| s.object != object) {
                for c in &scene.candidates {
                    data.push(&c.descriptor, c.p, 1.0 - c.p)?;
                }
            }
        }
        if data.n() == 0 {
            return Ok(None);
        }
        let model = Model::from(BayesLogisticParams::default().fit(&data)?);
        let mut offset = 0;
        for scene in &target.scenes {
            let n = scene.candidates.len();
            if scene.object == object {
                let xs: Vec<f64> = scene
                    .candidates
                    .iter()
                    .flat_map(|c| c.descriptor.iter().copied())
                    .collect();
                for (m, p) in means[offset..offset + n]
                    .iter_mut()
                    .zip(model.posteriors(&xs))
                {
                    *m = p.mean();
                }
            }
            offset += n;
        }
    }
    Ok(Some(target.evaluate(&means)?.greedy_p))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compare::battery::{Candidate, Scene};

    /// A battery whose truth is the first descriptor's sign: the ceiling finds the best
    /// candidate of every scene.
    fn battery(name: &str, objects: &[&str]) -> Battery {
        let scenes = objects
            .iter()
            .enumerate()
            .map(|(k, object)| Scene {
                object: object.to_string(),
                seed: k as u64,
                candidates: (0..6)
                    .map(|i| {
                        let x = i as f64 - 2.5 + 0.1 * k as f64;
                        Candidate {
                            pixel: [i, 0],
                            yaw: 0.0,
                            p: if x > 0.0 { 0.9 } else { 0.1 },
                            stderr: 0.05,
                            samples: 16,
                            invalid: 0,
                            descriptor: vec![x, (i * 7 % 5) as f64],
                        }
                    })
                    .collect(),
            })
            .collect();
        Battery {
            name: name.to_string(),
            key: format!("key-{name}"),
            key_material: String::new(),
            truth_samples: 16,
            scenes,
        }
    }

    #[test]
    fn a_learnable_truth_gives_the_best_candidates_and_is_cached() {
        let world = [
            battery("novel", &["a", "b", "c"]),
            battery("known", &["d", "e"]),
        ];
        let dir = tempfile::tempdir().unwrap();
        let first = ceiling(&world, 0, dir.path()).unwrap().unwrap();
        assert!((first - 0.9).abs() < 1e-12, "{first}");
        let files: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(files.len(), 1);
        assert_eq!(ceiling(&world, 0, dir.path()).unwrap(), Some(first));
        let alone = [battery("novel", &["a", "a"])];
        assert_eq!(ceiling(&alone, 0, dir.path()).unwrap(), None);
    }
}
