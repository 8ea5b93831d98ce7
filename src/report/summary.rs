//! `summary.json` of a run and of a reproduction, and what every JSON output records of
//! where it came from.
//!
//! # Key convention (every JSON file phorce writes)
//! Keys are lower-case `snake_case`; a number with a unit ends in the unit's symbol in lower
//! case after an underscore: `_s`, `_m`, `_n` (newton), `_j` (joule), `_w` (watt), `_hz`,
//! `_m_s` (m/s), `_per_s` (1/s). The same quantity has the same key and the same shape in a
//! run's `summary.json`, a scenario's `scenario.json`, `out/summary.json`, `audit.json` and
//! the demo's `summary.json`. Every file carries [`PROVENANCE_KEYS`].

use std::path::Path;

use serde::Serialize;
use serde_json::{Map, Value, json};

use crate::cli::load::Loaded;

/// The keys of [`provenance`]: which phorce, which commit, which command line.
pub const PROVENANCE_KEYS: [&str; 3] = ["phorce_version", "git_commit", "command_line"];

/// The commit phorce was built from, when the build knew it (`git rev-parse HEAD` at build
/// time, or the `PHORCE_GIT_COMMIT` environment variable of the build); no git is needed at
/// run time.
pub fn git_commit() -> Option<&'static str> {
    option_env!("PHORCE_GIT_COMMIT").filter(|c| !c.is_empty())
}

/// `phorce_version`, `git_commit` (null when unknown) and `command_line` (the arguments of
/// this process, the program's name first).
pub fn provenance() -> Map<String, Value> {
    let mut m = Map::new();
    m.insert("phorce_version".into(), json!(env!("CARGO_PKG_VERSION")));
    m.insert("git_commit".into(), json!(git_commit()));
    m.insert(
        "command_line".into(),
        json!(std::env::args().collect::<Vec<_>>()),
    );
    m
}

/// [`provenance`] and the scenario's: `scenario_source` (a path or `builtin:NAME`),
/// `scenario_hash` (FNV-1a 64 of the effective scenario, see `phorce::cli::load::scenario_hash`) and `overrides` (the `--set`
/// arguments, as given).
pub fn scenario_provenance(l: &Loaded) -> Map<String, Value> {
    let mut m = provenance();
    m.insert("scenario_source".into(), json!(l.source));
    m.insert("scenario_hash".into(), json!(l.hash()));
    m.insert("overrides".into(), json!(l.overrides));
    m
}

/// `value` (an object) with the keys of `extra` first; a value that is not an object is
/// returned as `{"value": value}` after them.
pub fn with_keys(extra: &Map<String, Value>, value: Value) -> Value {
    let mut m = extra.clone();
    match value {
        Value::Object(o) => m.extend(o),
        other => {
            m.insert("value".into(), other);
        }
    }
    Value::Object(m)
}

/// Writes `value` as pretty JSON to `path`.
///
/// # Errors
/// A message naming the file.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), String> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| format!("cannot serialise {}: {e}", path.display()))?;
    std::fs::write(path, text + "\n").map_err(|e| format!("cannot write {}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn provenance_names_the_version_and_the_command_line() {
        let p = provenance();
        for k in PROVENANCE_KEYS {
            assert!(p.contains_key(k), "{k}");
        }
        assert_eq!(p["phorce_version"], json!(env!("CARGO_PKG_VERSION")));
        assert!(p["command_line"].as_array().is_some_and(|a| !a.is_empty()));
    }

    #[test]
    fn extra_keys_come_first_and_the_value_keeps_its_own() {
        let mut extra = Map::new();
        extra.insert("a".into(), json!(1));
        let v = with_keys(&extra, json!({"b": 2}));
        assert_eq!(v, json!({"a": 1, "b": 2}));
        assert_eq!(with_keys(&extra, json!(3)), json!({"a": 1, "value": 3}));
    }
}
