//! Every file the studies read or write: here atomic writes, JSON in files and on standard
//! output, append-only logs flushed per record; in the modules below, run folders and their
//! locks, the crash tests' kill points, and the formats (NumPy, PNG, the learner's CSV, the
//! env's derived meshes, depth input).

pub mod depth_input;
pub mod derived_store;
pub mod folder_lock;
pub mod kill_point;
pub mod learner_csv;
pub mod npy;
pub mod png;
pub mod run_folder;

use anyhow::{Context, Result};
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Writes `bytes` to `path` atomically: a temporary file beside it, flushed and synced, then
/// renamed over `path`, so a reader never sees half a file and a failure leaves no file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_all_atomic(&[(path, bytes)])
}

/// Writes every `(path, bytes)` of a command's outputs, all or none: each is staged in a
/// temporary file beside its path first, and only when every one is staged are they renamed
/// into place; a failure removes the staged files and leaves no output.
pub fn write_all_atomic(files: &[(&Path, &[u8])]) -> Result<()> {
    // A folder in an output's place would refuse its rename only after the others were in
    // place: refused before anything is staged.
    if let Some((path, _)) = files.iter().find(|(path, _)| path.is_dir()) {
        anyhow::bail!("{}: cannot write: it is a folder", path.display());
    }
    let mut staged: Vec<(PathBuf, &Path)> = Vec::with_capacity(files.len());
    for (path, bytes) in files {
        match stage(path, bytes) {
            Ok(tmp) => staged.push((tmp, path)),
            Err(e) => {
                for (tmp, _) in &staged {
                    let _ = fs::remove_file(tmp);
                }
                return Err(e);
            }
        }
    }
    for (k, (tmp, path)) in staged.iter().enumerate() {
        if let Err(e) = fs::rename(tmp, path) {
            for (tmp, _) in &staged[k..] {
                let _ = fs::remove_file(tmp);
            }
            return Err(e).with_context(|| format!("{}: cannot write", path.display()));
        }
        kill_point::point();
    }
    Ok(())
}

/// `bytes` in a synced temporary file beside `path` (its folder created), whose path it returns.
fn stage(path: &Path, bytes: &[u8]) -> Result<PathBuf> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    fs::create_dir_all(&dir).with_context(|| format!("{}: cannot create folder", dir.display()))?;
    let name = path
        .file_name()
        .with_context(|| format!("{}: not a file path", path.display()))?;
    let tmp = dir.join(format!(
        ".{}{TEMPORARY_MARK}{}-{}-{:016x}",
        name.to_string_lossy(),
        std::process::id(),
        host_tag(),
        random_tag()
    ));
    let result = (|| -> std::io::Result<()> {
        let mut f = File::create(&tmp)?;
        let (first, rest) = bytes.split_at(bytes.len() / 2);
        f.write_all(first)?;
        kill_point::point();
        f.write_all(rest)?;
        f.sync_all()
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(e).with_context(|| format!("{}: cannot write", path.display()));
    }
    kill_point::point();
    Ok(tmp)
}

/// Whether a file can be written into the folder `dir`, or into the nearest of its parents
/// that exists when it does not (the folders between would be made): a temporary file of
/// [`write_all_atomic`]'s naming is created there and removed at once, so nothing is left,
/// and a killed check leaves only what [`remove_stale_temporaries`] removes.
pub fn check_writable(dir: &Path) -> std::io::Result<()> {
    let existing = dir
        .ancestors()
        .find(|p| p.as_os_str().is_empty() || p.exists())
        .map(|p| {
            if p.as_os_str().is_empty() {
                Path::new(".")
            } else {
                p
            }
        })
        .unwrap_or(Path::new("."));
    let probe = existing.join(format!(
        ".probe{TEMPORARY_MARK}{}-{}-{:016x}",
        std::process::id(),
        host_tag(),
        random_tag()
    ));
    File::create(&probe)?;
    fs::remove_file(&probe)
}

