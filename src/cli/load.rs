//! Finding and loading a scenario by file or name, with the command line's `--set` values
//! (shared by `run`, `reproduce` and `audit`), and what the outputs record of it.

use std::path::{Path, PathBuf};

use super::{CliError, scenarios};
use crate::scenario::{ScenarioFile, Set};

/// A scenario as loaded: the file, where it came from and what the command line changed.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The validated scenario.
    pub file: ScenarioFile,
    /// Where it came from: a path, or `builtin:NAME` for an embedded one.
    pub source: String,
    /// How messages name it: the path, or `NAME.toml (built-in)`; with the `--set`s.
    pub shown: String,
    /// The `--set` arguments applied, as given.
    pub overrides: Vec<String>,
}

impl Loaded {
    /// The effective scenario's hash (see [`scenario_hash`]).
    pub fn hash(&self) -> String {
        scenario_hash(&self.file)
    }
}

/// Where the command line's `what` (`FILE`, `NAME`) is found.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// A scenario file.
    File(PathBuf),
    /// An embedded scenario (`phorce list`).
    Builtin(&'static str, &'static str),
}

/// Resolves `what`: an existing file; else an embedded scenario's name (`paper-sim-a`); else
/// `scenarios/NAME.toml` under the working directory (`faults/sensor-dropout-nan`).
///
/// # Errors
/// [`CliError::BadInput`] naming what was tried and the known names.
pub fn resolve(what: &str) -> Result<Source, CliError> {
    let path = Path::new(what);
    // Anything there but a directory is read as a file (a device or a pipe too: the reader
    // stops at the size limit).
    if path.exists() && !path.is_dir() {
        return Ok(Source::File(path.to_owned()));
    }
    if let Some((name, text)) = scenarios::PAPER
        .iter()
        .chain(scenarios::EXTRA)
        .find(|(n, _)| *n == what)
    {
        return Ok(Source::Builtin(name, text));
    }
    let local = Path::new("scenarios").join(format!("{}.toml", what.trim_end_matches(".toml")));
    if local.is_file() {
        return Ok(Source::File(local));
    }
    let names: Vec<&str> = scenarios::PAPER
        .iter()
        .chain(scenarios::EXTRA)
        .map(|(n, _)| *n)
        .collect();
    let why = if path.is_dir() {
        format!("`{what}` is a directory, not a scenario file")
    } else {
        format!(
            "`{what}` is neither a scenario file, nor a built-in scenario, nor {}",
            local.display()
        )
    };
    Err(CliError::BadInput(format!(
        "{why} (`phorce list` describes the built-in ones; known: {})",
        names.join(", ")
    )))
}

/// Parses the `--set` arguments.
///
/// # Errors
/// [`CliError::BadInput`] for the first malformed one.
pub fn sets(args: &[String]) -> Result<Vec<Set>, CliError> {
    args.iter()
        .map(|a| Set::parse(a).map_err(|e| CliError::BadInput(e.to_string())))
        .collect()
}

/// Loads `what` (see [`resolve`]) with the `--set` arguments `set` applied.
///
/// # Errors
/// [`CliError::BadInput`] for a name that resolves to nothing, a malformed `--set`, or a
/// scenario that does not load or validate; [`CliError::Internal`] for an embedded scenario
/// that does not load without settings (a build defect).
pub fn scenario(what: &str, set: &[String]) -> Result<Loaded, CliError> {
    let parsed = sets(set)?;
    let bad = |e: crate::scenario::ScenarioError| CliError::BadInput(e.to_string());
    let (file, source, shown) = match resolve(what)? {
        Source::File(p) => (
            ScenarioFile::load_with(&p, &parsed).map_err(bad)?,
            p.display().to_string(),
            p.display().to_string(),
        ),
        Source::Builtin(name, text) => {
            let shown = format!("{name}.toml (built-in)");
            let file = ScenarioFile::from_toml_str_with(text, &shown, &parsed).map_err(|e| {
                if parsed.is_empty() {
                    CliError::Internal(e.to_string())
                } else {
                    bad(e)
                }
            })?;
            (file, format!("builtin:{name}"), shown)
        }
    };
    let shown = if set.is_empty() {
        shown
    } else {
        crate::scenario::set_description(&shown, &parsed)
    };
    Ok(Loaded {
        file,
        source,
        shown,
        overrides: set.to_vec(),
    })
}

