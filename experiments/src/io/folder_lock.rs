//! One writer per folder: an exclusive lock on a run or comparison folder for the whole run.
//!
//! The lock is `std::fs::File::try_lock` (flock on Unix) on the folder's [`LOCK_FILE`], which
//! holds the holder's pid since a lock cannot report its holder. A second writer is refused at
//! once, naming the folder and that pid, before it reads or writes anything in the folder.
//!
//! The file is removed when the run ends, so a finished folder holds only its outputs. Removal
//! makes the classic unlink race possible (a waiter locks a file that is no longer the folder's
//! lock file), so a writer that wins the lock checks that the path still names the file it
//! locked and otherwise tries again. A file left by a killed run blocks nothing: the operating
//! system released its lock with the process.
//!
//! On a file system where locks do not work (Lustre without `-o flock`, NFS without a lock
//! daemon), `try_lock` fails with an I/O error other than "would block": the run then goes on
//! without the lock after a warning naming the folder, since refusing would stop every run
//! there; a second writer is then not detected.

use anyhow::{Context, Result, bail};
use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// The lock file inside a locked folder; nothing that reads or compares a folder counts it.
pub const LOCK_FILE: &str = ".lock";

/// The exclusive lock on one folder, released (and its file removed) on drop.
pub struct FolderLock {
    /// The locked file and its path; `None` where the file system has no working locks.
    held: Option<(File, PathBuf)>,
}

impl FolderLock {
    /// Locks `dir` (which must exist) for this process, or refuses naming the holder's pid.
    pub fn acquire(dir: &Path) -> Result<Self> {
        let path = dir.join(LOCK_FILE);
        loop {
            // Not truncated on open: until the lock is won the pid in it is the holder's.
            let mut file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .with_context(|| format!("{}: cannot open the lock file", path.display()))?;
            match file.try_lock() {
                Ok(()) => {}
                Err(TryLockError::WouldBlock) => bail!(
                    "{}: another afford run ({}) is writing into this folder; wait for it to end or choose another --out",
                    dir.display(),
                    holder(&mut file)
                ),
                Err(TryLockError::Error(e)) => {
                    #[allow(clippy::print_stderr)]
                    {
                        eprintln!(
                            "afford: warning: {}: cannot lock the folder ({e}); going on without the lock, so make sure no other run writes into it",
                            dir.display()
                        );
                    }
                    drop(file);
                    let _ = std::fs::remove_file(&path);
                    return Ok(Self { held: None });
                }
            }
            if !names_file(&path, &file) {
                continue;
            }
            file.set_len(0)
                .and_then(|()| writeln!(file, "{}", std::process::id()))
                .and_then(|()| file.flush())
                .with_context(|| format!("{}: cannot write the lock file", path.display()))?;
            crate::io::kill_point::point();
            return Ok(Self {
                held: Some((file, path)),
            });
        }
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        // Removed while still locked, so no other writer can lock this file meanwhile and
        // believe it holds the folder (see the module documentation).
        if let Some((file, path)) = self.held.take() {
            let _ = std::fs::remove_file(&path);
            drop(file);
        }
    }
}

/// "pid N" from a held lock file, or a general phrase while its holder has not written it yet.
fn holder(file: &mut File) -> String {
    let mut text = String::new();
    match file
        .read_to_string(&mut text)
        .map(|_| text.trim().parse::<u32>())
    {
        Ok(Ok(pid)) => format!("pid {pid}"),
        _ => "pid unknown".to_string(),
    }
}

/// Whether `path` still names `file` (it may have been removed by a writer that just ended).
#[cfg(unix)]
fn names_file(path: &Path, file: &File) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(path), file.metadata()) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

/// Elsewhere an open file cannot be removed, so the path names the file it was opened from.
#[cfg(not(unix))]
fn names_file(_path: &Path, _file: &File) -> bool {
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_is_refused_naming_the_pid_and_the_file_goes_with_the_first() {
        let dir = tempfile::tempdir().unwrap();
        let first = FolderLock::acquire(dir.path()).unwrap();
        let lock = dir.path().join(LOCK_FILE);
        let text = std::fs::read_to_string(&lock).unwrap();
        assert_eq!(text, format!("{}\n", std::process::id()));
        let err = FolderLock::acquire(dir.path()).err().unwrap().to_string();
        assert!(
            err.contains(&format!("pid {}", std::process::id())),
            "{err}"
        );
        assert_eq!(std::fs::read_to_string(&lock).unwrap(), text);
        drop(first);
        assert!(!lock.exists());
        let _again = FolderLock::acquire(dir.path()).unwrap();
    }

    #[test]
    fn a_file_left_by_a_dead_holder_blocks_nothing() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join(LOCK_FILE), "4000000\n").unwrap();
        let _lock = FolderLock::acquire(dir.path()).unwrap();
        let text = std::fs::read_to_string(dir.path().join(LOCK_FILE)).unwrap();
        assert_eq!(text, format!("{}\n", std::process::id()));
    }
}
