//! Loading TOML configurations and reporting their errors in one style.
//!
//! Parse errors (unknown keys, wrong types) come from serde as `FILE:LINE:COL: message`. A value
//! that parses but is out of range is an [`Invalid`] (dotted key, value, problem), found by a
//! config's own `check`, and [`locate`] turns it into `FILE:LINE: key = value: problem`, with the
//! line of the key in the file's text ([`line_of_key`]) or without a line when the key is not in
//! the file (a default value). `afford compare` and `afford reproduce` both report this way.

use anyhow::{Result, anyhow};
use serde::de::DeserializeOwned;
use std::path::Path;

/// Reads and parses the TOML file at `path` into `T` (whose serde attributes should include
/// `deny_unknown_fields`), with errors of the form `FILE:LINE:COL: message`.
pub fn load_toml<T: DeserializeOwned>(path: &Path) -> Result<T> {
    Source::read(path)?.parse()
}

/// A configuration's text and the name its errors carry, kept to locate a bad value.
#[derive(Debug, Clone, PartialEq)]
pub struct Source {
    /// The file's path as shown, or the name of an embedded default.
    pub name: String,
    /// The TOML text.
    pub text: String,
}

impl Source {
    /// The file at `path`.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| anyhow!("{}: cannot read: {e}", path.display()))?;
        Ok(Self {
            name: path.display().to_string(),
            text,
        })
    }

    /// An embedded default named `name`.
    pub fn embedded(name: &str, text: &str) -> Self {
        Self {
            name: name.to_string(),
            text: text.to_string(),
        }
    }

    /// The text parsed into `T`.
    pub fn parse<T: DeserializeOwned>(&self) -> Result<T> {
        parse_toml(&self.text, &self.name)
    }
}

/// Parses TOML `text` (named `origin` in errors) into `T`.
pub fn parse_toml<T: DeserializeOwned>(text: &str, origin: &str) -> Result<T> {
    toml::from_str(text).map_err(|e| {
        let message = e.message().trim().to_string();
        match e.span() {
            Some(span) => {
                let (line, col) = line_col(text, span.start);
                anyhow!("{origin}:{line}:{col}: {message}")
            }
            None => anyhow!("{origin}: {message}"),
        }
    })
}

/// A value out of range: the dotted key, the value and what is wrong with it.
#[derive(Debug, Clone, PartialEq)]
pub struct Invalid {
    /// The dotted key (`battery.poses`, `strategies.name`).
    pub key: String,
    /// The value as written (empty when the problem is not one value's).
    pub value: String,
    /// What is wrong, in a few words.
    pub problem: String,
}

impl std::error::Error for Invalid {}

/// An [`Invalid`] of `key`.
pub fn invalid(key: &str, value: impl ToString, problem: impl Into<String>) -> Invalid {
    Invalid {
        key: key.to_string(),
        value: value.to_string(),
        problem: problem.into(),
    }
}

/// Refuses `value` of `key` below `min`.
pub fn at_least<T: PartialOrd + std::fmt::Display>(
    key: &str,
    value: T,
    min: T,
) -> Result<(), Invalid> {
    if value < min {
        return Err(invalid(key, &value, format!("must be at least {min}")));
    }
    Ok(())
}

/// `key = value: problem` (`key: problem` without a value).
impl std::fmt::Display for Invalid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.value.is_empty() {
            write!(f, "{}: {}", self.key, self.problem)
        } else {
            write!(f, "{} = {}: {}", self.key, self.value, self.problem)
        }
    }
}

/// One error line for `invalid` in the configuration `source` (`None`: a configuration that
/// came from no text): `FILE:LINE: key = value: problem`, without the line when the key is not
/// in the text.
pub fn locate(source: Option<&Source>, invalid: &Invalid) -> anyhow::Error {
    match source {
        Some(Source { name, text }) => match line_of_key(text, &invalid.key, &invalid.value) {
            Some(line) => anyhow!("{name}:{line}: {invalid}"),
            None => anyhow!("{name}: {invalid}"),
        },
        None => anyhow!("{invalid}"),
    }
}

