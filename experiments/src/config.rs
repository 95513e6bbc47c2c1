//! Loading TOML configurations: unknown keys and bad values are refused with file, line and key.

use anyhow::{Result, anyhow};
use serde::de::DeserializeOwned;
use std::path::Path;

/// Reads and parses the TOML file at `path` into `T` (whose serde attributes should include
/// `deny_unknown_fields`), with errors of the form `FILE:LINE:COL: message`.
pub fn load_toml<T: DeserializeOwned>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| anyhow!("{}: cannot read: {e}", path.display()))?;
    parse_toml(&text, &path.display().to_string())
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
    fn wrong_type_is_named_with_its_line() {
        let err = parse_toml::<Demo>("\ntrials = \"many\"\n", "y.toml").unwrap_err();
        assert!(err.to_string().starts_with("y.toml:2:"), "{err}");
    }
}
