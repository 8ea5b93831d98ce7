//! Scenario files: TOML descriptions of a run (robot, model kind, gains, tank, environment,
//! sensor, phases, rates), parsed with serde and validated with field paths.
//!
//! # Errors
//! A TOML syntax or schema error reports the file, line and column
//! ([`ScenarioError::Syntax`]); a semantic error names the field
//! (`tank.lower_limit must be > 0 (got 0)`, [`ScenarioError::Invalid`]).
//!
//! # Overlays
//! A file whose top level has `base = "other.toml"` is an overlay: the base (a path relative
//! to the overlay, itself possibly an overlay) is read, the overlay's tables are merged into
//! it key by key (a table merges recursively, unless it names another `kind` than the
//! base's: a different kind of thing replaces the base's table whole; any other value,
//! arrays such as `[[phases]]` included, replaces the base's), and the result is validated
//! as one scenario. The fault
//! suite in `scenarios/faults/` is written this way: each file names the fault and the keys
//! it changes, nothing else.
//!
//! # Settings from the command line
//! [`Set`] is one `--set section.key=value` of the command line: applied after the overlays,
//! onto the merged document, before the schema and the semantic checks, so that a value set
//! this way is refused exactly as the same value written in the file would be (an unknown key
//! is refused, a wrong type is refused, a value out of range names its field).
//!
//! # Limits
//! A scenario file larger than [`MAX_FILE_BYTES`] is refused before it is read, and a file
//! that is not UTF-8 text is refused with the offset of its first invalid byte.

mod error;
pub mod robot;
pub mod schema;
mod set;
mod validate;

pub use error::ScenarioError;
pub use schema::ScenarioFile;
pub use set::{Set, describe as set_description};
pub use validate::{
    MAX_DURATION_S, MAX_PHYSICS_STEPS_PER_RUN, MAX_RECORDED_ROWS, MAX_SUBSTEPS_PER_PERIOD,
    VARIANTS, compact,
};

use std::io::Read as _;
use std::path::Path;

/// The largest scenario file read \[bytes\] (1 MiB; the paper's scenarios are 2-6 KiB).
pub const MAX_FILE_BYTES: u64 = 1 << 20;

impl ScenarioFile {
    /// Parses and validates a scenario from TOML `text`; `source_name` names it in errors.
    ///
    /// # Errors
    /// [`ScenarioError::Syntax`] or [`ScenarioError::Invalid`].
    ///
    /// An overlay (`base = ...`) cannot be read from a string, since its base is a path
    /// relative to the overlay's file: use [`ScenarioFile::load`].
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<Self, ScenarioError> {
        Self::from_toml_str_with(text, source_name, &[])
    }

    /// As [`ScenarioFile::from_toml_str`], with the command line's `--set` values applied
    /// (see the module docs).
    ///
    /// # Errors
    /// As [`ScenarioFile::from_toml_str`], and [`ScenarioError::Set`] for a setting that
    /// does not fit the schema.
    pub fn from_toml_str_with(
        text: &str,
        source_name: &str,
        sets: &[Set],
    ) -> Result<Self, ScenarioError> {
        let mut table = parse_table(text, source_name)?;
        if table.contains_key(BASE) {
            return Err(ScenarioError::Invalid {
                source_name: source_name.to_owned(),
                field: BASE.into(),
                message: "makes this file an overlay, which must be loaded from a file (its \
                          base is found relative to it)"
                    .into(),
            });
        }
        if sets.is_empty() {
            let file: ScenarioFile =
                toml::from_str(text).map_err(|e| syntax(&e, text, source_name))?;
            return checked(file, source_name);
        }
        set::apply(&mut table, sets, source_name)?;
        from_set_table(table, source_name, sets)
    }

