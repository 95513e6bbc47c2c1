//! Building a battery: each scene (a unit of work, see [`crate::compare::units`]) from its own
//! seed, its candidates drawn by a seeded shuffle, their descriptors and Monte-Carlo truth.
//!
//! With `[explore.candidates] yaws = K > 1` every kept pixel is a candidate at each of the K
//! yaws of the hand (pixel by pixel, yaws in increasing order), each described in its hand's
//! frame and with a ground truth of its own. The pixels kept are those of `K = 1` (the same
//! seeded shuffle), and a candidate's truth seed is its pixel's whatever its yaw, so the yaw-0
//! candidates of a `K > 1` battery are the `K = 1` battery's and the yaws of one pixel are
//! judged on the same control-noise samples (common random numbers).

use anyhow::{Result, anyhow, bail};
use indicatif::ProgressBar;
use rand::RngExt;
use rayon::prelude::*;

use afford_agent::{GraspWorld, World};
use afford_env::EnvConfig;
use afford_seeds::Seed;

use super::{Battery, BatterySpec, Candidate, Scene};
use crate::compare::units::scene_units;

/// The label namespace of the scene seeds of battery `name`: `battery` for `novel` (the label
/// of the single battery before batteries were named, so its scenes stay as they were), and
/// `battery-<name>` for every other battery: a branch of the seed tree of its own, beside the
/// training runs' scene seeds (which `branch` from a run seed and are never labelled).
pub fn scene_namespace(name: &str) -> String {
    if name == super::NOVEL {
        "battery".to_string()
    } else {
        format!("battery-{name}")
    }
}

impl BatterySpec {
    /// The scene seed of `pose` of `object`: from the battery's namespace, seed and the
    /// object's name, so adding an object leaves the others' scenes as they were.
    pub fn scene_seed(&self, object: &str, pose: u64) -> u64 {
        let b = &self.battery;
        let namespace = scene_namespace(&b.name);
        Seed::labelled(&format!("{namespace}/{}/{object}/{pose}", b.seed)).value()
    }

    /// Computes the battery: scenes in parallel, ground truth at their candidates in parallel
    /// (each with its own seed, so the result does not depend on the thread count).
    pub fn build(&self, key: &str, material: &str, progress: &ProgressBar) -> Result<Battery> {
        let all: Vec<usize> = (0..scene_units(&self.battery).len()).collect();
        self.assemble(key, material, self.build_scenes(&all, progress)?)
    }

    /// The scenes `indices` (into [`scene_units`]' order) in parallel: a shard of the
    /// battery, built where it is scheduled ([`BatterySpec::assemble`] joins the shards).
    pub fn build_scenes(&self, indices: &[usize], progress: &ProgressBar) -> Result<Vec<Scene>> {
        let units = scene_units(&self.battery);
        indices
            .par_iter()
            .map(|&i| {
                let unit = units
                    .get(i)
                    .ok_or_else(|| anyhow!("battery {}: no scene {i}", self.battery.name))?;
                self.build_scene(&unit.object, unit.pose, progress)
            })
            .collect()
    }

    /// The battery of every one of its scenes, in [`scene_units`]' order (those without a
    /// candidate left out): what [`BatterySpec::build`] gives, however they were built.
    pub fn assemble(&self, key: &str, material: &str, scenes: Vec<Scene>) -> Result<Battery> {
        let expected = scene_units(&self.battery).len();
        if scenes.len() != expected {
            bail!(
                "battery {}: {} scenes given, it has {expected}",
                self.battery.name,
                scenes.len()
            );
        }
        let scenes: Vec<Scene> = scenes
            .into_iter()
            .filter(|s| !s.candidates.is_empty())
            .collect();
        if scenes.is_empty() {
            bail!("the battery has no candidate with a valid ground truth");
        }
        Ok(Battery {
            name: self.battery.name.clone(),
            key: key.to_string(),
            key_material: material.to_string(),
            truth_samples: self.battery.truth_samples,
            scenes,
        })
    }

