//! Loading TOML configurations and reporting their errors in one style.
//!
//! Parse errors (unknown keys, wrong types) come from serde as `FILE:LINE:COL: message`. A value
//! that parses but is out of range is an [`Invalid`] (dotted key, value, problem), found by a
//! config's own `check`, and [`locate`] turns it into `FILE:LINE: key = value: problem`, with the
//! line of the key in the file's text ([`line_of_key`]) or without a line when the key is not in
//! the file (a default value). `afford compare` and `afford reproduce` both report this way.

use anyhow::{Context, Result, anyhow};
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
            .with_context(|| format!("{}: cannot read", path.display()))?;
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

    /// A configuration given as a JSON object (a Python dict), named `name`, as TOML text:
    /// `null`, which TOML cannot hold, is refused.
    pub fn from_json(name: &str, json: &str) -> Result<Self> {
        let value: serde_json::Value =
            serde_json::from_str(json).map_err(|e| anyhow!("{name}: not a JSON object: {e}"))?;
        let table = toml::Value::try_from(value).map_err(|e| anyhow!("{name}: {e}"))?;
        let text = toml::to_string(&table).map_err(|e| anyhow!("{name}: {e}"))?;
        Ok(Self::embedded(name, &text))
    }

    /// The text parsed into `T`.
    pub fn parse<T: DeserializeOwned>(&self) -> Result<T> {
        parse_toml(&self.text, &self.name)
    }
}

/// Parses TOML `text` (named `origin` in errors) into `T`, fixed-length values read as exactly
/// their length (`afford_env::exact`, the rule of every configuration and catalogue).
pub fn parse_toml<T: DeserializeOwned>(text: &str, origin: &str) -> Result<T> {
    afford_env::exact::from_toml(text).map_err(|e| {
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

/// Refuses `value` of `key` outside `[min, max]`: every size of a config has a documented
/// bound, so what cannot fit is refused before anything is written.
pub fn within<T: PartialOrd + std::fmt::Display>(
    key: &str,
    value: T,
    min: T,
    max: T,
) -> Result<(), Invalid> {
    if value < min || value > max {
        return Err(invalid(key, &value, format!("must be in [{min}, {max}]")));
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

/// The 1-based line of dotted `key` in TOML `text`, preferring the line where it is set to
/// `value`; `None` when the key is not in the text. A segment `name[i]` is the i-th table of
/// the array `name` (`battery[1].poses`: the second `[[battery]]` table); a segment naming an
/// array without an index looks in each of its tables (`strategies.name`). Keys are found in
/// the parsed document, so subtables (`[strategies.env.hand]`) and dotted keys
/// (`env.hand.opening = 0.16`) are found alike.
pub fn line_of_key(text: &str, key: &str, value: &str) -> Option<usize> {
    let document = toml::de::DeTable::parse(text).ok()?;
    let path = key
        .split('.')
        .map(|segment| match segment.strip_suffix(']') {
            Some(indexed) => {
                let (name, index) = indexed.split_once('[')?;
                Some((name, Some(index.parse::<usize>().ok()?)))
            }
            None => Some((segment, None)),
        })
        .collect::<Option<Vec<_>>>()?;
    let mut found = Vec::new();
    find_key(text, document.get_ref(), &path, value, &mut found);
    let (offset, _) = found
        .iter()
        .find(|(_, has_value)| *has_value)
        .or(found.first())?;
    Some(line_col(text, *offset).0)
}

/// A path segment: a key, and the index of a table in the array it names.
type Segment<'a> = (&'a str, Option<usize>);

/// Pushes onto `found` the offset of every place `path` leads to in `table`, and whether the
/// value there reads as `value`.
fn find_key(
    text: &str,
    table: &toml::de::DeTable,
    path: &[Segment],
    value: &str,
    found: &mut Vec<(usize, bool)>,
) {
    let Some((&(name, index), rest)) = path.split_first() else {
        return;
    };
    let Some((key, entry)) = table.iter().find(|(k, _)| k.get_ref().as_ref() == name) else {
        return;
    };
    let mut visit = |offset: usize, item: &toml::Spanned<toml::de::DeValue>| match item.get_ref() {
        toml::de::DeValue::Table(inner) if !rest.is_empty() => {
            find_key(text, inner, rest, value, found)
        }
        _ if rest.is_empty() => {
            let written = text.get(item.span()).unwrap_or("").trim().trim_matches('"');
            found.push((offset, written == value));
        }
        _ => {}
    };
    match (entry.get_ref(), index) {
        (toml::de::DeValue::Array(items), Some(i)) => {
            if let Some(item) = items.get(i) {
                visit(item.span().start, item);
            }
        }
        (toml::de::DeValue::Array(items), None) if !rest.is_empty() => {
            for item in items.iter() {
                visit(item.span().start, item);
            }
        }
        // An old configuration's single `[battery]` table is the first of its kind.
        (_, None) | (toml::de::DeValue::Table(_), Some(0)) => visit(key.span().start, entry),
        (_, Some(_)) => {}
    }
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
        let text = "[[strategies]]\nname = \"a\"\n[[strategies]]\nname = \"b\"\nenv.hand.opening = 0.16\n[strategies.learner]\nrestarts = -1\n";
        assert_eq!(
            line_of_key(text, "strategies[1].env.hand.opening", ""),
            Some(5)
        );
        assert_eq!(
            line_of_key(text, "strategies[1].learner.restarts", ""),
            Some(7)
        );
        assert_eq!(line_of_key(text, "strategies[1]", ""), Some(3));
        assert_eq!(
            line_of_key(text, "strategies[0].env.hand.opening", ""),
            None
        );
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
