//! The evaluation batteries: named sets of fixed scenes with Monte-Carlo ground truth and raw descriptors at candidate pixels, each cached on disk.
//!
//! A comparison scores its models on every battery of its configuration (`[[battery]]`): by
//! default `novel`, the paper's 9 test objects (does what was learned transfer?), and `known`,
//! the 6 training objects in scenes of their own branch of the seed tree (was the explored
//! world itself learned?). A battery's scenes are units of work (see
//! [`crate::compare::units`]), built in [`build`], each from its own seed; a model is scored on
//! it in [`evaluate`]. Everything that determines a battery ([`BatterySpec`]) is hashed into the
//! key it is cached under, so a cached battery is reused only by a comparison that would compute
//! the same one.

pub mod build;
pub mod evaluate;

use anyhow::{Context, Result};
use serde::{Deserialize, Deserializer, Serialize};
use std::path::{Path, PathBuf};

use afford_agent::{CandidateParams, FeatureParams};
use afford_env::{Catalogue, EnvConfig, Geometry, ObjectSpec, TEST_OBJECTS, TRAIN_OBJECTS};

use crate::io::write_atomic;

/// One candidate grasp of a battery scene: a pixel and the hand's yaw.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// `[u, v]`: column and row.
    pub pixel: [u32; 2],
    /// The hand's yaw, radians in [0, π) (left out of the file when 0, so a battery of one
    /// yaw keeps its bytes).
    #[serde(default, skip_serializing_if = "is_unturned")]
    pub yaw: f64,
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

/// Whether a yaw is the unturned hand's.
fn is_unturned(yaw: &f64) -> bool {
    *yaw == 0.0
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
    /// The battery's name, the middle part of its metrics' names (`eval/<name>/mse`).
    pub name: String,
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

/// One named battery: a fixed set of scenes on which every model is evaluated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BatteryConfig {
    /// The battery's name: letters, digits, `-` and `_` (default `novel`).
    pub name: String,
    /// Catalogue names of the battery's objects (default: the 9 test objects).
    pub objects: Vec<String>,
    /// Scenes (random stable poses) per object (at least 1).
    pub poses: u64,
    /// Candidate pixels kept per scene, drawn by a seeded shuffle from the agent's candidates
    /// (at least 1).
    pub candidates_per_scene: u64,
    /// Monte-Carlo grasps per candidate for its ground-truth success probability (at least 2).
    pub truth_samples: u64,
    /// Seed of the battery's scenes, candidate draws and ground truth.
    pub seed: u64,
}

/// The name of the default battery of novel objects, which an old configuration's single
/// `[battery]` table is read as.
pub const NOVEL: &str = "novel";

/// The name of the default battery of the training objects.
pub const KNOWN: &str = "known";

impl Default for BatteryConfig {
    /// The `novel` battery: 2 poses of each of the 9 test objects, 12 candidate pixels per
    /// scene, 16 Monte-Carlo grasps per candidate.
    fn default() -> Self {
        Self {
            name: NOVEL.to_string(),
            objects: TEST_OBJECTS.into_iter().map(String::from).collect(),
            poses: 2,
            candidates_per_scene: 12,
            truth_samples: 16,
            seed: 1_000_000,
        }
    }
}

impl BatteryConfig {
    /// The `known` battery: the `novel` battery's settings on the 6 training objects, in
    /// scenes of its own.
    pub fn known() -> Self {
        Self {
            name: KNOWN.to_string(),
            objects: TRAIN_OBJECTS.into_iter().map(String::from).collect(),
            ..Self::default()
        }
    }

    /// The default batteries of a comparison: `novel`, then `known`.
    pub fn defaults() -> Vec<Self> {
        vec![Self::default(), Self::known()]
    }
}

/// Reads `battery` as either an array of tables (`[[battery]]`, the named batteries) or one
/// table (`[battery]`, the single battery of a configuration written before batteries were
/// named, whose name defaults to `novel`). Each form is handed to serde as such, so unknown
/// keys and wrong types keep their file, line and column.
pub fn one_or_many<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<BatteryConfig>, D::Error> {
    struct Visitor;
    impl<'de> serde::de::Visitor<'de> for Visitor {
        type Value = Vec<BatteryConfig>;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("[[battery]] tables or one [battery] table")
        }
        fn visit_seq<A: serde::de::SeqAccess<'de>>(self, seq: A) -> Result<Self::Value, A::Error> {
            Vec::deserialize(serde::de::value::SeqAccessDeserializer::new(seq))
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
            BatteryConfig::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                .map(|one| vec![one])
        }
    }
    d.deserialize_any(Visitor)
}

