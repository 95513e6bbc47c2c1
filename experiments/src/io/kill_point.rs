//! Kill points: where the crash-consistency tests stop the process, one place for every state a
//! kill can leave on disk.
//!
//! With `AFFORD_KILL_AT=k` in the environment, the k-th point the process reaches ends it at
//! once with exit code [`KILLED`]: no destructor runs and nothing more is written, which on
//! disk is what `kill -9` leaves there (every file is written unbuffered, so each byte written
//! before the point is in its file). The points are those of [`crate::io`] and the folder
//! lock: half of a file's bytes in its temporary file (a torn write), the temporary file
//! complete, each rename, half of a log line, each full log line, a folder created, a lock's
//! pid written. A test reaches every one in turn by running the same command with k = 1, 2, …
//! until it ends normally. Without the variable (or with a value that is not a count) a point
//! does nothing but read a flag.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

/// The environment variable naming the point at which to stop (counted from 1).
pub const VARIABLE: &str = "AFFORD_KILL_AT";

/// The exit code of a process stopped at a kill point.
pub const KILLED: i32 = 86;

static KILL_AT: OnceLock<Option<u64>> = OnceLock::new();
static REACHED: AtomicU64 = AtomicU64::new(0);

/// One kill point: ends the process here if this is the point `AFFORD_KILL_AT` names.
pub fn point() {
    let kill_at = KILL_AT.get_or_init(|| std::env::var(VARIABLE).ok()?.parse().ok());
    if let Some(k) = *kill_at
        && REACHED.fetch_add(1, Ordering::SeqCst) + 1 == k
    {
        std::process::exit(KILLED);
    }
}
