//! A sweep's directory: what is written as the runs complete, so that an interrupted sweep
//! resumes where it stopped, and the results table written from it.
//!
//! ```text
//! DIR/sweep.json          the plan's hash, the run count, the columns (checked on resume)
//! DIR/runs/000012.json    one record per completed run (written whole, then renamed)
//! DIR/results.csv         the table, one row per run in index order (written at the end)
//! DIR/failing/NAME.toml   the scenario of every run that failed, rerunnable alone
//! DIR/map.png, map.svg    the status of every run (the first grid axis across)
//! ```
//!
//! A record is written to a temporary file and renamed into place, so a sweep killed at any
//! instant leaves either the whole record or none; a resumed sweep runs exactly the indices
//! without one. The table is written from the records in index order, so it does not depend
//! on the order in which workers completed them.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use serde_json::{Value, json};

use super::SweepError;
use super::exec::{Record, Status};
use super::plan::Plan;

/// The results table's file name.
pub const RESULTS: &str = "results.csv";

/// A sweep's directory (see the module docs).
#[derive(Debug, Clone)]
pub struct Store {
    dir: PathBuf,
}

/// What a finished sweep wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Outcome {
    /// Runs that passed.
    pub pass: usize,
    /// Runs that failed a requirement.
    pub fail: usize,
    /// Runs that did not run.
    pub error: usize,
    /// The results table.
    pub table: PathBuf,
    /// The failing runs' scenario files.
    pub failing: Vec<PathBuf>,
    /// The status map (PNG; the SVG beside it).
    pub map: PathBuf,
}