    /// One scene: the object at its seeded pose, seen as the explorer sees it (the agent's
    /// [`GraspWorld`]), the agent's candidates on its image (a seeded draw of
    /// `candidates_per_scene`), their raw descriptors and ground truth.
    fn build_scene(&self, object: &str, pose: u64, progress: &ProgressBar) -> Result<Scene> {
        let scene_error = |e: &dyn std::fmt::Display| anyhow!("battery scene of {object}: {e}");
        let env = EnvConfig {
            objects: vec![object.to_string()],
            ..self.env.clone()
        }
        .validate()
        .map_err(|e| scene_error(&e))?;
        let mut world = GraspWorld::new(env, &self.features).map_err(|e| scene_error(&e))?;
        let seed = self.scene_seed(object, pose);
        world.reset(seed).map_err(|e| scene_error(&e))?;
        let mut pixels = world
            .candidates(&self.candidates)
            .map_err(|e| scene_error(&e))?;
        // A seeded partial shuffle keeps `candidates_per_scene` of them, then image order.
        let keep = (self.battery.candidates_per_scene as usize).min(pixels.len());
        let mut rng = Seed::labelled(&format!("candidates/{seed}")).rng();
        for i in 0..keep {
            let j = rng.random_range(i..pixels.len());
            pixels.swap(i, j);
        }
        pixels.truncate(keep);
        pixels.sort_by_key(|p| (p[1], p[0]));
        let actions = self.candidates.actions(&pixels);
        let num_features = world.num_features();
        let features: Vec<usize> = (0..num_features).collect();
        let descriptors = world
            .describe_at(&actions, &features)
            .map_err(|e| scene_error(&e))?;
        let env = world.env();
        let samples = self.battery.truth_samples as usize;
        let candidates = actions
            .par_iter()
            .zip(descriptors.par_chunks(num_features))
            .map(|(action, descriptor)| {
                let [u, v] = action.pixel;
                let truth_seed = Seed::labelled(&format!("truth/{seed}/{u},{v}")).value();
                let truth = env
                    .success_probability_at(action, samples, truth_seed)
                    .map_err(|e| scene_error(&e))?;
                progress.inc(1);
                Ok(Candidate {
                    pixel: action.pixel,
                    yaw: action.yaw,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compare::battery::{BatteryConfig, NOVEL};
    use afford_learner::features::NUM_FEATURES;

    fn tiny_spec() -> BatterySpec {
        let config = crate::compare::config::CompareConfig {
            battery: vec![BatteryConfig {
                name: "novel".into(),
                objects: vec!["ball".into(), "can".into()],
                poses: 1,
                candidates_per_scene: 3,
                truth_samples: 3,
                seed: 5,
            }],
            ..Default::default()
        };
        config.battery_specs().remove(0)
    }

    #[test]
    fn each_battery_draws_its_scenes_from_its_own_branch() {
        let specs = crate::compare::config::CompareConfig::default().battery_specs();
        let (novel, known) = (&specs[0], &specs[1]);
        // `novel` keeps the label of the single battery before batteries were named.
        assert_eq!(
            novel.scene_seed("ball", 2),
            Seed::labelled("battery/1000000/ball/2").value()
        );
        assert_eq!(scene_namespace("known"), "battery-known");
        assert_eq!(
            known.scene_seed("mug", 0),
            Seed::labelled("battery-known/1000000/mug/0").value()
        );
        // Another name is another branch, even with the same objects and seed; the training
        // runs' scene seeds `branch` from a run seed (the agent's `seeds`) and are never labelled.
        let mut other = known.clone();
        other.battery.name = NOVEL.into();
        assert_ne!(other.scene_seed("mug", 0), known.scene_seed("mug", 0));
    }

    #[test]
    fn a_built_battery_is_seeded_and_keyed_by_its_settings() {
        let spec = tiny_spec();
        let (key, material) = spec.key().unwrap();
        let bar = ProgressBar::hidden();
        let a = spec.build(&key, &material, &bar).unwrap();
        assert_eq!(a.name, "novel");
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
    fn yaws_enter_the_key_and_the_unturned_candidates_are_those_of_one_yaw() {
        let one = tiny_spec();
        let mut two = tiny_spec();
        two.candidates.yaws = 2;
        let (key_one, material_one) = one.key().unwrap();
        let (key_two, material_two) = two.key().unwrap();
        // One yaw leaves the key's text as it was before yaws existed.
        assert!(!material_one.contains("yaws"), "{material_one}");
        assert!(material_two.contains("yaws = 2"), "{material_two}");
        assert_ne!(key_one, key_two);
        let bar = ProgressBar::hidden();
        let a = one.build(&key_one, &material_one, &bar).unwrap();
        let b = two.build(&key_two, &material_two, &bar).unwrap();
        for (plain, turned) in a.scenes.iter().zip(&b.scenes) {
            assert_eq!(turned.candidates.len(), 2 * plain.candidates.len());
            let (unturned, quarter): (Vec<_>, Vec<_>) =
                turned.candidates.iter().partition(|c| c.yaw == 0.0);
            assert_eq!(
                unturned.into_iter().cloned().collect::<Vec<_>>(),
                plain.candidates
            );
            assert!(quarter.iter().all(|c| c.yaw == std::f64::consts::FRAC_PI_2));
            assert!(
                quarter
                    .iter()
                    .zip(&plain.candidates)
                    .all(|(q, p)| q.pixel == p.pixel && q.descriptor != p.descriptor)
            );
        }
        // A battery file of one yaw writes no yaw.
        assert!(!serde_json::to_string(&a).unwrap().contains("yaw"));
    }
}
