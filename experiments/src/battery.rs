//! The evaluation battery: fixed scenes of novel objects with Monte-Carlo ground truth and raw descriptors at candidate pixels, cached on disk, and the evaluation of a model on it.

use anyhow::{Context, Result, anyhow, bail};
use indicatif::ProgressBar;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

use afford_agent::CandidateParams;
use afford_env::{EnvConfig, GraspEnv};
use afford_learner::features::{FilterBank, NUM_FEATURES, saturation};

use crate::compare_config::BatteryConfig;
use crate::io::write_atomic;
use crate::stats::stable_hash;

/// Bins of the expected calibration error.
pub const ECE_BINS: usize = 10;

/// One candidate pixel of a battery scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// `[u, v]`: column and row.
    pub pixel: [u32; 2],
    /// Monte-Carlo estimate of the success probability.
    pub p: f64,
    /// Its standard error.
    pub stderr: f64,
    /// Grasps drawn for the estimate.
    pub samples: u64,
    /// Grasps left out as invalid.
    pub invalid: u64,
    /// The raw descriptor at the pixel.
    pub descriptor: Vec<f64>,
}

/// One battery scene: an object at a seeded pose, with its candidates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// Catalogue name of the object.
    pub object: String,
    /// The scene seed given to `reset`.
    pub seed: u64,
    /// The candidates kept, with their ground truth.
    pub candidates: Vec<Candidate>,
}

/// The battery: every scene with its candidates, and the key it was cached under.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Battery {
    /// The cache key (a hash of everything that determines the battery).
    pub key: String,
    /// What the key was computed from, checked on load so a hash collision cannot hand back
    /// another battery.
    pub key_material: String,
    /// Monte-Carlo grasps asked per candidate.
    pub truth_samples: u64,
    /// The scenes, in a fixed order.
    pub scenes: Vec<Scene>,
}

/// The headline facts of a battery, written as `battery.json` into a comparison folder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BatterySummary {
    /// The cache key.
    pub key: String,
    /// Distinct objects.
    pub objects: usize,
    /// Scenes.
    pub scenes: usize,
    /// Candidates over all scenes.
    pub candidates: usize,
    /// Monte-Carlo grasps per candidate.
    pub truth_samples: u64,
    /// Mean true p over all candidates.
    pub mean_p: f64,
    /// Mean over scenes of the best true p in the scene.
    pub mean_best_p: f64,
    /// Mean variance (squared standard error) of the truth estimates: the part of `eval/mse`
    /// that no model can remove.
    pub noise_floor: f64,
}

/// The metrics of one model on the battery.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// Mean over scenes of the true p at the candidate with the highest posterior mean (ties
    /// share the choice equally).
    pub greedy_p: f64,
    /// Mean over scenes of (best true p − true p obtained).
    pub regret: f64,
    /// Mean over candidates of (posterior mean − true p)².
    pub mse: f64,
    /// Expected calibration error over [`ECE_BINS`] equal bins of the posterior mean:
    /// Σ_b (n_b / N) |mean prediction in b − mean true p in b|.
    pub ece: f64,
}

impl Evaluation {
    /// The metrics as (name, value) pairs, namespaced for `metrics.csv`.
    pub fn named(&self) -> [(&'static str, f64); 4] {
        [
            ("eval/greedy_p", self.greedy_p),
            ("eval/regret", self.regret),
            ("eval/mse", self.mse),
            ("eval/ece", self.ece),
        ]
    }
}

/// Everything that determines a battery: its own settings, the world's settings (with the
/// battery's objects) and the agent's candidate rule.
#[derive(Debug, Clone, Serialize)]
pub struct BatterySpec {
    /// The afford version: a new version may simulate differently.
    pub afford_version: String,
    /// A fingerprint of the code that simulates, renders and describes the scenes (see
    /// `build.rs`): a change to it makes another battery, even at the same version.
    pub simulation_code: String,
    /// Objects, poses, candidates, truth samples, seed.
    pub battery: BatteryConfig,
    /// The candidate rule of the agent.
    pub candidates: CandidateParams,
    /// The world, with `objects` replaced by the battery's.
    pub env: EnvConfig,
}

impl BatterySpec {
    /// The cache key (16 hex digits of a stable hash) and the text it hashes.
    pub fn key(&self) -> Result<(String, String)> {
        let material = toml::to_string(self).context("battery settings do not serialise")?;
        Ok((
            format!("{:016x}", stable_hash(material.as_bytes())),
            material,
        ))
    }

    /// The number of candidates asked for (an upper bound: a scene may offer fewer).
    pub fn total_candidates(&self) -> u64 {
        self.battery.objects.len() as u64 * self.battery.poses * self.battery.candidates_per_scene
    }

