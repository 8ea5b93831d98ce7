//! `phorce list`: the paper scenarios that `phorce reproduce` knows.

use super::{CliError, scenarios};
use crate::scenario::ScenarioFile;

/// Prints each embedded scenario's name and the first sentence of its description.
///
/// # Errors
/// [`CliError::Failed`] if an embedded scenario is invalid (a build defect).
pub fn run() -> Result<(), CliError> {
    for (name, text) in scenarios::PAPER {
        let s =
            ScenarioFile::from_toml_str(text, name).map_err(|e| CliError::Failed(e.to_string()))?;
        let first = s.description.split(". ").next().unwrap_or("");
        println!("{name:<14} {:>6.1} s  {first}", s.duration());
    }
    Ok(())
}