    /// Reads, parses and validates the scenario file at `path`.
    ///
    /// # Errors
    /// [`ScenarioError::Io`], then as [`ScenarioFile::from_toml_str`].
    /// An overlay is merged into its base first (see the module docs).
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        Self::load_with(path, &[])
    }

    /// As [`ScenarioFile::load`], with the command line's `--set` values applied onto the
    /// merged document (see the module docs).
    ///
    /// # Errors
    /// As [`ScenarioFile::load`], and [`ScenarioError::Set`].
    pub fn load_with(path: &Path, sets: &[Set]) -> Result<Self, ScenarioError> {
        let name = path.display().to_string();
        let (mut table, base) = load_merged(path, 0)?;
        if !sets.is_empty() {
            set::apply(&mut table, sets, &name)?;
            return from_set_table(table, &name, sets);
        }
        match base {
            None => {
                let text = read(path)?;
                let mut file: ScenarioFile =
                    toml::from_str(&text).map_err(|e| syntax(&e, &text, &name))?;
                robot::rebase_spec(&mut file.robot, path.parent().unwrap_or(Path::new("")));
                checked(file, &name)
            }
            Some(base) => {
                let file: ScenarioFile =
                    toml::Value::Table(table)
                        .try_into()
                        .map_err(|e: toml::de::Error| ScenarioError::Overlay {
                            source_name: name.clone(),
                            base,
                            message: e.message().trim().to_owned(),
                        })?;
                checked(file, &name)
            }
        }
    }

    /// The total duration of the phase schedule \[s\].
    pub fn duration(&self) -> f64 {
        self.phases.iter().map(|p| p.duration).sum()
    }
}

/// The TOML document `text` with `sets` applied (not yet checked against the schema): what a
/// sweep reads to find the faults of a run's scenario before loading it.
///
/// # Errors
/// As [`ScenarioFile::from_toml_str_with`] for the syntax and the settings.
pub(crate) fn settings_applied(text: &str, sets: &[Set]) -> Result<toml::Table, ScenarioError> {
    let mut table = parse_table(text, "<settings>")?;
    set::apply(&mut table, sets, "<settings>")?;
    Ok(table)
}

/// The top-level key that makes a file an overlay.
const BASE: &str = "base";
/// How many overlays may stack (a cycle of bases ends here too).
const MAX_OVERLAY_DEPTH: usize = 8;

/// The document after `--set`, deserialised and checked; errors name the settings.
fn from_set_table(
    table: toml::Table,
    source_name: &str,
    sets: &[Set],
) -> Result<ScenarioFile, ScenarioError> {
    let shown = set::describe(source_name, sets);
    let file: ScenarioFile =
        toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| ScenarioError::Set {
                source_name: shown.clone(),
                message: e.message().trim().to_owned(),
            })?;
    checked(file, &shown)
}

fn read(path: &Path) -> Result<String, ScenarioError> {
    read_text(path, MAX_FILE_BYTES).map_err(|message| ScenarioError::Io {
        path: path.display().to_string(),
        message,
    })
}

/// Reads the text file at `path`, refusing one larger than `limit` bytes before reading it
/// (by its size on disk, and by reading at most `limit + 1` bytes, for a device or a pipe
/// whose size is unknown) and one that is not UTF-8.
///
/// # Errors
/// The reason, without the path (the caller names the file).
pub fn read_text(path: &Path, limit: u64) -> Result<String, String> {
    let too_large = |n: &str| {
        format!(
            "{n} is larger than the limit of {limit} bytes ({}): is this the file you meant?",
            human_bytes(limit)
        )
    };
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let meta = file.metadata().map_err(|e| e.to_string())?;
    if meta.is_dir() {
        return Err("is a directory, not a file".into());
    }
    if meta.len() > limit {
        return Err(too_large(&format!(
            "the file's {} bytes ({})",
            meta.len(),
            human_bytes(meta.len())
        )));
    }
    let mut bytes = Vec::new();
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| e.to_string())?;
    if bytes.len() as u64 > limit {
        return Err(too_large("the input"));
    }
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        format!(
            "is not UTF-8 text (invalid byte 0x{:02x} at offset {at})",
            e.as_bytes()[at]
        )
    })
}

/// `1048576` as `1.0 MiB`.
fn human_bytes(n: u64) -> String {
    const UNITS: [&str; 4] = ["B", "KiB", "MiB", "GiB"];
    let mut v = n as f64;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    if u == 0 {
        format!("{n} B")
    } else {
        format!("{v:.1} {}", UNITS[u])
    }
}

fn syntax(e: &toml::de::Error, text: &str, source_name: &str) -> ScenarioError {
    let (line, column) = e
        .span()
        .map_or((1, 1), |s| error::line_column(text, s.start));
    ScenarioError::Syntax {
        source_name: source_name.to_owned(),
        line,
        column,
        message: e.message().trim().to_owned(),
    }
}

fn parse_table(text: &str, source_name: &str) -> Result<toml::Table, ScenarioError> {
    text.parse::<toml::Table>()
        .map_err(|e| syntax(&e, text, source_name))
}