    /// The scene seed of `pose` of `object`: from the battery seed and the object's name, so
    /// adding an object leaves the others' scenes as they were.
    fn scene_seed(&self, object: &str, pose: u64) -> u64 {
        stable_hash(format!("battery/{}/{object}/{pose}", self.battery.seed).as_bytes())
    }

    /// Computes the battery: scenes in parallel, ground truth at their candidates in parallel
    /// (each with its own seed, so the result does not depend on the thread count).
    pub fn build(&self, key: &str, material: &str, progress: &ProgressBar) -> Result<Battery> {
        let scenes: Vec<(&String, u64)> = self
            .battery
            .objects
            .iter()
            .flat_map(|o| (0..self.battery.poses).map(move |k| (o, k)))
            .collect();
        let scenes = scenes
            .par_iter()
            .map(|&(object, pose)| self.build_scene(object, pose, progress))
            .collect::<Result<Vec<Scene>>>()?;
        let scenes: Vec<Scene> = scenes
            .into_iter()
            .filter(|s| !s.candidates.is_empty())
            .collect();
        if scenes.is_empty() {
            bail!("the battery has no candidate with a valid ground truth");
        }
        Ok(Battery {
            key: key.to_string(),
            key_material: material.to_string(),
            truth_samples: self.battery.truth_samples,
            scenes,
        })
    }

    /// One scene: the object at its seeded pose, the agent's candidates on its image (a
    /// seeded draw of `candidates_per_scene`), their raw descriptors and ground truth.
    fn build_scene(&self, object: &str, pose: u64, progress: &ProgressBar) -> Result<Scene> {
        let scene_error = |e: &dyn std::fmt::Display| anyhow!("battery scene of {object}: {e}");
        let env = EnvConfig {
            objects: vec![object.to_string()],
            ..self.env.clone()
        };
        let mut env = GraspEnv::new(env).map_err(|e| scene_error(&e))?;
        let seed = self.scene_seed(object, pose);
        let (obs, _) = env.reset(Some(seed));
        let (w, h) = (obs.width, obs.height);
        let sat = saturation(&obs.rgb, w as usize, h as usize).map_err(|e| scene_error(&e))?;
        let mask: Vec<bool> = obs.mask.iter().map(|&id| id != 0).collect();
        let mut pixels = self
            .candidates
            .select(&sat, Some(&mask), w, h)
            .map_err(|e| scene_error(&e))?;
        // A seeded partial shuffle keeps `candidates_per_scene` of them, then image order.
        let keep = (self.battery.candidates_per_scene as usize).min(pixels.len());
        let mut rng = StdRng::seed_from_u64(stable_hash(format!("candidates/{seed}").as_bytes()));
        for i in 0..keep {
            let j = rng.random_range(i..pixels.len());
            pixels.swap(i, j);
        }
        pixels.truncate(keep);
        pixels.sort_by_key(|p| (p[1], p[0]));
        let bank = FilterBank::new(w as usize, h as usize).map_err(|e| scene_error(&e))?;
        let features: Vec<usize> = (0..NUM_FEATURES).collect();
        let descriptors = bank
            .descriptors(&sat, &pixels, &features)
            .map_err(|e| scene_error(&e))?;
        let samples = self.battery.truth_samples as usize;
        let candidates = pixels
            .par_iter()
            .zip(descriptors.par_chunks(NUM_FEATURES))
            .map(|(&pixel, descriptor)| {
                let truth_seed =
                    stable_hash(format!("truth/{seed}/{},{}", pixel[0], pixel[1]).as_bytes());
                let truth = env
                    .success_probability(pixel, samples, truth_seed)
                    .map_err(|e| scene_error(&e))?;
                progress.inc(1);
                Ok(Candidate {
                    pixel,
                    p: truth.p,
                    stderr: truth.stderr,
                    samples: truth.samples as u64,
                    invalid: truth.invalid as u64,
                    descriptor: descriptor.to_vec(),
                })
            })
            .collect::<Result<Vec<Candidate>>>()?;
        Ok(Scene {
            object: object.to_string(),
            seed,
            // A candidate whose every grasp was invalid has no truth to compare with.
            candidates: candidates.into_iter().filter(|c| c.p.is_finite()).collect(),
        })
    }
}

impl Battery {
    /// Length of every descriptor (0 for an empty battery).
    pub fn descriptor_len(&self) -> usize {
        self.scenes
            .iter()
            .find_map(|s| s.candidates.first())
            .map_or(0, |c| c.descriptor.len())
    }

