//! `timeseries.csv`: one row per recording instant, every signal, under a header of column
//! names with units (see [`crate::runner::record::Layout`] for the columns); the phase
//! column holds the phase's name.

use std::path::Path;

use crate::runner::record::Recording;

/// Writes `rec` to `path`.
///
/// # Errors
/// The I/O or CSV error, as text naming the file.
pub fn write(path: &Path, rec: &Recording) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("cannot write {}: {e}", path.display());
    let mut w = csv::Writer::from_path(path).map_err(|e| err(&e))?;
    let layout = rec.layout();
    w.write_record(layout.names()).map_err(|e| err(&e))?;
    let mut fields: Vec<String> = Vec::with_capacity(layout.len());
    for row in rec.rows() {
        fields.clear();
        fields.extend(row.iter().enumerate().map(|(i, v)| {
            if i == layout.phase {
                rec.phase_names()
                    .get(*v as usize)
                    .cloned()
                    .unwrap_or_else(|| format!("{v}"))
            } else {
                format!("{v:.9e}")
            }
        }));
        w.write_record(&fields).map_err(|e| err(&e))?;
    }
    w.flush().map_err(|e| err(&e))
}
