//! `timeseries.csv`: one row per recording instant, every signal (see
//! [`crate::runner::record::COLUMNS`] for the columns and units).

use std::path::Path;

use crate::runner::record::{COLUMNS, Recording};

/// Writes `rec` to `path`.
///
/// # Errors
/// The I/O or CSV error, as text naming the file.
pub fn write(path: &Path, rec: &Recording) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("cannot write {}: {e}", path.display());
    let mut w = csv::Writer::from_path(path).map_err(|e| err(&e))?;
    w.write_record(COLUMNS).map_err(|e| err(&e))?;
    let mut fields: Vec<String> = Vec::with_capacity(COLUMNS.len());
    for row in rec.rows() {
        fields.clear();
        fields.extend(row.iter().map(|v| format!("{v:.9e}")));
        w.write_record(&fields).map_err(|e| err(&e))?;
    }
    w.flush().map_err(|e| err(&e))
}
