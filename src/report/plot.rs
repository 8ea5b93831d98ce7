//! Plots (PNG and SVG).

use std::path::Path;

use crate::runner::RunOutput;
use crate::scenario::ScenarioFile;

/// The plots of one run.
///
/// # Errors
/// A message naming the file.
pub fn write_run(_dir: &Path, _r: &RunOutput, _s: &ScenarioFile) -> Result<(), String> {
    Ok(())
}

/// The comparison plots of a matrix scenario.
///
/// # Errors
/// A message naming the file.
pub fn write_matrix(_dir: &Path, _s: &ScenarioFile, _runs: &[RunOutput]) -> Result<(), String> {
    Ok(())
}
