//! Fingerprints the code that determines a comparison battery, so that a battery cached by other simulation code is never reused.
//!
//! The battery holds simulated scenes, their rendered descriptors at candidate pixels and their
//! Monte-Carlo ground truth: the seed tree (`seeds`), the world and its catalogue (`env`), the
//! descriptors (the agent's perception over the learner's features), the candidate rule, the
//! battery builder itself and the locked dependency versions (rapier) decide it. The
//! fingerprint is an FNV-1a hash of those files' names and contents, exported to the crate as
//! `AFFORD_SIMULATION_FINGERPRINT`. A listed path that does not exist fails the build: a moved
//! file must not silently drop out of the fingerprint.

#![allow(
    clippy::print_stdout,
    reason = "a build script talks to Cargo on stdout"
)]

use std::fs;
use std::path::{Path, PathBuf};

/// What determines a battery, relative to the workspace root.
const SOURCES: [&str; 9] = [
    "seeds/src",
    "env/src",
    "learner/src/features",
    "agent/src/candidates.rs",
    "agent/src/perception.rs",
    "agent/src/grasp_world.rs",
    "experiments/src/compare/battery",
    "experiments/src/compare/units.rs",
    "Cargo.lock",
];

fn main() {
    let manifest = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_else(|_| ".".into());
    let root = Path::new(&manifest).join("..");
    let mut files = Vec::new();
    for source in SOURCES {
        let path = root.join(source);
        println!("cargo::rerun-if-changed={}", path.display());
        assert!(
            path.exists(),
            "the battery fingerprint lists {source}, which does not exist: update SOURCES in \
             experiments/build.rs"
        );
        collect(&path, &mut files);
    }
    files.sort();
    let mut material = Vec::new();
    for file in &files {
        let contents = fs::read(file)
            .unwrap_or_else(|e| panic!("cannot read {} for the fingerprint: {e}", file.display()));
        let name = file.strip_prefix(&root).unwrap_or(file);
        material.extend_from_slice(name.to_string_lossy().as_bytes());
        material.push(0);
        material.extend_from_slice(&contents);
        material.push(0);
    }
    let fingerprint = afford_seeds::fnv1a(&material);
    println!("cargo::rustc-env=AFFORD_SIMULATION_FINGERPRINT={fingerprint:016x}");
}

/// `path` itself when it is a file, or every file below it.
fn collect(path: &Path, files: &mut Vec<PathBuf>) {
    if path.is_file() {
        files.push(path.to_path_buf());
    } else if let Ok(entries) = fs::read_dir(path) {
        for entry in entries.flatten() {
            collect(&entry.path(), files);
        }
    }
}