fn checked(mut file: ScenarioFile, source_name: &str) -> Result<ScenarioFile, ScenarioError> {
    let invalid = |(field, message)| ScenarioError::Invalid {
        source_name: source_name.to_owned(),
        field,
        message,
    };
    validate::scenario(&file).map_err(invalid)?;
    // The robot's files are read and checked here, once (see `robot`).
    file.robot.resolved = Some(std::sync::Arc::new(
        robot::resolve(&file.robot).map_err(invalid)?,
    ));
    Ok(file)
}

/// The file at `path` as a TOML table with its chain of bases merged in, and the name of its
/// direct base (`None` when it is not an overlay).
fn load_merged(path: &Path, depth: usize) -> Result<(toml::Table, Option<String>), ScenarioError> {
    let name = path.display().to_string();
    let text = read(path)?;
    let mut table = parse_table(&text, &name)?;
    // The robot's files are named relative to the file that names them.
    robot::rebase_table(&mut table, path.parent().unwrap_or(Path::new("")));
    let Some(base) = table.remove(BASE) else {
        return Ok((table, None));
    };
    let Some(base) = base.as_str().map(str::to_owned) else {
        return Err(ScenarioError::Invalid {
            source_name: name,
            field: BASE.into(),
            message: format!("must be a string, the path of the base scenario (got {base})"),
        });
    };
    let base_path = path.parent().unwrap_or(Path::new(".")).join(&base);
    if depth >= MAX_OVERLAY_DEPTH {
        return Err(ScenarioError::Overlay {
            source_name: name,
            base,
            message: format!(
                "more than {MAX_OVERLAY_DEPTH} overlays deep (is there a cycle of bases?)"
            ),
        });
    }
    let (mut merged, _) = load_merged(&base_path, depth + 1).map_err(|e| match e {
        // A base that cannot be read is named with the overlay that asked for it.
        ScenarioError::Io { path, message } => ScenarioError::Overlay {
            source_name: name.clone(),
            base: path,
            message: format!("cannot read the base: {message}"),
        },
        other => other,
    })?;
    merge(&mut merged, table);
    Ok((merged, Some(base_path.display().to_string())))
}

/// Merges `over` into `base`: tables recursively (unless `kind` differs), any other value
/// replaces.
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o))
                if o.get("kind").is_none_or(|k| b.get("kind") == Some(k)) =>
            {
                merge(b, o);
            }
            (_, v) => {
                base.insert(key, v);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(dir: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("phorce-overlay-{dir}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn an_overlay_merges_tables_and_replaces_values() {
        let d = tmp("merge");
        let base = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper-sim-a.toml"),
        )
        .unwrap();
        std::fs::write(d.join("base.toml"), base).unwrap();
        std::fs::write(
            d.join("over.toml"),
            "base = \"base.toml\"\nname = \"over\"\n[environment]\nstiffness = 1e5\n",
        )
        .unwrap();
        let s = ScenarioFile::load(&d.join("over.toml")).unwrap();
        assert_eq!(s.name, "over");
        assert_eq!(s.environment.stiffness, 1e5);
        // The rest of [environment] comes from the base.
        assert_eq!(s.environment.kind, "wall");
        assert_eq!(s.environment.height, 0.65);
        // Another kind replaces the table whole.
        std::fs::write(
            d.join("free.toml"),
            "base = \"base.toml\"\n[environment]\nkind = \"free\"\n",
        )
        .unwrap();
        let s = ScenarioFile::load(&d.join("free.toml")).unwrap();
        assert_eq!(s.environment.kind, "free");
        assert_eq!(s.environment.stiffness, 0.0);
    }

    #[test]
    fn overlay_errors_name_the_field_or_the_chain() {
        let d = tmp("errors");
        std::fs::write(d.join("a.toml"), "base = \"b.toml\"\n").unwrap();
        std::fs::write(d.join("b.toml"), "base = \"a.toml\"\n").unwrap();
        let e = ScenarioFile::load(&d.join("a.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("overlays deep"), "{e}");
        std::fs::write(d.join("c.toml"), "base = 3\n").unwrap();
        let e = ScenarioFile::load(&d.join("c.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("base must be a string"), "{e}");
        std::fs::write(d.join("e.toml"), "base = \"missing.toml\"\n").unwrap();
        let e = ScenarioFile::load(&d.join("e.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("cannot read") && e.contains("missing.toml"),
            "{e}"
        );
        let e = ScenarioFile::from_toml_str("base = \"x.toml\"\n", "<string>")
            .unwrap_err()
            .to_string();
        assert!(e.contains("base makes this file an overlay"), "{e}");
    }
}
