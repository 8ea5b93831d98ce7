//! Scenario files: TOML descriptions of a run (robot, model kind, gains, tank, environment,
//! sensor, phases, rates), parsed with serde and validated with field paths.
//!
//! # Errors
//! A TOML syntax or schema error reports the file, line and column
//! ([`ScenarioError::Syntax`]); a semantic error names the field
//! (`tank.lower_limit must be > 0 (got 0)`, [`ScenarioError::Invalid`]).

mod error;
pub mod schema;
mod validate;

pub use error::ScenarioError;
pub use schema::ScenarioFile;
pub use validate::VARIANTS;

use std::path::Path;

impl ScenarioFile {
    /// Parses and validates a scenario from TOML `text`; `source_name` names it in errors.
    ///
    /// # Errors
    /// [`ScenarioError::Syntax`] or [`ScenarioError::Invalid`].
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<Self, ScenarioError> {
        let file: ScenarioFile = toml::from_str(text).map_err(|e| {
            let (line, column) = e
                .span()
                .map_or((1, 1), |s| error::line_column(text, s.start));
            ScenarioError::Syntax {
                source_name: source_name.to_owned(),
                line,
                column,
                message: e.message().trim().to_owned(),
            }
        })?;
        validate::scenario(&file).map_err(|(field, message)| ScenarioError::Invalid {
            source_name: source_name.to_owned(),
            field,
            message,
        })?;
        Ok(file)
    }

    /// Reads, parses and validates the scenario file at `path`.
    ///
    /// # Errors
    /// [`ScenarioError::Io`], then as [`ScenarioFile::from_toml_str`].
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// The total duration of the phase schedule [s].
    pub fn duration(&self) -> f64 {
        self.phases.iter().map(|p| p.duration).sum()
    }
}
