//! Fingerprints the code that determines a comparison battery, so that a battery cached by other simulation code is never reused.
//!
//! The battery holds simulated scenes, their rendered descriptors at candidate pixels and their
//! Monte-Carlo ground truth: the world (`env`), the descriptors (`learner`'s features), the
//! candidate rule (`agent`), the battery builder itself and the locked dependency versions
//! (rapier) decide it. The fingerprint is an FNV-1a hash of those files, exported to the crate
//! as `AFFORD_SIMULATION_FINGERPRINT` ("unknown" outside the workspace).

#![allow(
    clippy::print_stdout,
    reason = "a build script talks to Cargo on stdout"
)]

use std::fs;
use std::path::{Path, PathBuf};

/// What determines a battery, relative to the workspace root.
const SOURCES: [&str; 6] = [
    "env/src",
    "learner/src/features",
    "agent/src/candidates.rs",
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
        collect(&path, &mut files);
    }
    files.sort();
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    let mut feed = |bytes: &[u8]| {
        for &b in bytes {
            hash = (hash ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    };
    let mut read_any = false;
    for file in &files {
        if let Ok(contents) = fs::read(file) {
            let name = file.strip_prefix(&root).unwrap_or(file);
            feed(name.to_string_lossy().as_bytes());
            feed(&[0]);
            feed(&contents);
            feed(&[0]);
            read_any = true;
        }
    }
    let fingerprint = if read_any {
        format!("{hash:016x}")
    } else {
        "unknown".to_string()
    };
    println!("cargo::rustc-env=AFFORD_SIMULATION_FINGERPRINT={fingerprint}");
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
