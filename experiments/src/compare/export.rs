//! The batteries as plain files, and any model scored on them: so a researcher can fit a learner of their own on exactly the data afford scores its own, and compare the numbers.
//!
//! `afford battery export` writes each battery of a comparison's configuration (obtained as
//! `afford compare` obtains it: from the cache, or built and cached) into `<out>/<battery>/`:
//! - `descriptors.npy`: little-endian `float64`, candidates × features, C order; the raw
//!   descriptors a model is queried with, bit for bit.
//! - `truth.npy`: `float64`, one Monte-Carlo success probability per candidate.
//! - `candidates.csv`: `index,scene,object,scene_seed,u,v,p,stderr,samples,invalid`, one row per
//!   candidate in the rows' order (`scene` counts scenes from 0; `u,v` is column, row); a
//!   battery of several yaws has a `yaw` column (radians) after `v`.
//! - `features.csv`: `index,name`, the descriptor columns (`log_s3`, or `depth/log_s3` with
//!   several channels).
//!
//! `afford eval` scores a model with [`Battery::score`], the function a comparison records its
//! checkpoints with, so a run's `model.json` gives that run's last checkpoint exactly.

use afford_agent::FeatureParams;
use afford_learner::Model;
use anyhow::{Context, Result, bail, ensure};
use serde::Serialize;
use serde::ser::SerializeMap;
use std::path::{Path, PathBuf};

use super::battery::evaluate::check_feature_count;
use super::battery::{Battery, BatterySpec};
use super::config::CompareConfig;
use super::runner::obtain_battery;
use crate::io::write_atomic;
use crate::npy;

/// What export wrote for one battery.
#[derive(Debug, Serialize)]
pub struct Exported {
    /// The battery's name.
    pub battery: String,
    /// Its folder.
    pub dir: PathBuf,
    /// Rows: candidates over all scenes.
    pub candidates: usize,
    /// Columns: descriptor features.
    pub features: usize,
}

/// Metric values in a fixed order, serialised as one JSON object.
#[derive(Debug, Clone, PartialEq)]
pub struct Metrics(pub Vec<(String, f64)>);

impl Serialize for Metrics {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (name, value) in &self.0 {
            map.serialize_entry(name, value)?;
        }
        map.end()
    }
}

/// Refuses `out` when it exists and is not an empty folder, before anything is computed.
pub fn check_out(out: &Path) -> Result<()> {
    if out.exists() {
        let empty = std::fs::read_dir(out)
            .with_context(|| format!("{}: not a readable folder", out.display()))?
            .next()
            .is_none();
        if !empty {
            bail!("{}: exists and is not empty", out.display());
        }
    }
    Ok(())
}

/// Writes every battery of `config` into `out/<battery>/` (see the module's doc).
pub fn export(config: &CompareConfig, cache: &Path, out: &Path) -> Result<Vec<Exported>> {
    check_out(out)?;
    config
        .battery_specs()
        .iter()
        .map(|spec| {
            let battery = obtain_battery(spec, cache)?;
            let dir = out.join(&battery.name);
            write_battery(&battery, &spec.features.feature_names(), &dir)?;
            Ok(Exported {
                battery: battery.name.clone(),
                dir,
                candidates: battery.len(),
                features: spec.features.num_features(),
            })
        })
        .collect()
}

/// Writes `battery`'s four files into `dir`, each atomically.
fn write_battery(battery: &Battery, feature_names: &[String], dir: &Path) -> Result<()> {
    let rows = battery.len();
    ensure!(
        battery.is_empty() || battery.descriptor_len() == feature_names.len(),
        "battery {}: descriptors of {} features, channels naming {}",
        battery.name,
        battery.descriptor_len(),
        feature_names.len()
    );
    let truth: Vec<f64> = battery
        .scenes
        .iter()
        .flat_map(|s| s.candidates.iter().map(|c| c.p))
        .collect();
    // A battery of turned hands gets a `yaw` column (radians) after `v`; one of the fixed
    // hand keeps today's columns.
    let turned = battery
        .scenes
        .iter()
        .flat_map(|s| &s.candidates)
        .any(|c| c.yaw != 0.0);
    let mut candidates = csv::Writer::from_writer(Vec::new());
    let header = ["index", "scene", "object", "scene_seed", "u", "v"];
    let tail = ["p", "stderr", "samples", "invalid"];
    let yaw: &[&str] = if turned { &["yaw"] } else { &[] };
    candidates.write_record(header.iter().chain(yaw).chain(&tail))?;
    let all = battery
        .scenes
        .iter()
        .enumerate()
        .flat_map(|(i, s)| s.candidates.iter().map(move |c| (i, s, c)));
    for (index, (scene, s, c)) in all.enumerate() {
        let [u, v] = c.pixel;
        let (p, stderr, samples, invalid) = (c.p, c.stderr, c.samples, c.invalid);
        if turned {
            let row = (
                index, scene, &s.object, s.seed, u, v, c.yaw, p, stderr, samples, invalid,
            );
            candidates.serialize(row)?;
        } else {
            let row = (
                index, scene, &s.object, s.seed, u, v, p, stderr, samples, invalid,
            );
            candidates.serialize(row)?;
        }
    }
    let mut features = csv::Writer::from_writer(Vec::new());
    features.write_record(["index", "name"])?;
    for (index, name) in feature_names.iter().enumerate() {
        features.serialize((index, name))?;
    }
    let files = [
        (
            "descriptors.npy",
            npy::to_bytes_f64(&[rows, feature_names.len()], &battery.descriptors())?,
        ),
        ("truth.npy", npy::to_bytes_f64(&[rows], &truth)?),
        ("candidates.csv", candidates.into_inner()?),
        ("features.csv", features.into_inner()?),
    ];
    for (name, bytes) in &files {
        write_atomic(&dir.join(name), bytes)?;
    }
    Ok(())
}