/// What marks a temporary file of [`write_all_atomic`]: `.<name>.tmp<pid>-<host>-<random>`
/// beside `<name>`, `<host>` the writer's [`host_tag`] and `<random>` a [`random_tag`]: runs on
/// several machines share folders such as the battery cache, and their pids may be the same,
/// as may two hosts' names (containers all called `localhost`). Earlier versions wrote
/// `.<name>.tmp<pid>` and `.<name>.tmp<pid>-<host>`, which still read back.
const TEMPORARY_MARK: &str = ".tmp";

/// A random part for one temporary name (16 hex digits, no `.` or `-`): std's per-process
/// random hash keys over a counter and the clock, so two writers never pick the same name
/// however their pids and hosts meet.
fn random_tag() -> u64 {
    use std::hash::{BuildHasher, Hasher};
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let mut hasher = std::collections::hash_map::RandomState::new().build_hasher();
    hasher.write_u64(COUNTER.fetch_add(1, Ordering::Relaxed));
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    hasher.write_u128(now.as_nanos());
    hasher.finish()
}

/// This machine's mark in temporary names: the FNV-1a hash of its host name, 16 hex digits (no
/// `.` or `-`, so a name parses back whatever the host is called).
fn host_tag() -> &'static str {
    static TAG: OnceLock<String> = OnceLock::new();
    TAG.get_or_init(|| {
        let name = fs::read_to_string("/proc/sys/kernel/hostname")
            .or_else(|_| std::env::var("HOSTNAME"))
            .unwrap_or_default();
        format!("{:016x}", afford_seeds::fnv1a(name.trim().as_bytes()))
    })
}

/// The writer of a temporary file of [`write_all_atomic`] named `name`: its pid and its host's
/// tag (`None` in the names of the earliest versions, which had none; the random part, absent
/// from earlier names, plays no part), or `None` when `name` is not one.
fn temporary_writer(name: &str) -> Option<(u32, Option<&str>)> {
    let (_, writer) = name.strip_prefix('.')?.rsplit_once(TEMPORARY_MARK)?;
    match writer.split_once('-') {
        Some((pid, rest)) => {
            let host = rest.split_once('-').map_or(rest, |(host, _)| host);
            Some((pid.parse().ok()?, Some(host)))
        }
        None => Some((writer.parse().ok()?, None)),
    }
}

/// Removes the temporary files that killed writers left in `dir` and its subfolders (a
/// temporary file whose rename never came). `owned`: the caller holds `dir`'s lock, so every
/// temporary file in it is stale; otherwise (a folder that several runs share, such as the
/// battery cache) only those of this machine whose writer no longer runs are, which is known
/// where the system lists its processes in `/proc`; elsewhere, and for the files of other
/// machines, nothing is removed. Returns how many went.
pub fn remove_stale_temporaries(dir: &Path, owned: bool) -> usize {
    let processes = Path::new("/proc/self").exists();
    let stale = |(pid, host): (u32, Option<&str>)| {
        let here = host.is_none_or(|host| host == host_tag());
        owned || (processes && here && !Path::new(&format!("/proc/{pid}")).exists())
    };
    let Ok(entries) = fs::read_dir(dir) else {
        return 0;
    };
    entries
        .flatten()
        .map(|entry| {
            let path = entry.path();
            match entry.file_type() {
                Ok(t) if t.is_dir() => remove_stale_temporaries(&path, owned),
                Ok(t) if t.is_file() => {
                    let name = entry.file_name();
                    let writer = name.to_str().and_then(temporary_writer);
                    usize::from(writer.is_some_and(stale) && fs::remove_file(&path).is_ok())
                }
                _ => 0,
            }
        })
        .sum()
}

/// The key of a log record's checksum: the FNV-1a hash (16 hex digits) of the record's JSON
/// without it, so an edited or damaged record is found out on reading.
pub const CHECKSUM_KEY: &str = "checksum";

/// The record of one log line written by [`AppendLog::append_json`], or why it cannot be
/// trusted: not a JSON object of a `T`, or a checksum that does not match (a line without a
/// checksum, from a log written before records had one, is read unchecked).
pub fn checked_record<T: Serialize + DeserializeOwned>(line: &str) -> Result<T> {
    let mut fields: serde_json::Map<String, serde_json::Value> = serde_json::from_str(line)?;
    let stored = fields.remove(CHECKSUM_KEY);
    let record: T = serde_json::from_value(serde_json::Value::Object(fields))?;
    if let Some(stored) = stored {
        let json = serde_json::to_string(&record)?;
        let expected = format!("{:016x}", afford_seeds::fnv1a(json.as_bytes()));
        if stored.as_str() != Some(expected.as_str()) {
            anyhow::bail!("its checksum does not match its contents (edited or damaged)");
        }
    }
    Ok(record)
}

