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

mod error;
pub mod schema;
mod validate;

pub use error::ScenarioError;
pub use schema::ScenarioFile;
pub use validate::{MAX_DURATION_S, MAX_RECORDED_ROWS, VARIANTS};

use std::path::Path;

impl ScenarioFile {
    /// Parses and validates a scenario from TOML `text`; `source_name` names it in errors.
    ///
    /// # Errors
    /// [`ScenarioError::Syntax`] or [`ScenarioError::Invalid`].
    ///
    /// An overlay (`base = ...`) cannot be read from a string, since its base is a path
    /// relative to the overlay's file: use [`ScenarioFile::load`].
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<Self, ScenarioError> {
        let table = parse_table(text, source_name)?;
        if table.contains_key(BASE) {
            return Err(ScenarioError::Invalid {
                source_name: source_name.to_owned(),
                field: BASE.into(),
                message: "makes this file an overlay, which must be loaded from a file (its \
                          base is found relative to it)"
                    .into(),
            });
        }
        let file: ScenarioFile = toml::from_str(text).map_err(|e| syntax(&e, text, source_name))?;
        checked(file, source_name)
    }

    /// Reads, parses and validates the scenario file at `path`.
    ///
    /// # Errors
    /// [`ScenarioError::Io`], then as [`ScenarioFile::from_toml_str`].
    /// An overlay is merged into its base first (see the module docs).
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let name = path.display().to_string();
        let (table, base) = load_merged(path, 0)?;
        match base {
            None => {
                let text = read(path)?;
                Self::from_toml_str(&text, &name)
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

/// The top-level key that makes a file an overlay.
const BASE: &str = "base";
/// How many overlays may stack (a cycle of bases ends here too).
const MAX_OVERLAY_DEPTH: usize = 8;

fn read(path: &Path) -> Result<String, ScenarioError> {
    std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })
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

fn checked(file: ScenarioFile, source_name: &str) -> Result<ScenarioFile, ScenarioError> {
    validate::scenario(&file).map_err(|(field, message)| ScenarioError::Invalid {
        source_name: source_name.to_owned(),
        field,
        message,
    })?;
    Ok(file)
}

/// The file at `path` as a TOML table with its chain of bases merged in, and the name of its
/// direct base (`None` when it is not an overlay).
fn load_merged(path: &Path, depth: usize) -> Result<(toml::Table, Option<String>), ScenarioError> {
    let name = path.display().to_string();
    let text = read(path)?;
    let mut table = parse_table(&text, &name)?;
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
    let (mut merged, _) = load_merged(&base_path, depth + 1)?;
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
