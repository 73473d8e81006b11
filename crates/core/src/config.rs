//! Configuration files: TOML parsed with serde (every struct `deny_unknown_fields`), `--set
//! a.b=value` overrides applied before the typed parse, and errors that name the file, the
//! line and the key with what would be accepted.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::de::DeserializeOwned;

#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("cannot read {}: {source}", path.display())]
    Read { path: PathBuf, source: std::io::Error },
    /// TOML syntax, a wrong type or an unknown key, with toml's own line/column report.
    #[error("{}: {message}", path.display())]
    Parse { path: PathBuf, message: String },
    #[error("{}: after --set {overrides}: {message}", path.display())]
    ParseOverridden { path: PathBuf, overrides: String, message: String },
    #[error("{what} after --set {overrides}: {message}")]
    Overridden { what: String, overrides: String, message: String },
    /// A value that parses but is not acceptable (a range, a missing file, a route).
    #[error("{}{}: {key}: {message}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
    Invalid { path: PathBuf, line: Option<usize>, key: String, message: String },
}

/// One `--set key.path=value` override. The value is read as a TOML value (`3`, `0.5`,
/// `true`, `[1, 2]`, `"text"`); anything that is not valid TOML is taken as a plain string.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    pub key: Vec<String>,
    pub value: toml::Value,
    text: String,
}

impl FromStr for Override {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let (key, value) = s.split_once('=').ok_or_else(|| {
            format!("{s:?} is not key=value (for example observation.vehicles=10)")
        })?;
        let key: Vec<String> = key.trim().split('.').map(|k| k.trim().to_owned()).collect();
        if key.iter().any(String::is_empty) {
            return Err(format!("{s:?}: the key must be dotted names such as traffic.density"));
        }
        let value = value.trim();
        let parsed = toml::from_str::<toml::Table>(&format!("v = {value}"))
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(value.to_owned()));
        Ok(Override { key, value: parsed, text: s.to_owned() })
    }
}

impl fmt::Display for Override {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

/// A parsed file: the typed value and its source text (kept to locate keys in errors).
pub struct Loaded<T> {
    pub value: T,
    pub path: PathBuf,
    pub source: String,
}

impl<T> Loaded<T> {
    /// An error about `key` (dotted), located at the key's line in the file when it is there.
    pub fn invalid(&self, key: &str, message: impl Into<String>) -> ConfigError {
        ConfigError::Invalid {
            path: self.path.clone(),
            line: line_of_key(&self.source, key),
            key: key.to_owned(),
            message: message.into(),
        }
    }
}

/// Reads `path` as TOML into `T`, applying `overrides` first.
pub fn load<T: DeserializeOwned>(
    path: &Path,
    overrides: &[Override],
) -> Result<Loaded<T>, ConfigError> {
    let source = std::fs::read_to_string(path)
        .map_err(|source| ConfigError::Read { path: path.to_owned(), source })?;
    // The file alone first, so that its own mistakes come with toml's line and column.
    let parsed: Result<T, _> = toml::from_str(&source);
    let value = match (parsed, overrides.is_empty()) {
        (Ok(value), true) => value,
        (Err(e), _) => {
            return Err(ConfigError::Parse { path: path.to_owned(), message: e.to_string() });
        }
        (Ok(_), false) => {
            let mut table: toml::Table = toml::from_str(&source).map_err(|e| {
                ConfigError::Parse { path: path.to_owned(), message: e.to_string() }
            })?;
            let listed = overrides.iter().map(Override::to_string).collect::<Vec<_>>().join(", ");
            for o in overrides {
                apply(&mut table, o).map_err(|message| ConfigError::ParseOverridden {
                    path: path.to_owned(),
                    overrides: o.to_string(),
                    message,
                })?;
            }
            T::deserialize(table).map_err(|e| ConfigError::ParseOverridden {
                path: path.to_owned(),
                overrides: listed,
                message: e.to_string().trim_end().to_owned(),
            })?
        }
    };
    Ok(Loaded { value, path: path.to_owned(), source })
}

/// Splits `--set` overrides into the agent's (keys under `agent.`, given without that
/// prefix) and the scenario's (all others).
pub fn split_agent(overrides: &[Override]) -> (Vec<Override>, Vec<Override>) {
    let (agent, scenario): (Vec<&Override>, Vec<&Override>) = overrides
        .iter()
        .partition(|o| o.key.first().is_some_and(|k| k == "agent") && o.key.len() > 1);
    let agent =
        agent.into_iter().map(|o| Override { key: o.key[1..].to_vec(), ..o.clone() }).collect();
    (agent, scenario.into_iter().cloned().collect())
}

/// `value` (called `what` in errors) with `overrides` applied, keys relative to it; keys it
/// does not have are refused as its type refuses them.
pub fn with_overrides<T: serde::Serialize + DeserializeOwned>(
    value: &T,
    overrides: &[Override],
    what: &str,
) -> Result<T, ConfigError> {
    let failed = |o: String, message: String| ConfigError::Overridden {
        what: what.to_owned(),
        overrides: o,
        message,
    };
    let mut table =
        toml::Table::try_from(value).map_err(|e| failed(String::new(), e.to_string()))?;
    for o in overrides {
        apply(&mut table, o).map_err(|message| failed(o.to_string(), message))?;
    }
    let listed = overrides.iter().map(Override::to_string).collect::<Vec<_>>().join(", ");
    T::deserialize(table).map_err(|e| failed(listed, e.to_string().trim_end().to_owned()))
}

fn apply(table: &mut toml::Table, o: &Override) -> Result<(), String> {
    let (last, parents) = o.key.split_last().expect("an override key has at least one part");
    let mut here = table;
    for (i, part) in parents.iter().enumerate() {
        let entry =
            here.entry(part.clone()).or_insert_with(|| toml::Value::Table(Default::default()));
        here = entry.as_table_mut().ok_or_else(|| {
            format!(
                "{} is a value, not a table, so it has no key {:?}",
                o.key[..=i].join("."),
                o.key[i + 1]
            )
        })?;
    }
    here.insert(last.clone(), o.value.clone());
    Ok(())
}

/// The 1-based line of a dotted key (`table.key`) in a TOML text written in the usual
/// `[table]` / `key = value` style; `None` when the key is not written in the file.
pub fn line_of_key(source: &str, dotted: &str) -> Option<usize> {
    let (table, key) = dotted.rsplit_once('.').unwrap_or(("", dotted));
    let mut current = String::new();
    for (n, line) in source.lines().enumerate() {
        let line = line.trim();
        if let Some(header) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            current = header.trim().trim_matches(|c| c == '[' || c == ']').to_owned();
        } else if current == table
            && let Some((k, _)) = line.split_once('=')
            && k.trim() == key
        {
            return Some(n + 1);
        }
    }
    // A table that is wholly wrong (e.g. a missing file named in it) is reported at its header.
    source.lines().position(|l| l.trim() == format!("[{dotted}]")).map(|n| n + 1)
}