/// Writes `value` as pretty JSON to `path`, atomically.
pub fn write_json_atomic<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let mut text = serde_json::to_string_pretty(value)?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}

/// Reads the JSON file at `path` as a `what`. A bad file is named with the line and column
/// where serde_json found the problem, or without any when it knows none (a check that runs
/// after the whole value is read, such as the model's own, has no position).
pub fn read_json<T: DeserializeOwned>(path: &Path, what: &str) -> Result<T> {
    let text =
        fs::read_to_string(path).with_context(|| format!("{}: cannot read", path.display()))?;
    serde_json::from_str(&text).map_err(|e| {
        let message = e.to_string();
        match e.line() {
            0 => anyhow::anyhow!("{}: not a valid {what}: {message}", path.display()),
            line => {
                let suffix = format!(" at line {line} column {}", e.column());
                let message = message.strip_suffix(&suffix).unwrap_or(&message);
                anyhow::anyhow!(
                    "{}:{line}:{}: not a valid {what}: {message}",
                    path.display(),
                    e.column()
                )
            }
        }
    })
}

/// Reads a model file of either family (`afford_learner::Model`): its `model` key names the
/// family (absent in smoothed-Beta files, whose `format` names it), so an unknown name is
/// refused naming it and each family's own reader gives its own messages.
pub fn read_model(path: &Path) -> Result<afford_learner::Model> {
    use afford_learner::{BayesLogistic, Model, ModelKind, SmoothedBeta};
    #[derive(serde::Deserialize)]
    struct Peek {
        model: Option<serde_json::Value>,
        format: Option<serde_json::Value>,
    }
    let text =
        fs::read_to_string(path).with_context(|| format!("{}: cannot read", path.display()))?;
    let peek = serde_json::from_str::<Peek>(&text).ok();
    let named = peek.as_ref().and_then(|p| p.model.as_ref());
    let kind = match named {
        Some(value) => match value.as_str().and_then(|name| {
            [ModelKind::SmoothedBeta, ModelKind::BayesLogistic]
                .into_iter()
                .find(|k| k.name() == name)
        }) {
            Some(kind) => kind,
            None => anyhow::bail!(
                "{}: model = {value}: not a model family (smoothed-beta, bayes-logistic)",
                path.display()
            ),
        },
        None => peek
            .as_ref()
            .and_then(|p| p.format.as_ref()?.as_str().and_then(ModelKind::of_format))
            .unwrap_or_default(),
    };
    Ok(match kind {
        ModelKind::SmoothedBeta => Model::from(read_json::<SmoothedBeta>(path, "model")?),
        ModelKind::BayesLogistic => Model::from(read_json::<BayesLogistic>(path, "model")?),
    })
}

/// Prints `value` as one JSON object on standard output: the result of a command.
pub fn print_json<T: Serialize>(value: &T) -> Result<()> {
    let mut text = serde_json::to_string(value)?;
    text.push('\n');
    print_text(&text)
}

/// Prints `text` as it is on standard output (a one-screen summary, a configuration): it is
/// the result of the command. A failure names standard output ("standard output: cannot
/// write: No space left on device"), as a file's names the file.
pub fn print_text(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .context("standard output: cannot write")
}

/// Refuses an output path whose extension is not `ext`.
pub fn require_extension(path: &Path, ext: &str, what: &str) -> Result<()> {
    let ok = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case(ext));
    if !ok {
        anyhow::bail!("{}: {what} must be a .{ext} file", path.display());
    }
    Ok(())
}

/// An append-only log of lines (JSON Lines, for example), flushed after every line so a killed
/// run loses at most the line being written.
pub struct AppendLog {
    file: File,
    path: PathBuf,
}

