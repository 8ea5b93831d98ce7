//! `summary.json` of a run and of a reproduction.

use std::path::Path;

use serde::Serialize;

/// Writes `value` as pretty JSON to `path`.
///
/// # Errors
/// A message naming the file.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), String> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| format!("cannot serialise {}: {e}", path.display()))?;
    std::fs::write(path, text + "\n").map_err(|e| format!("cannot write {}: {e}", path.display()))
}
