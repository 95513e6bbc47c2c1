//! The world's input files (a catalogue file, its meshes and their material libraries), read
//! through one door: the disk, or bytes shipped for their paths.
//!
//! A task of a distributed sweep may run where the driver's disk is not (a cluster's worker,
//! `afford.sweep`); it receives the files' bytes with its inputs and ships them here for as
//! long as it works ([`ship`]). Paths are looked up as given: a configuration carries its
//! files' resolved paths, so a task sees the driver's paths and every key, fingerprint and
//! message built from them is the driver's. A path not shipped is read from the disk.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

/// The shipped files by path, each with how many live [`Shipped`] guards hold it.
type Table = HashMap<PathBuf, (Arc<[u8]>, usize)>;

fn table() -> MutexGuard<'static, Table> {
    static TABLE: OnceLock<Mutex<Table>> = OnceLock::new();
    TABLE
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Files shipped to this process; they are read in place of the disk's until it is dropped.
#[derive(Debug)]
#[must_use = "the files are shipped only while the guard lives"]
pub struct Shipped {
    paths: Vec<PathBuf>,
}

/// Ships `files` (path, bytes) to this process until the returned guard is dropped. A path
/// shipped twice at once keeps its first bytes.
pub fn ship(files: Vec<(PathBuf, Vec<u8>)>) -> Shipped {
    let mut table = table();
    let mut paths = Vec::with_capacity(files.len());
    for (path, bytes) in files {
        table
            .entry(path.clone())
            .or_insert_with(|| (bytes.into(), 0))
            .1 += 1;
        paths.push(path);
    }
    Shipped { paths }
}

impl Drop for Shipped {
    fn drop(&mut self) {
        let mut table = table();
        for path in &self.paths {
            if let Some((_, holders)) = table.get_mut(path) {
                *holders -= 1;
                if *holders == 0 {
                    table.remove(path);
                }
            }
        }
    }
}

/// The bytes of `path`: shipped, else from the disk.
pub(crate) fn read(path: &Path) -> std::io::Result<Vec<u8>> {
    if let Some((bytes, _)) = table().get(path) {
        return Ok(bytes.to_vec());
    }
    std::fs::read(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_bytes_are_read_in_place_of_the_disk_while_the_guard_lives() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.txt");
        std::fs::write(&path, b"disk").unwrap();
        let missing = dir.path().join("nowhere.txt");
        {
            let _outer = ship(vec![(path.clone(), b"shipped".to_vec())]);
            {
                let _inner = ship(vec![
                    (path.clone(), b"again".to_vec()),
                    (missing.clone(), b"here".to_vec()),
                ]);
                assert_eq!(read(&path).unwrap(), b"shipped");
                assert_eq!(read(&missing).unwrap(), b"here");
            }
            assert_eq!(read(&path).unwrap(), b"shipped");
            assert!(read(&missing).is_err());
        }
        assert_eq!(read(&path).unwrap(), b"disk");
    }
}