/// Everything that determines a battery: its own settings, the world's settings (with the
/// battery's objects) and the agent's candidate rule.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BatterySpec {
    /// The afford version: a new version may simulate differently.
    pub afford_version: String,
    /// A fingerprint of the code that simulates, renders and describes the scenes (see
    /// `build.rs`): a change to it makes another battery, even at the same version.
    pub simulation_code: String,
    /// Name, objects, poses, candidates, truth samples, seed.
    pub battery: BatteryConfig,
    /// The candidate rule of the agent.
    pub candidates: CandidateParams,
    /// The descriptor channels (not in the key's text when the default, so a saturation
    /// battery keeps its key).
    #[serde(skip_serializing_if = "FeatureParams::is_default")]
    pub features: FeatureParams,
    /// The world, with `objects` replaced by the battery's.
    pub env: EnvConfig,
}

/// The resolved catalogue entries of a battery's objects, in its key when the world names a
/// catalogue file.
#[derive(Serialize)]
struct CatalogueEntries {
    catalogue_entries: Vec<ObjectSpec>,
    /// The fingerprint of every mesh part of those objects (`<file>:<hash of its bytes>`, and
    /// of each material library it names), so an edited mesh or `.mtl` makes another battery.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    mesh_bytes: Vec<String>,
}

/// The fingerprint of every mesh part of `objects` (its file's and material libraries'
/// bytes, [`afford_env::mesh_fingerprint`]), in order.
fn mesh_fingerprints(objects: &[ObjectSpec]) -> Result<Vec<String>> {
    objects
        .iter()
        .flat_map(|o| &o.parts)
        .filter_map(|part| match &part.geometry {
            Geometry::Mesh(mesh) => Some(&mesh.file),
            _ => None,
        })
        .map(|file| Ok(afford_env::mesh_fingerprint(file)?))
        .collect()
}

impl BatterySpec {
    /// The cache key (16 hex digits of a stable hash) and the text it hashes. With a user
    /// catalogue the text holds the battery's objects as resolved, not the file's path, so an
    /// edited file makes another battery and a moved one the same; with the built-in catalogue
    /// the text is as before catalogues were files.
    pub fn key(&self) -> Result<(String, String)> {
        let material = match &self.env.catalogue {
            None => toml::to_string(self).context("battery settings do not serialise")?,
            Some(path) => {
                let catalogue = Catalogue::resolve(Some(path))?;
                let catalogue_entries: Vec<ObjectSpec> = self
                    .battery
                    .objects
                    .iter()
                    .map(|name| catalogue.find(name).cloned())
                    .collect::<Result<_, _>>()?;
                let mesh_bytes = mesh_fingerprints(&catalogue_entries)?;
                let mut pathless = self.clone();
                pathless.env.catalogue = None;
                let settings =
                    toml::to_string(&pathless).context("battery settings do not serialise")?;
                let entries = toml::to_string(&CatalogueEntries {
                    catalogue_entries,
                    mesh_bytes,
                })
                .context("catalogue entries do not serialise")?;
                format!("{settings}{entries}")
            }
        };
        Ok((
            format!("{:016x}", afford_seeds::fnv1a(material.as_bytes())),
            material,
        ))
    }

    /// The number of candidates asked for (an upper bound: a scene may offer fewer): pixels
    /// kept × yaws.
    pub fn total_candidates(&self) -> u64 {
        self.battery.objects.len() as u64
            * self.battery.poses
            * self.battery.candidates_per_scene
            * u64::from(self.candidates.yaws)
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
}

/// The cache file of a battery with `key` in `dir`.
pub fn cache_path(dir: &Path, key: &str) -> PathBuf {
    dir.join(format!("battery-{key}.json"))
}

/// What the cache holds for a key.
#[derive(Debug, PartialEq)]
pub enum Cached {
    /// A battery made from the same key material, whose checksum and values check.
    Valid(Battery),
    /// No battery under the key, or one made from other material (a hash collision).
    Absent,
    /// A file that cannot be trusted, and why (one line naming the file): it is recomputed.
    Rejected(String),
}

/// A cache file: the battery and the FNV-1a hash of its JSON, so an edited or damaged file is
/// found out.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct CacheFile {
    checksum: String,
    battery: Battery,
}

/// The checksum of `battery`'s JSON, as 16 hex digits.
fn checksum(battery: &Battery) -> Result<String> {
    let text = serde_json::to_string(battery)?;
    Ok(format!("{:016x}", afford_seeds::fnv1a(text.as_bytes())))
}

/// Loads the cached battery for `key`, checking that it was made from the same `key_material`,
/// that its checksum matches, and that its values are sound (every descriptor of one length
/// and finite, p in [0, 1] or unknown, at least 2 samples per candidate).
pub fn load_cached(dir: &Path, key: &str, key_material: &str) -> Result<Cached> {
    let path = cache_path(dir, key);
    if !path.exists() {
        return Ok(Cached::Absent);
    }
    let bytes = std::fs::read(&path).with_context(|| format!("{}: cannot read", path.display()))?;
    from_cache_bytes(&bytes, key_material, &path.display().to_string())
}