    /// All candidates' raw descriptors, row by row in scene order: the query matrix of a
    /// model's `posteriors`.
    pub fn descriptors(&self) -> Vec<f64> {
        self.scenes
            .iter()
            .flat_map(|s| s.candidates.iter())
            .flat_map(|c| c.descriptor.iter().copied())
            .collect()
    }

    /// Number of candidates over all scenes.
    pub fn len(&self) -> usize {
        self.scenes.iter().map(|s| s.candidates.len()).sum()
    }

    /// Whether the battery has no candidate.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Evaluates posterior `means` (one per candidate, in [`Battery::descriptors`] order).
    pub fn evaluate(&self, means: &[f64]) -> Result<Evaluation> {
        if means.len() != self.len() || self.is_empty() {
            bail!(
                "{} predictions for a battery of {} candidates",
                means.len(),
                self.len()
            );
        }
        let mut offset = 0;
        let (mut greedy, mut regret) = (0.0, 0.0);
        for scene in &self.scenes {
            let m = &means[offset..offset + scene.candidates.len()];
            offset += scene.candidates.len();
            let top = m.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let chosen: Vec<f64> = scene
                .candidates
                .iter()
                .zip(m)
                .filter(|(_, mean)| **mean == top)
                .map(|(c, _)| c.p)
                .collect();
            let obtained = chosen.iter().sum::<f64>() / chosen.len() as f64;
            let best = scene
                .candidates
                .iter()
                .map(|c| c.p)
                .fold(f64::NEG_INFINITY, f64::max);
            greedy += obtained;
            regret += best - obtained;
        }
        let scenes = self.scenes.len() as f64;
        let truths: Vec<f64> = self
            .scenes
            .iter()
            .flat_map(|s| s.candidates.iter().map(|c| c.p))
            .collect();
        let n = truths.len() as f64;
        let mse = means
            .iter()
            .zip(&truths)
            .map(|(m, p)| (m - p).powi(2))
            .sum::<f64>()
            / n;
        // Per bin: count, sum of predictions, sum of truths; (n_b / N)·|mean m − mean p| is
        // |Σ m − Σ p| / N.
        let mut bins = [(0usize, 0.0, 0.0); ECE_BINS];
        for (m, p) in means.iter().zip(&truths) {
            let b = ((m * ECE_BINS as f64).floor().max(0.0) as usize).min(ECE_BINS - 1);
            bins[b].0 += 1;
            bins[b].1 += m;
            bins[b].2 += p;
        }
        let ece = bins
            .iter()
            .filter(|b| b.0 > 0)
            .map(|&(_, sum_m, sum_p)| (sum_m - sum_p).abs() / n)
            .sum();
        Ok(Evaluation {
            greedy_p: greedy / scenes,
            regret: regret / scenes,
            mse,
            ece,
        })
    }

    /// The battery's headline facts.
    pub fn summary(&self) -> BatterySummary {
        let candidates: Vec<&Candidate> = self
            .scenes
            .iter()
            .flat_map(|s| s.candidates.iter())
            .collect();
        let n = candidates.len() as f64;
        let mut objects: Vec<&str> = self.scenes.iter().map(|s| s.object.as_str()).collect();
        objects.sort_unstable();
        objects.dedup();
        let best: f64 = self
            .scenes
            .iter()
            .map(|s| s.candidates.iter().map(|c| c.p).fold(0.0, f64::max))
            .sum();
        BatterySummary {
            key: self.key.clone(),
            objects: objects.len(),
            scenes: self.scenes.len(),
            candidates: candidates.len(),
            truth_samples: self.truth_samples,
            mean_p: candidates.iter().map(|c| c.p).sum::<f64>() / n,
            mean_best_p: best / self.scenes.len() as f64,
            noise_floor: candidates.iter().map(|c| c.stderr * c.stderr).sum::<f64>() / n,
        }
    }
}

/// The cache file of a battery with `key` in `dir`.
pub fn cache_path(dir: &Path, key: &str) -> PathBuf {
    dir.join(format!("battery-{key}.json"))
}

/// Loads the cached battery for `key` when present and made from the same `key_material`;
/// `None` when absent or stale.
pub fn load_cached(dir: &Path, key: &str, key_material: &str) -> Result<Option<Battery>> {
    let path = cache_path(dir, key);
    if !path.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("{}: cannot read", path.display()))?;
    match serde_json::from_str::<Battery>(&text) {
        Ok(b) if b.key_material == key_material => Ok(Some(b)),
        _ => Ok(None),
    }
}

