//! Table II from measurements.

use serde_json::{Map, Value};

use crate::runner::RunOutput;
use crate::scenario::ScenarioFile;

/// The table-ii rows and derived properties.
pub fn table(_s: &ScenarioFile, _runs: &[RunOutput]) -> Map<String, Value> {
    Map::new()
}
