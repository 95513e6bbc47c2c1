//! The folder that keeps what the env derives slowly from meshes (convex decompositions, rests
//! found by dropping) between runs: the battery cache's folder, as `mesh-<hash>.json` files.
//!
//! A file's name hashes the env's key together with the simulation code's fingerprint (the one
//! the battery keys hold), so a build whose physics or mesh code differs never reads another
//! build's values; the env checks each file's key and checksum and derives again (and writes
//! over) on any mismatch. Writes are atomic, so two runs sharing the folder at once are safe.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use afford_env::DerivedStore;
use anyhow::{Result, bail};

use crate::io::{remove_stale_temporaries, write_atomic};

/// A [`DerivedStore`] over the files of one folder.
struct FolderStore {
    dir: PathBuf,
}

impl FolderStore {
    fn path(&self, key: &str) -> PathBuf {
        let named = format!("{}\u{1f}{key}", env!("AFFORD_SIMULATION_FINGERPRINT"));
        self.dir.join(format!(
            "mesh-{:016x}.json",
            afford_seeds::fnv1a(named.as_bytes())
        ))
    }
}

impl DerivedStore for FolderStore {
    fn get(&self, key: &str) -> Option<Vec<u8>> {
        std::fs::read(self.path(key)).ok()
    }

    fn put(&self, key: &str, bytes: &[u8]) {
        // Best effort: a folder that cannot be written only costs the next run the derivation.
        let _ = write_atomic(&self.path(key), bytes);
    }

    /// Named on standard error as an edited battery file is: the file is derived again and
    /// written over.
    fn rejected(&self, key: &str, problem: &str) {
        #[allow(clippy::print_stderr)]
        {
            eprintln!(
                "afford: warning: {}: {problem}; recomputing it",
                self.path(key).display()
            );
        }
    }
}

/// Keeps the env's derived mesh data in `cache` (the battery cache folder) for the rest of
/// the process. A `--cache` that cannot become a folder (it, or the nearest of its parents
/// that exists, is a file) is refused now, before the command writes anything; the folder
/// itself is made by the first write into it. Temporary files that killed writers left in it
/// are removed (those of runs still writing into the shared folder are kept).
pub fn keep_in(cache: &Path) -> Result<()> {
    if let Some(existing) = cache.ancestors().find(|p| p.exists())
        && !existing.is_dir()
    {
        bail!(
            "{}: --cache must be a folder, and {} is a file",
            cache.display(),
            existing.display()
        );
    }
    remove_stale_temporaries(cache, false);
    afford_env::set_derived_store(Arc::new(FolderStore {
        dir: cache.to_path_buf(),
    }));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_round_trip_through_the_folder_under_a_name_of_the_key_and_the_code() {
        let dir = tempfile::tempdir().unwrap();
        let store = FolderStore {
            dir: dir.path().join("cache"),
        };
        assert_eq!(store.get("a"), None);
        store.put("a", b"{\"x\":1}");
        assert_eq!(store.get("a").as_deref(), Some(&b"{\"x\":1}"[..]));
        assert_eq!(store.get("b"), None);
        let name = store.path("a");
        let name = name.file_name().unwrap().to_string_lossy();
        assert!(
            name.starts_with("mesh-") && name.ends_with(".json"),
            "{name}"
        );
        assert_ne!(store.path("a"), store.path("b"));
    }
}
