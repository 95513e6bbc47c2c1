//! Run folders: locked for one writer, the resolved config written first, `meta.json`, and the
//! resume/overwrite rules.

use anyhow::{Context, Result, bail};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

/// The file every run folder starts with: the fully resolved configuration.
pub const CONFIG_FILE: &str = "config.toml";

/// The strategy kind `config.toml` records for a strategy written in Python (`[strategy]
/// name` of a run, `kind` of a comparison's entry), beside the callable's qualified name
/// (`callable`): such a folder is resumed from Python, which holds the callable.
pub const PYTHON_KIND: &str = "python";

use crate::io::folder_lock::{FolderLock, LOCK_FILE};
use crate::io::kill_point;
use crate::io::{remove_stale_temporaries, write_atomic, write_json_atomic};

/// A run folder whose `config.toml` holds the fully resolved configuration of its run, locked
/// against other writers while this value lives.
pub struct RunFolder {
    dir: PathBuf,
    _lock: FolderLock,
    started: SystemTime,
    resumed: bool,
}

/// The contents of `meta.json`.
#[derive(Serialize)]
struct Meta<'a> {
    afford_version: &'a str,
    git_commit: Option<String>,
    command: &'a str,
    started_unix_s: f64,
    ended_unix_s: Option<f64>,
    wall_s: Option<f64>,
    resumed: bool,
}

impl RunFolder {
    /// Opens `dir` for a run of `command` with `config`.
    ///
    /// The folder is locked first: while another process writes into it, the open is refused
    /// naming that process, and nothing in the folder is read or changed. Then the temporary
    /// files a killed writer left in it are removed, so a folder killed before its
    /// `config.toml` was in place counts as new (resumed or not).
    /// A new or empty folder gets `config.toml` at once. A folder that already holds a run is
    /// reopened only with `resume`, and only if its `config.toml` equals `config`; otherwise the
    /// first differing key is named. Without `resume`, a folder holding a run is refused and
    /// nothing in it is touched. `meta.json` is written (unfinished) once the folder is open.
    pub fn open<C: Serialize>(dir: &Path, command: &str, config: &C, resume: bool) -> Result<Self> {
        let folder = Self::claim(dir, config, resume)?;
        folder.write_meta(command, false)?;
        Ok(folder)
    }

    /// [`open`](Self::open) without writing `meta.json`: for a writer that may refuse its
    /// input after opening and then leaves the folder as it was (an ask/tell session).
    pub fn claim<C: Serialize>(dir: &Path, config: &C, resume: bool) -> Result<Self> {
        let wanted = toml::Value::try_from(config).context("config does not serialise to TOML")?;
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create folder", dir.display()))?;
        kill_point::point();
        let lock = FolderLock::acquire(dir)?;
        let path = dir.join(CONFIG_FILE);
        if path.exists() && !resume {
            bail!(
                "{} already holds a run; pass --resume to continue it or choose another --out",
                dir.display()
            );
        }
        remove_stale_temporaries(dir, true);
        let resumed = if path.exists() {
            let text = std::fs::read_to_string(&path)
                .with_context(|| format!("{}: cannot read", path.display()))?;
            let found: toml::Value = toml::from_str(&text)
                .with_context(|| format!("{}: not a valid config", path.display()))?;
            if let Some(key) = first_difference(&found, &wanted, "") {
                bail!(
                    "{}: cannot resume: the folder's config differs at key '{key}'",
                    path.display()
                );
            }
            true
        } else {
            let mut entries = std::fs::read_dir(dir)?;
            if resume && entries.any(|e| !e.is_ok_and(|e| e.file_name() == LOCK_FILE)) {
                bail!("{}: cannot resume: no config.toml in it", dir.display());
            }
            let text = toml::to_string_pretty(config).context("config does not serialise")?;
            write_atomic(&path, text.as_bytes())?;
            false
        };
        let folder = Self {
            dir: dir.to_path_buf(),
            _lock: lock,
            started: SystemTime::now(),
            resumed,
        };
        Ok(folder)
    }

    /// The folder's path.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// A path inside the folder.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Whether this run continues an earlier one.
    pub fn resumed(&self) -> bool {
        self.resumed
    }

    /// Writes `meta.json`: at the start (`finished = false`) and again when the run ends.
    pub fn write_meta(&self, command: &str, finished: bool) -> Result<()> {
        let started = unix_seconds(self.started);
        let ended = finished.then(|| unix_seconds(SystemTime::now()));
        let meta = Meta {
            afford_version: env!("CARGO_PKG_VERSION"),
            git_commit: git_commit(),
            command,
            started_unix_s: started,
            ended_unix_s: ended,
            wall_s: ended.map(|e| e - started),
            resumed: self.resumed,
        };
        write_json_atomic(&self.path("meta.json"), &meta)
    }
}