fn io(path: &Path, e: impl std::fmt::Display) -> SweepError {
    SweepError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// A CSV cell: numbers in Rust's shortest round-trip form, strings as they are, `null`
/// empty.
fn cell(v: &Value) -> String {
    match v {
        Value::Null => String::new(),
        Value::Bool(b) => b.to_string(),
        Value::Number(n) => n.as_f64().map_or_else(
            || n.to_string(),
            |x| {
                if n.is_f64() {
                    format!("{x:?}")
                } else {
                    n.to_string()
                }
            },
        ),
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

impl Store {
    /// Opens (creating) the sweep directory `dir` for `plan`: a new directory records the
    /// plan; an existing one must hold the same plan (its hash), else it is refused.
    ///
    /// # Errors
    /// [`SweepError::Io`] for a directory that cannot be written; [`SweepError::Changed`]
    /// for a directory of another plan.
    pub fn open(dir: &Path, plan: &Plan) -> Result<Self, SweepError> {
        let runs = dir.join("runs");
        std::fs::create_dir_all(&runs).map_err(|e| io(&runs, e))?;
        let meta = dir.join("sweep.json");
        let hash = plan.hash();
        if meta.exists() {
            let text = std::fs::read_to_string(&meta).map_err(|e| io(&meta, e))?;
            let old: Value = serde_json::from_str(&text).map_err(|e| io(&meta, e))?;
            if old.get("plan_hash") != Some(&json!(hash)) {
                return Err(SweepError::Changed {
                    dir: dir.display().to_string(),
                    was: old
                        .get("plan_hash")
                        .and_then(Value::as_str)
                        .unwrap_or("?")
                        .to_owned(),
                    now: hash,
                });
            }
        } else {
            let mut m = crate::report::summary::provenance();
            m.extend(
                json!({
                    "sweep": plan.name,
                    "description": plan.description,
                    "base": plan.base_shown,
                    "plan_hash": hash,
                    "runs": plan.len(),
                    "parameters": plan.columns,
                    "figures": plan.figures,
                    "require": plan.require,
                })
                .as_object()
                .cloned()
                .unwrap_or_default(),
            );
            crate::report::summary::write_json(&meta, &m).map_err(|e| SweepError::Io {
                path: meta.display().to_string(),
                message: e,
            })?;
        }
        Ok(Self {
            dir: dir.to_owned(),
        })
    }

    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn record_path(&self, index: usize) -> PathBuf {
        self.dir.join("runs").join(format!("{index:06}.json"))
    }

    /// The indices with a record.
    ///
    /// # Errors
    /// [`SweepError::Io`] when the directory cannot be listed.
    pub fn done(&self) -> Result<BTreeSet<usize>, SweepError> {
        let runs = self.dir.join("runs");
        let mut out = BTreeSet::new();
        for e in std::fs::read_dir(&runs).map_err(|e| io(&runs, e))? {
            let e = e.map_err(|e| io(&runs, e))?;
            let name = e.file_name();
            let name = name.to_string_lossy();
            if let Some(i) = name
                .strip_suffix(".json")
                .and_then(|n| n.parse::<usize>().ok())
            {
                out.insert(i);
            }
        }
        Ok(out)
    }

    /// The indices of `plan` without a record, in order.
    ///
    /// # Errors
    /// As [`Store::done`].
    pub fn pending(&self, plan: &Plan) -> Result<Vec<usize>, SweepError> {
        let done = self.done()?;
        Ok((0..plan.len()).filter(|i| !done.contains(i)).collect())
    }

    /// Writes `r` (whole, then renamed into place).
    ///
    /// # Errors
    /// [`SweepError::Io`].
    pub fn write(&self, r: &Record) -> Result<(), SweepError> {
        let path = self.record_path(r.index);
        let tmp = path.with_extension("json.partial");
        let text = serde_json::to_string(r).map_err(|e| io(&path, e))?;
        std::fs::write(&tmp, text + "\n").map_err(|e| io(&tmp, e))?;
        std::fs::rename(&tmp, &path).map_err(|e| io(&path, e))
    }

    /// Reads every record, in index order.
    ///
    /// # Errors
    /// [`SweepError::Io`] for a record that cannot be read or parsed.
    pub fn records(&self) -> Result<Vec<Record>, SweepError> {
        self.done()?
            .into_iter()
            .map(|i| {
                let p = self.record_path(i);
                let text = std::fs::read_to_string(&p).map_err(|e| io(&p, e))?;
                serde_json::from_str(&text).map_err(|e| io(&p, e))
            })
            .collect()
    }

    /// Writes the results table, the failing runs' scenario files and the status map from
    /// the records of `plan` (every run must have one).
    ///
    /// # Errors
    /// [`SweepError::Incomplete`] when runs are missing; [`SweepError::Io`].
    pub fn finish(&self, plan: &Plan, sweep_file: &str) -> Result<Outcome, SweepError> {
        let records = self.records()?;
        let missing = plan.len().saturating_sub(records.len());
        if missing > 0 || records.len() != plan.len() {
            return Err(SweepError::Incomplete {
                dir: self.dir.display().to_string(),
                missing,
            });
        }
        let table = self.dir.join(RESULTS);
        let tmp = self.dir.join(format!("{RESULTS}.partial"));
        {
            let mut w = csv::Writer::from_path(&tmp).map_err(|e| io(&tmp, e))?;
            let mut header = vec!["index".to_owned(), "name".to_owned()];
            header.extend(plan.columns.iter().cloned());
            header.push("status".into());
            header.extend(plan.figures.iter().cloned());
            header.extend(["scenario_hash".to_owned(), "reason".to_owned()]);
            w.write_record(&header).map_err(|e| io(&tmp, e))?;
            for r in &records {
                let mut row = vec![r.index.to_string(), r.name.clone()];
                row.extend(r.parameters.iter().map(cell));
                row.push(r.status.as_str().into());
                row.extend(r.figures.iter().map(cell));
                row.push(r.scenario_hash.clone().unwrap_or_default());
                row.push(r.reason.clone().unwrap_or_default());
                w.write_record(&row).map_err(|e| io(&tmp, e))?;
            }
            w.flush().map_err(|e| io(&tmp, e))?;
        }
        std::fs::rename(&tmp, &table).map_err(|e| io(&table, e))?;
        let failing_dir = self.dir.join("failing");
        let _ = std::fs::remove_dir_all(&failing_dir);
        let mut failing = Vec::new();
        for r in records.iter().filter(|r| r.status != Status::Pass) {
            // A run whose scenario was refused has no scenario to rerun: the table says why.
            let Ok(s) = plan.scenario(r.index) else {
                continue;
            };
            std::fs::create_dir_all(&failing_dir).map_err(|e| io(&failing_dir, e))?;
            let path = failing_dir.join(format!("{}.toml", r.name));
            let body = toml::to_string(&s).map_err(|e| io(&path, e))?;
            let point = plan.point(r.index);
            let mut text = format!(
                "# Run {} of sweep `{}` ({sweep_file}): {}{}.\n# Base {} with:\n",
                r.index,
                plan.name,
                r.status.as_str(),
                r.reason
                    .as_ref()
                    .map_or(String::new(), |w| format!(": {w}")),
                plan.base_shown
            );
            for s in &point.sets {
                text.push_str(&format!("#   --set {s}\n"));
            }
            text.push_str(&format!(
                "# Rerun it alone: phorce run {}\n\n",
                path.display()
            ));
            text.push_str(&body);
            std::fs::write(&path, text).map_err(|e| io(&path, e))?;
            failing.push(path);
        }
        super::map::write(&self.dir, plan, &records).map_err(|message| SweepError::Io {
            path: self.dir.join("map.png").display().to_string(),
            message,
        })?;
        let count = |s: Status| records.iter().filter(|r| r.status == s).count();
        Ok(Outcome {
            pass: count(Status::Pass),
            fail: count(Status::Fail),
            error: count(Status::Error),
            table,
            failing,
            map: self.dir.join("map.png"),
        })
    }
}