/// The 1-based line of dotted `key` in TOML `text` (a `strategies.*` key looks in the
/// `[[strategies]]` tables, `battery[1].poses` in the second `[[battery]]` table), preferring
/// the line where it is set to `value`; `None` when the key is not in the text.
pub fn line_of_key(text: &str, key: &str, value: &str) -> Option<usize> {
    let (table, leaf) = match key.rsplit_once('.') {
        Some((t, l)) => (Some(t), l),
        None => (None, key),
    };
    let (table, index) = match table.and_then(|t| t.strip_suffix(']')?.split_once('[')) {
        Some((base, i)) => (Some(base), Some(i.parse::<usize>().ok()?)),
        None => (table, None),
    };
    let mut in_table = table.is_none();
    let mut tables_seen = 0;
    let mut first = None;
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.starts_with('[') {
            let header = line.trim_matches(|c| c == '[' || c == ']').trim();
            if table.is_none() && header == leaf {
                return Some(i + 1);
            }
            let same_table = Some(header) == table;
            in_table = same_table && index.is_none_or(|n| n == tables_seen);
            tables_seen += usize::from(same_table);
            continue;
        }
        let Some((k, v)) = line.split_once('=') else {
            continue;
        };
        if k.trim() == leaf && in_table {
            if v.trim().trim_matches('"') == value {
                return Some(i + 1);
            }
            first = first.or(Some(i + 1));
        }
    }
    first
}

/// 1-based line and column of byte `offset` in `text`.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before
        .rfind('\n')
        .map_or(before.len(), |i| before.len() - i - 1)
        + 1;
    (line, col)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Deserialize, Debug)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Demo {
        trials: u32,
    }

    #[test]
    fn unknown_key_is_named_with_its_line() {
        let err = parse_toml::<Demo>("trials = 3\nbogus = 1\n", "x.toml").unwrap_err();
        let text = err.to_string();
        assert!(text.starts_with("x.toml:2:1:"), "{text}");
        assert!(text.contains("bogus"), "{text}");
    }

    #[test]
    fn keys_are_found_in_their_table() {
        let text = "seeds = 0\n[battery]\nseed = 3\nposes = 0\n[analysis]\nconfidence = 2\n";
        assert_eq!(line_of_key(text, "seeds", "0"), Some(1));
        assert_eq!(line_of_key(text, "battery.poses", "0"), Some(4));
        assert_eq!(line_of_key(text, "analysis.confidence", "2"), Some(6));
        assert_eq!(line_of_key(text, "trials", "1"), None);
        let text = "[[strategies]]\nname = \"a\"\n[[strategies]]\nname = \"b\"\n";
        assert_eq!(line_of_key(text, "strategies.name", "b"), Some(4));
        assert_eq!(line_of_key(text, "strategies.name", "c"), Some(2));
        let text = "[[battery]]\nposes = 0\n[[battery]]\nname = \"k\"\nposes = 0\n";
        assert_eq!(line_of_key(text, "battery[1].poses", "0"), Some(5));
        assert_eq!(line_of_key(text, "battery[0].poses", "0"), Some(2));
        assert_eq!(line_of_key(text, "battery[0].name", "novel"), None);
        assert_eq!(line_of_key(text, "battery.poses", "0"), Some(2));
    }

    #[test]
    fn invalid_values_are_located_in_their_file() {
        let bad = at_least("battery.poses", 0u64, 1).unwrap_err();
        let text = "seeds = 2\n\n[battery]\nposes = 0\n";
        assert_eq!(
            locate(Some(&Source::embedded("b.toml", text)), &bad).to_string(),
            "b.toml:4: battery.poses = 0: must be at least 1"
        );
        assert_eq!(
            locate(Some(&Source::embedded("b.toml", "")), &bad).to_string(),
            "b.toml: battery.poses = 0: must be at least 1"
        );
        assert_eq!(
            locate(None, &invalid("explore", "", "bad")).to_string(),
            "explore: bad"
        );
    }

    #[test]
    fn wrong_type_is_named_with_its_line() {
        let err = parse_toml::<Demo>("\ntrials = \"many\"\n", "y.toml").unwrap_err();
        assert!(err.to_string().starts_with("y.toml:2:"), "{err}");
    }
}
