//! Outputs of a run: the CSV time series, the plots (PNG and SVG), the summary JSON, written
//! into a staging directory that replaces the final one only when everything is written, so
//! that a failed run never leaves partial output that looks complete.

pub mod csv;
pub mod plot;
pub mod scenario;
pub mod summary;
pub mod table_ii;

use std::path::{Path, PathBuf};

/// A staging directory `<parent>/.<name>.partial` that becomes `<parent>/<name>` on
/// [`Staging::commit`].
#[derive(Debug)]
pub struct Staging {
    tmp: PathBuf,
    dest: PathBuf,
}

impl Staging {
    /// Creates the staging directory for `<out>/<name>` (removing a stale one).
    ///
    /// # Errors
    /// A message naming the directory that could not be created.
    pub fn new(out: &Path, name: &str) -> Result<Self, String> {
        let dest = out.join(name);
        let tmp = out.join(format!(".{name}.partial"));
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp)
                .map_err(|e| format!("cannot remove {}: {e}", tmp.display()))?;
        }
        std::fs::create_dir_all(&tmp)
            .map_err(|e| format!("cannot create {}: {e}", tmp.display()))?;
        Ok(Self { tmp, dest })
    }

    /// The directory to write into.
    pub fn dir(&self) -> &Path {
        &self.tmp
    }

    /// Replaces `<out>/<name>` by the staged directory.
    ///
    /// # Errors
    /// A message naming the directory.
    pub fn commit(self) -> Result<PathBuf, String> {
        if self.dest.exists() {
            std::fs::remove_dir_all(&self.dest)
                .map_err(|e| format!("cannot replace {}: {e}", self.dest.display()))?;
        }
        std::fs::rename(&self.tmp, &self.dest)
            .map_err(|e| format!("cannot move {} into place: {e}", self.dest.display()))?;
        Ok(self.dest)
    }
}

/// Checks that `out` is (or can be made) a writable directory.
///
/// # Errors
/// `cannot create DIR: reason` or `cannot write into DIR: reason`.
pub fn ensure_writable(out: &Path) -> Result<(), String> {
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let probe = out.join(".phorce-write-probe");
    std::fs::write(&probe, b"").map_err(|e| format!("cannot write into {}: {e}", out.display()))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Writes the outputs of one run of scenario `s` — `timeseries.csv`, the plots (PNG and SVG,
/// when `plots`), `summary.json` (the run's metrics and books) and `scenario.json` — into
/// `<out>/<s.name>/` (a run named `s.name` writes there; `s.name/NAME` into its `NAME`
/// sub-directory), as `phorce run` writes a built-in run: the writer of a user's run from
/// [`crate::runner::run_with`]. The JSON files start with [`summary::provenance`]'s keys.
/// Returns the directory written.
///
/// # Errors
/// A message naming the file or directory that could not be written.
pub fn write_run(
    out: &Path,
    s: &crate::scenario::ScenarioFile,
    run: &crate::runner::RunOutput,
    plots: bool,
) -> Result<PathBuf, String> {
    ensure_writable(out)?;
    scenario::write(
        out,
        s,
        std::slice::from_ref(run),
        plots,
        &summary::provenance(),
    )?;
    Ok(out.join(&s.name))
}