/// The battery of a cache file's bytes (`origin` names them in a rejection), checked as
/// [`load_cached`] checks a file: for a battery shipped as bytes rather than read from a cache
/// folder (a cluster's object store).
pub fn from_cache_bytes(bytes: &[u8], key_material: &str, origin: &str) -> Result<Cached> {
    let reject = |problem: String| Ok(Cached::Rejected(format!("{origin}: {problem}")));
    let file: CacheFile = match serde_json::from_slice(bytes) {
        Ok(file) => file,
        Err(e) => return reject(format!("not a battery cache file ({e})")),
    };
    if file.battery.key_material != key_material {
        return Ok(Cached::Absent);
    }
    if checksum(&file.battery)? != file.checksum {
        return reject("its checksum does not match its contents".into());
    }
    if let Some(problem) = unsound(&file.battery) {
        return reject(problem);
    }
    Ok(Cached::Valid(file.battery))
}

/// The first value of `battery` that no computation gives, if any.
fn unsound(battery: &Battery) -> Option<String> {
    let width = battery
        .scenes
        .iter()
        .flat_map(|s| &s.candidates)
        .next()
        .map(|c| c.descriptor.len())?;
    for (k, scene) in battery.scenes.iter().enumerate() {
        for (i, c) in scene.candidates.iter().enumerate() {
            let at = format!("scene {k} candidate {i}");
            if c.descriptor.len() != width {
                return Some(format!(
                    "{at}: a descriptor of {} values, not {width}",
                    c.descriptor.len()
                ));
            }
            if !c.descriptor.iter().all(|x| x.is_finite()) {
                return Some(format!("{at}: a descriptor value is not finite"));
            }
            if !(c.p.is_nan() || (0.0..=1.0).contains(&c.p)) {
                return Some(format!("{at}: p = {:e} is not a probability", c.p));
            }
            if c.samples < 2 {
                return Some(format!("{at}: {} samples (at least 2)", c.samples));
            }
        }
    }
    None
}

/// Stores `battery` in `dir` atomically, with its checksum.
pub fn store(dir: &Path, battery: &Battery) -> Result<PathBuf> {
    let path = cache_path(dir, &battery.key);
    write_atomic(&path, &cache_bytes(battery)?)?;
    Ok(path)
}

/// The bytes of `battery`'s cache file (what [`store`] writes and [`from_cache_bytes`] reads):
/// the battery with its checksum, as JSON.
pub fn cache_bytes(battery: &Battery) -> Result<Vec<u8>> {
    let file = CacheFile {
        checksum: checksum(battery)?,
        battery: battery.clone(),
    };
    Ok(serde_json::to_vec(&file)?)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    fn candidate(p: f64, stderr: f64) -> Candidate {
        Candidate {
            pixel: [1, 2],
            yaw: 0.0,
            p,
            stderr,
            samples: 10,
            invalid: 0,
            descriptor: vec![p, 1.0 - p],
        }
    }

    pub(crate) fn battery() -> Battery {
        Battery {
            name: "novel".into(),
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
    fn cache_round_trips_and_refuses_other_material() {
        let dir = tempfile::tempdir().unwrap();
        let b = battery();
        store(dir.path(), &b).unwrap();
        assert_eq!(load_cached(dir.path(), "k", "m").unwrap(), Cached::Valid(b));
        assert_eq!(
            load_cached(dir.path(), "k", "other").unwrap(),
            Cached::Absent
        );
        assert_eq!(
            load_cached(dir.path(), "absent", "m").unwrap(),
            Cached::Absent
        );
    }

    /// Regressions: a descriptor one value short panicked inside the learner, and a file
    /// edited but still valid JSON (every p flipped, p = 1e308) was used silently.
    #[test]
    fn edited_damaged_or_unsound_cache_files_are_rejected_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = store(dir.path(), &battery()).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let rejected = |text: &str, needle: &str| {
            std::fs::write(&path, text).unwrap();
            match load_cached(dir.path(), "k", "m").unwrap() {
                Cached::Rejected(why) => {
                    assert!(
                        why.contains("battery-k.json") && why.contains(needle),
                        "{why}"
                    )
                }
                other => panic!("{needle}: {other:?}"),
            }
        };
        rejected(&text.replace("\"p\":0.9", "\"p\":0.1"), "checksum");
        rejected(&text[..text.len() / 2], "not a battery cache file");
        let with_checksum = |battery: Battery| {
            let file = CacheFile {
                checksum: checksum(&battery).unwrap(),
                battery,
            };
            serde_json::to_string(&file).unwrap()
        };
        let mut short = battery();
        short.scenes[1].candidates[0].descriptor.pop();
        rejected(
            &with_checksum(short),
            "scene 1 candidate 0: a descriptor of 1 values",
        );
        let mut huge = battery();
        huge.scenes[0].candidates[1].p = 1e308;
        rejected(&with_checksum(huge), "p = 1e308 is not a probability");
    }
}
