//! Shards of a comparison: `afford compare --shard K/N` runs only the run units of shard K, into a folder of its own; `afford report` merges the shard folders back.
//!
//! The partition is fixed by the units' order alone ([`super::units::run_units`]: entry by entry
//! in configuration order, seed by seed): the run unit at index i (from 0) belongs to shard
//! (i mod N) + 1. Dealing the units round-robin spreads each entry's seeds over the shards, so
//! shards of a comparison whose entries differ in cost take about the same time. A shard folder
//! is a comparison folder (the whole `config.toml`, `battery.json`, `runs/`) whose `metrics.csv`
//! holds its runs only and whose [`SHARD_FILE`] names the shard and its runs; it has no report.
//! The merge checks the set by those names: every run of the configuration in exactly one
//! folder, so a missing or repeated shard is named rather than silently averaged over.

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

use super::units::RunUnit;
use crate::io::write_json_atomic;

/// The record of a shard folder: which shard it is and the ids of its runs.
pub const SHARD_FILE: &str = "shard.json";

/// Shard `index` of `count` (both from 1), as `--shard K/N` writes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// K: which shard, from 1.
    pub index: usize,
    /// N: how many shards.
    pub count: usize,
}

impl Shard {
    /// Reads `K/N` with 1 ≤ K ≤ N.
    pub fn parse(text: &str) -> Result<Self> {
        let expected = || format!("--shard {text}: expected K/N, shard K of N with 1 <= K <= N");
        let (k, n) = text.split_once('/').with_context(expected)?;
        let (Ok(index), Ok(count)) = (k.trim().parse::<usize>(), n.trim().parse::<usize>()) else {
            bail!(expected());
        };
        if index == 0 || count == 0 || index > count {
            bail!(expected());
        }
        Ok(Self { index, count })
    }

    /// The run units of this shard among all the comparison's `runs`; refuses more shards
    /// than runs (a shard with nothing to run is a mistake in the job script).
    pub fn select(&self, runs: &[RunUnit]) -> Result<Vec<RunUnit>> {
        if self.count > runs.len() {
            bail!(
                "--shard {self}: {} shards for {} runs; N must be at most the number of runs",
                self.count,
                runs.len()
            );
        }
        Ok(runs
            .iter()
            .enumerate()
            .filter(|(i, _)| i % self.count == self.index - 1)
            .map(|(_, unit)| unit.clone())
            .collect())
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The contents of [`SHARD_FILE`].
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardRecord {
    /// Which shard the folder holds.
    pub shard: Shard,
    /// The ids of its runs, in unit order.
    pub runs: Vec<String>,
}

impl ShardRecord {
    /// The record of `shard` running `runs`.
    pub fn new(shard: Shard, runs: &[RunUnit]) -> Self {
        Self {
            shard,
            runs: runs.iter().map(|u| u.id.clone()).collect(),
        }
    }

    /// Writes the record into the folder `dir`.
    pub fn write(&self, dir: &Path) -> Result<()> {
        write_json_atomic(&dir.join(SHARD_FILE), self)
    }

    /// The record of the folder `dir`, `None` when it holds no shard.
    pub fn read(dir: &Path) -> Result<Option<Self>> {
        let path = dir.join(SHARD_FILE);
        if !path.exists() {
            return Ok(None);
        }
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("{}: cannot read", path.display()))?;
        let record = serde_json::from_str(&text)
            .with_context(|| format!("{}: not a shard record", path.display()))?;
        Ok(Some(record))
    }
}

/// Refuses to continue the comparison folder `dir` as `wanted` (a shard, or `None` for a whole
/// comparison) when it holds something else; a folder without `config.toml` is new.
pub fn check_resume(dir: &Path, wanted: Option<Shard>) -> Result<()> {
    if !dir.join(crate::run_folder::CONFIG_FILE).exists() {
        return Ok(());
    }
    let found = ShardRecord::read(dir)?.map(|r| r.shard);
    match (found, wanted) {
        (Some(found), Some(wanted)) if found != wanted => bail!(
            "{}: holds shard {found}, not {wanted}; resume it with --shard {found}",
            dir.display()
        ),
        (Some(found), None) => bail!(
            "{}: holds shard {found}; resume it with --shard {found}",
            dir.display()
        ),
        (None, Some(wanted)) => bail!(
            "{}: holds a whole comparison, not shard {wanted}; resume it without --shard",
            dir.display()
        ),
        _ => Ok(()),
    }
}

/// Refuses a set of shard folders (each with its record) that does not hold every one of
/// `runs` exactly once, naming the first run missing or repeated, or a run the config lacks.
pub fn check_cover(runs: &[RunUnit], folders: &[(PathBuf, ShardRecord)]) -> Result<()> {
    for (dir, record) in folders {
        if let Some(stray) = record
            .runs
            .iter()
            .find(|id| !runs.iter().any(|u| &u.id == *id))
        {
            bail!(
                "{}: holds run {stray}, which its config.toml does not name",
                dir.join(SHARD_FILE).display()
            );
        }
    }
    for unit in runs {
        let holders: Vec<&PathBuf> = folders
            .iter()
            .filter(|(_, record)| record.runs.contains(&unit.id))
            .map(|(dir, _)| dir)
            .collect();
        match holders.as_slice() {
            [] => bail!(
                "run {} is in no shard folder (is a shard missing?)",
                unit.id
            ),
            [_] => {}
            [a, b, ..] => bail!(
                "run {} is in two shard folders: {} and {}",
                unit.id,
                a.display(),
                b.display()
            ),
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn units(n: usize) -> Vec<RunUnit> {
        (0..n)
            .map(|i| RunUnit {
                id: format!("s__{i}"),
                entry: 0,
                seed: i as u64,
            })
            .collect()
    }

    #[test]
    fn shards_parse_and_deal_the_units_round_robin() {
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { index: 2, count: 3 });
        for bad in ["0/2", "3/2", "1/0", "junk", "1/", "/2", "-1/2", "1/2/3"] {
            let e = Shard::parse(bad).unwrap_err().to_string();
            assert!(e.contains(bad) && !e.contains('\n'), "{bad}: {e}");
        }
        let all = units(7);
        let ids = |k| -> Vec<String> {
            let shard = Shard { index: k, count: 3 };
            shard
                .select(&all)
                .unwrap()
                .into_iter()
                .map(|u| u.id)
                .collect()
        };
        assert_eq!(ids(1), ["s__0", "s__3", "s__6"]);
        assert_eq!(ids(2), ["s__1", "s__4"]);
        assert_eq!(ids(3), ["s__2", "s__5"]);
        assert!(Shard { index: 1, count: 8 }.select(&all).is_err());
    }

    #[test]
    fn a_set_of_shards_must_hold_every_run_once() {
        let all = units(3);
        let record = |k, runs: &[&str]| ShardRecord {
            shard: Shard { index: k, count: 2 },
            runs: runs.iter().map(|s| s.to_string()).collect(),
        };
        let one = (PathBuf::from("one"), record(1, &["s__0", "s__2"]));
        let two = (PathBuf::from("two"), record(2, &["s__1"]));
        assert!(check_cover(&all, &[one.clone(), two.clone()]).is_ok());
        let missing = check_cover(&all, std::slice::from_ref(&one)).unwrap_err();
        assert!(
            missing
                .to_string()
                .contains("run s__1 is in no shard folder")
        );
        let twice = check_cover(&all, &[one.clone(), two, one]).unwrap_err();
        assert!(
            twice
                .to_string()
                .contains("run s__0 is in two shard folders: one and one")
        );
    }
}