/// The qualified names of the Python strategies a config records: its `[strategy]` (a run)
/// or its `[[strategies]]` entries (a comparison) of kind [`PYTHON_KIND`].
pub fn python_callables(config: &toml::Value) -> Vec<String> {
    let single = config.get("strategy").into_iter();
    let entries = config
        .get("strategies")
        .and_then(toml::Value::as_array)
        .into_iter()
        .flatten();
    single
        .filter(|s| s.get("name").and_then(toml::Value::as_str) == Some(PYTHON_KIND))
        .chain(entries.filter(|e| e.get("kind").and_then(toml::Value::as_str) == Some(PYTHON_KIND)))
        .map(|s| {
            let callable = s.get("callable").and_then(toml::Value::as_str);
            callable.unwrap_or("?").to_string()
        })
        .collect()
}

/// Refuses to resume from the command line a folder whose `config.toml` records Python
/// strategies: only the Python process that has the callables can continue it.
pub fn refuse_python_resume(dir: &Path) -> Result<()> {
    let path = dir.join(CONFIG_FILE);
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(());
    };
    let Ok(config) = toml::from_str::<toml::Value>(&text) else {
        return Ok(());
    };
    let callables = python_callables(&config);
    if callables.is_empty() {
        return Ok(());
    }
    let call = if config.get("strategies").is_some() {
        "afford.compare(config, out=..., strategies={...}, resume=True)"
    } else {
        "afford.explore(strategy, out=..., resume=True)"
    };
    bail!(
        "{}: records Python strategies ({}); resume it from Python: {call}",
        path.display(),
        callables.join(", ")
    )
}

/// The dotted path of the first key where two TOML values differ, if any.
pub fn first_difference(a: &toml::Value, b: &toml::Value, prefix: &str) -> Option<String> {
    let join = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match (a, b) {
        (toml::Value::Table(ta), toml::Value::Table(tb)) => {
            let mut keys: Vec<&String> = ta.keys().chain(tb.keys()).collect();
            keys.sort();
            keys.dedup();
            keys.into_iter().find_map(|k| match (ta.get(k), tb.get(k)) {
                (Some(va), Some(vb)) => first_difference(va, vb, &join(k)),
                _ => Some(join(k)),
            })
        }
        _ if a == b => None,
        _ => Some(if prefix.is_empty() {
            "(root)".to_string()
        } else {
            prefix.to_string()
        }),
    }
}

/// A UTC timestamp `YYYYmmdd-HHMMSS` for default run-folder names.
pub fn timestamp() -> String {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (days, rem) = ((secs / 86_400) as i64, secs % 86_400);
    // Howard Hinnant's civil_from_days.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1_460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}{month:02}{day:02}-{:02}{:02}{:02}",
        rem / 3_600,
        rem % 3_600 / 60,
        rem % 60
    )
}

fn unix_seconds(t: SystemTime) -> f64 {
    t.duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// The commit afford was built from, when the source tree is a git checkout.
fn git_commit() -> Option<String> {
    let out = std::process::Command::new("git")
        .args(["rev-parse", "HEAD"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize)]
    struct Cfg {
        trials: u32,
        env: Inner,
    }
    #[derive(Serialize)]
    struct Inner {
        noise: f64,
    }

    #[test]
    fn resume_refuses_a_different_config_naming_the_key() {
        let dir = tempfile::tempdir().unwrap();
        let a = Cfg {
            trials: 5,
            env: Inner { noise: 0.01 },
        };
        RunFolder::open(dir.path(), "test", &a, false).unwrap();
        let b = Cfg {
            trials: 5,
            env: Inner { noise: 0.02 },
        };
        let err = RunFolder::open(dir.path(), "test", &b, true).err().unwrap();
        assert!(err.to_string().contains("'env.noise'"), "{err}");
        assert!(RunFolder::open(dir.path(), "test", &a, false).is_err());
        assert!(
            RunFolder::open(dir.path(), "test", &a, true)
                .unwrap()
                .resumed()
        );
    }

    #[test]
    fn a_folder_recording_python_strategies_is_refused_to_the_command_line() {
        let dir = tempfile::tempdir().unwrap();
        refuse_python_resume(dir.path()).unwrap();
        let run = "trials = 3\n[strategy]\nname = \"python\"\ncallable = \"m.f\"\n";
        std::fs::write(dir.path().join(CONFIG_FILE), run).unwrap();
        let err = refuse_python_resume(dir.path()).unwrap_err().to_string();
        assert!(err.contains("records Python strategies (m.f)"), "{err}");
        assert!(err.contains("afford.explore("), "{err}");
        let comparison = "[[strategies]]\nname = \"random\"\n\n[[strategies]]\nname = \"mine\"\n\
                          kind = \"python\"\ncallable = \"m.g\"\n";
        std::fs::write(dir.path().join(CONFIG_FILE), comparison).unwrap();
        let err = refuse_python_resume(dir.path()).unwrap_err().to_string();
        assert!(
            err.contains("(m.g)") && err.contains("afford.compare("),
            "{err}"
        );
        let built_in = "[[strategies]]\nname = \"random\"\n[strategy]\nname = \"greedy\"\n";
        std::fs::write(dir.path().join(CONFIG_FILE), built_in).unwrap();
        refuse_python_resume(dir.path()).unwrap();
    }

    #[test]
    fn timestamp_has_its_shape() {
        let t = timestamp();
        assert_eq!(t.len(), 15);
        assert_eq!(&t[8..9], "-");
    }
}