/// The hash of a scenario as it runs (after overlays and `--set`): `fnv1a64:` and the 64-bit
/// FNV-1a hash (Fowler, Noll & Vo; offset basis 0xcbf29ce484222325, prime 0x100000001b3) of
/// its compact JSON serialisation in schema order, as 16 hex digits, with the robot's files
/// (`robot.urdf`, `robot.armature.file`, `robot.flexible.file`) named by the hash of their
/// contents (`file_id`) rather than by their paths. Two runs with the same hash ran the
/// same scenario, whatever file, overlay or setting produced it, and from whatever checkout
/// or directory.
pub fn scenario_hash(s: &ScenarioFile) -> String {
    let mut c = s.clone();
    let id = |p: &mut String| *p = file_id(p).unwrap_or_else(|| p.clone());
    c.robot.urdf.as_mut().map(id);
    if let Some(f) = c.robot.armature.as_mut().and_then(|a| a.file.as_mut()) {
        id(f);
    }
    if let Some(f) = c.robot.flexible.as_mut().and_then(|a| a.file.as_mut()) {
        id(f);
    }
    let text = serde_json::to_string(&c).unwrap_or_default();
    format!("fnv1a64:{:016x}", fnv1a64(text.as_bytes()))
}

/// `fnv1a64:` and the FNV-1a hash of the bytes of the file at `path` (`None` when it cannot
/// be read): what a hash keeps of a file a scenario names, so that moving a checkout leaves
/// the hash alone.
pub(crate) fn file_id(path: &str) -> Option<String> {
    std::fs::read(path)
        .ok()
        .map(|b| format!("fnv1a64:{:016x}", fnv1a64(&b)))
}

/// `text` with every quoted absolute path of a readable file in it (between `"` or `\"`, as
/// JSON writes a string and a string inside a string) replaced by its [`file_id`].
pub(crate) fn files_by_content(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for (i, part) in text.split('"').enumerate() {
        if i > 0 {
            out.push('"');
        }
        // A segment before an escaped quote ends with its backslash.
        let (path, escape) = part.strip_suffix('\\').map_or((part, ""), |p| (p, "\\"));
        match Some(path)
            .filter(|p| std::path::Path::new(p).is_absolute())
            .and_then(file_id)
        {
            Some(id) => {
                out.push_str(&id);
                out.push_str(escape);
            }
            None => out.push_str(part),
        }
    }
    out
}

/// 64-bit FNV-1a of `bytes`.
pub(crate) fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a64_matches_the_published_test_vectors() {
        // From the FNV reference test suite (Fowler, Noll & Vo, `test_fnv.c`).
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn names_resolve_to_builtins_and_unknown_names_list_them() {
        assert!(matches!(
            resolve("paper-sim-a"),
            Ok(Source::Builtin("paper-sim-a", _))
        ));
        let e = resolve("paper-sim-z").unwrap_err().to_string();
        assert!(
            e.contains("paper-sim-z") && e.contains("paper-sim-a, "),
            "{e}"
        );
    }

    #[test]
    fn a_set_changes_the_hash_and_is_recorded() {
        let a = scenario("paper-sim-a", &[]).unwrap();
        let b = scenario("paper-sim-a", &["tank.upper_limit=25.0".into()]).unwrap();
        assert_eq!(b.file.tank.upper_limit, 25.0);
        assert_ne!(a.hash(), b.hash());
        assert_eq!(b.overrides, ["tank.upper_limit=25.0"]);
        assert_eq!(a.source, "builtin:paper-sim-a");
    }

    #[test]
    fn a_set_is_validated_like_the_file() {
        let e = scenario("paper-sim-a", &["tank.lower_limit=-1".into()])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("with --set tank.lower_limit=-1")
                && e.contains("tank.lower_limit must be > 0"),
            "{e}"
        );
        let e = scenario("paper-sim-a", &["tank.lower_limt=1".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field `lower_limt`"), "{e}");
    }
}