/// The metrics of `model` on every battery of `config`, battery by battery in the
/// configuration's order, named as a comparison names them (`eval/<battery>/<kind>`). A model
/// whose feature count differs from a battery's is refused, naming `model_file`, before any
/// battery is obtained.
pub fn eval(
    model: &Model,
    model_file: &Path,
    config: &CompareConfig,
    cache: &Path,
) -> Result<Metrics> {
    let specs = config.battery_specs();
    // Before any battery is built: a model that fits none is refused at once.
    for spec in &specs {
        check_channels(model, spec).with_context(|| model_file.display().to_string())?;
        check_feature_count(model, &spec.battery.name, spec.features.num_features())
            .with_context(|| model_file.display().to_string())?;
    }
    let mut values = Vec::new();
    for spec in &specs {
        let battery = obtain_battery(spec, cache)?;
        values.extend(battery.score(model, &battery.descriptors())?);
    }
    Ok(Metrics(values))
}

/// Refuses a model whose file records descriptor channels other than the battery's (a model
/// that records none is checked by its feature count alone).
fn check_channels(model: &Model, spec: &BatterySpec) -> Result<()> {
    if model.channels().is_empty() {
        return Ok(());
    }
    let recorded = FeatureParams::from_recorded(model.channels())?;
    if recorded != spec.features {
        let list = |f: &FeatureParams| {
            f.channels
                .iter()
                .map(|c| c.name())
                .collect::<Vec<_>>()
                .join(",")
        };
        bail!(
            "the model's descriptors are of channels {}, the battery {}'s of {}",
            list(&recorded),
            spec.battery.name,
            list(&spec.features)
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compare::battery::tests::battery;

    #[test]
    fn battery_files_have_consistent_shapes() {
        let dir = tempfile::tempdir().unwrap();
        let b = battery();
        let names = vec!["a".to_string(), "b".to_string()];
        write_battery(&b, &names, dir.path()).unwrap();
        let csv = std::fs::read_to_string(dir.path().join("candidates.csv")).unwrap();
        assert_eq!(csv.lines().count(), 1 + b.len());
        assert!(csv.contains("\n3,1,can,2,1,2,0.6,0.2,10,0\n"), "{csv}");
        let bytes = std::fs::read(dir.path().join("descriptors.npy")).unwrap();
        assert!(String::from_utf8_lossy(&bytes).contains("'shape': (4, 2)"));
        assert!(write_battery(&b, &names[..1], dir.path()).is_err());
        assert!(
            csv.starts_with("index,scene,object,scene_seed,u,v,p,"),
            "{csv}"
        );
        // A battery of turned hands names each candidate's yaw after its pixel.
        let mut turned = battery();
        turned.scenes[1].candidates[1].yaw = 0.5;
        write_battery(&turned, &names, dir.path()).unwrap();
        let csv = std::fs::read_to_string(dir.path().join("candidates.csv")).unwrap();
        assert!(
            csv.starts_with("index,scene,object,scene_seed,u,v,yaw,p,"),
            "{csv}"
        );
        assert!(csv.contains("\n3,1,can,2,1,2,0.5,0.6,0.2,10,0\n"), "{csv}");
    }

    #[test]
    fn a_non_empty_out_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        check_out(dir.path()).unwrap();
        check_out(&dir.path().join("absent")).unwrap();
        std::fs::write(dir.path().join("x"), "x").unwrap();
        assert!(check_out(dir.path()).is_err());
    }
}