/// Stores `battery` in `dir` atomically.
pub fn store(dir: &Path, battery: &Battery) -> Result<PathBuf> {
    let path = cache_path(dir, &battery.key);
    let text = serde_json::to_string(battery)?;
    write_atomic(&path, text.as_bytes())?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn candidate(p: f64, stderr: f64) -> Candidate {
        Candidate {
            pixel: [1, 2],
            p,
            stderr,
            samples: 10,
            invalid: 0,
            descriptor: vec![p, 1.0 - p],
        }
    }

    fn battery() -> Battery {
        Battery {
            key: "k".into(),
            key_material: "m".into(),
            truth_samples: 10,
            scenes: vec![
                Scene {
                    object: "ball".into(),
                    seed: 1,
                    candidates: vec![candidate(0.9, 0.1), candidate(0.1, 0.1)],
                },
                Scene {
                    object: "can".into(),
                    seed: 2,
                    candidates: vec![candidate(0.2, 0.0), candidate(0.6, 0.2)],
                },
            ],
        }
    }

    #[test]
    fn a_perfect_model_has_no_regret_nor_error() {
        let b = battery();
        let e = b.evaluate(&[0.9, 0.1, 0.2, 0.6]).unwrap();
        assert!((e.greedy_p - 0.75).abs() < 1e-12);
        assert!(e.regret.abs() < 1e-12);
        assert!(e.mse.abs() < 1e-12 && e.ece.abs() < 1e-12);
    }

    #[test]
    fn ties_share_the_choice_and_errors_add_up() {
        let b = battery();
        // The prior: every mean 0.5, so each scene's choice is uniform.
        let e = b.evaluate(&[0.5; 4]).unwrap();
        assert!((e.greedy_p - (0.5 + 0.4) / 2.0).abs() < 1e-12);
        assert!((e.regret - ((0.9 - 0.5) + (0.6 - 0.4)) / 2.0).abs() < 1e-12);
        let mse = (0.16 + 0.16 + 0.09 + 0.01) / 4.0;
        assert!((e.mse - mse).abs() < 1e-12);
        // One bin: |0.5 − mean p 0.45|.
        assert!((e.ece - 0.05).abs() < 1e-12);
        // A wrong model picks the worst candidates.
        let e = b.evaluate(&[0.1, 0.9, 0.6, 0.2]).unwrap();
        assert!((e.greedy_p - 0.15).abs() < 1e-12);
        assert!(b.evaluate(&[0.5; 3]).is_err());
    }

    #[test]
    fn summary_holds_the_noise_floor() {
        let s = battery().summary();
        assert_eq!((s.objects, s.scenes, s.candidates), (2, 2, 4));
        assert!((s.noise_floor - (0.01 + 0.01 + 0.0 + 0.04) / 4.0).abs() < 1e-12);
        assert!((s.mean_best_p - 0.75).abs() < 1e-12);
    }

    fn tiny_spec() -> BatterySpec {
        let config = crate::compare_config::CompareConfig {
            battery: BatteryConfig {
                objects: vec!["ball".into(), "can".into()],
                poses: 1,
                candidates_per_scene: 3,
                truth_samples: 3,
                seed: 5,
            },
            ..Default::default()
        };
        config.battery_spec()
    }

    #[test]
    fn a_built_battery_is_seeded_and_keyed_by_its_settings() {
        let spec = tiny_spec();
        let (key, material) = spec.key().unwrap();
        let bar = ProgressBar::hidden();
        let a = spec.build(&key, &material, &bar).unwrap();
        assert_eq!(a.scenes.len(), 2);
        for scene in &a.scenes {
            assert_eq!(scene.candidates.len(), 3);
            for c in &scene.candidates {
                assert_eq!(c.descriptor.len(), NUM_FEATURES);
                assert!((0.0..=1.0).contains(&c.p));
            }
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let b = pool.install(|| spec.build(&key, &material, &bar)).unwrap();
        assert_eq!(a, b, "the thread count changed the battery");
        let mut other = tiny_spec();
        other.env.noise = 0.02;
        assert_ne!(other.key().unwrap().0, key);
        let mut other = tiny_spec();
        other.battery.truth_samples = 4;
        assert_ne!(other.key().unwrap().0, key);
        // Other simulation code at the same version makes another battery.
        assert_ne!(
            spec.simulation_code, "unknown",
            "the build script found no sources"
        );
        let mut other = tiny_spec();
        other.simulation_code.push('x');
        assert_ne!(other.key().unwrap().0, key);
    }

    #[test]
    fn cache_round_trips_and_refuses_other_material() {
        let dir = tempfile::tempdir().unwrap();
        let b = battery();
        store(dir.path(), &b).unwrap();
        assert_eq!(load_cached(dir.path(), "k", "m").unwrap(), Some(b));
        assert_eq!(load_cached(dir.path(), "k", "other").unwrap(), None);
        assert_eq!(load_cached(dir.path(), "absent", "m").unwrap(), None);
    }
}