impl AppendLog {
    /// Opens `path` for appending, creating it (and its folder) if needed.
    pub fn open(path: &Path) -> Result<Self> {
        if let Some(dir) = path.parent() {
            fs::create_dir_all(dir).with_context(|| format!("{}: cannot create", dir.display()))?;
        }
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .with_context(|| format!("{}: cannot open for appending", path.display()))?;
        Ok(Self {
            file,
            path: path.to_path_buf(),
        })
    }

    /// Appends one line (a newline is added) and flushes it to the operating system.
    pub fn append_line(&mut self, line: &str) -> Result<()> {
        let mut buf = Vec::with_capacity(line.len() + 1);
        buf.extend_from_slice(line.as_bytes());
        buf.push(b'\n');
        let (first, rest) = buf.split_at(buf.len() / 2);
        self.file
            .write_all(first)
            .and_then(|_| {
                kill_point::point();
                self.file.write_all(rest)
            })
            .and_then(|_| self.file.flush())
            .with_context(|| format!("{}: cannot append", self.path.display()))?;
        kill_point::point();
        Ok(())
    }

    /// Serialises `record` as one JSON line with its checksum ([`checked_record`]) and
    /// appends it.
    pub fn append_json<T: Serialize>(&mut self, record: &T) -> Result<()> {
        let json = serde_json::to_string(record)?;
        let checksum = format!(
            "\"{CHECKSUM_KEY}\":\"{:016x}\"",
            afford_seeds::fnv1a(json.as_bytes())
        );
        let line = match json.strip_suffix('}') {
            Some("{") => format!("{{{checksum}}}"),
            Some(body) => format!("{body},{checksum}}}"),
            None => anyhow::bail!(
                "{}: a log record must be a JSON object",
                self.path.display()
            ),
        };
        self.append_line(&line)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_temporary_name_tells_its_writer_and_host() {
        let name = format!(
            ".a.json{TEMPORARY_MARK}{}-{}",
            std::process::id(),
            host_tag()
        );
        assert_eq!(
            temporary_writer(&name),
            Some((std::process::id(), Some(host_tag())))
        );
        let written = format!(
            ".a.json{TEMPORARY_MARK}{}-{}-{:016x}",
            std::process::id(),
            host_tag(),
            random_tag()
        );
        assert_eq!(
            temporary_writer(&written),
            Some((std::process::id(), Some(host_tag())))
        );
        assert_ne!(random_tag(), random_tag());
        assert_eq!(temporary_writer(".a.json.tmp12"), Some((12, None)));
        assert_eq!(temporary_writer("a.json.tmp12"), None);
        assert_eq!(temporary_writer(".a.json.tmpx-00"), None);
        assert_eq!(temporary_writer(".a.json"), None);
    }

    /// Runs on other machines share the battery cache: their temporary files are theirs to
    /// finish, whatever pid they carry, unless the folder is this run's own.
    #[test]
    fn only_this_machines_dead_writers_leave_stale_temporaries_in_a_shared_folder() {
        if !Path::new("/proc/self").exists() {
            return;
        }
        let dir = tempfile::tempdir().unwrap();
        // Above the kernel's largest pid (2^22), so no process has it.
        let dead = 4_194_305;
        let names = [
            format!(".b.json{TEMPORARY_MARK}{dead}-{}", host_tag()),
            format!(".c.json{TEMPORARY_MARK}{dead}"),
            format!(
                ".g.json{TEMPORARY_MARK}{dead}-{}-0011223344556677",
                host_tag()
            ),
            format!(".d.json{TEMPORARY_MARK}{dead}-0123456789abcdef"),
            format!(
                ".e.json{TEMPORARY_MARK}{}-{}",
                std::process::id(),
                host_tag()
            ),
            format!(".f.json{TEMPORARY_MARK}{dead}-0123456789abcdef-0011223344556677"),
        ];
        for name in &names {
            fs::write(dir.path().join(name), "{").unwrap();
        }
        assert_eq!(remove_stale_temporaries(dir.path(), false), 3);
        let mut left: Vec<String> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        left.sort();
        assert_eq!(left, names[3..]);
        assert_eq!(remove_stale_temporaries(dir.path(), true), 3);
    }
}
