//! The sweep entry points behind `phorce.sweep` (python/phorce/sweep.py): the plan as JSON
//! text (shipped whole to a cluster's workers, which need no files), a batch of runs by index
//! executed in Rust on local threads, and the sweep directory's store and table, so that a
//! sweep distributed by Ray writes exactly what `phorce sweep` writes (`phorce::sweep`).

use std::path::PathBuf;

use phorce::sweep::{Plan, Record, Store, SweepError, run_batch};
use pyo3::prelude::*;

use crate::errors::{bad_input, failed, guard};

fn sweep_error(e: SweepError) -> PyErr {
    match e {
        SweepError::Internal(_) | SweepError::Io { .. } => failed(e),
        other => bad_input(other),
    }
}

fn plan_of(plan_json: &str) -> PyResult<Plan> {
    serde_json::from_str(plan_json).map_err(|e| bad_input(format!("not a sweep plan: {e}")))
}

/// The plan of the sweep file at `file` (validated and resolved as `phorce sweep` does), as
/// JSON text.
#[pyfunction]
pub fn sweep_plan(file: PathBuf) -> PyResult<String> {
    guard(|| {
        let plan = Plan::load(&file).map_err(sweep_error)?;
        serde_json::to_string(&plan).map_err(failed)
    })
}

/// Opens the sweep directory `out/<name>` for the plan (resuming one of the same plan);
/// returns it and the indices still to run.
#[pyfunction]
pub fn sweep_open(plan_json: &str, out: PathBuf) -> PyResult<(PathBuf, Vec<usize>)> {
    guard(|| {
        let plan = plan_of(plan_json)?;
        let dir = out.join(&plan.name);
        let store = Store::open(&dir, &plan).map_err(sweep_error)?;
        let pending = store.pending(&plan).map_err(sweep_error)?;
        Ok((dir, pending))
    })
}

/// Runs the runs `indices` of the plan on `jobs` threads (the GIL released); returns their
/// records as JSON text, in the order of `indices`. With `store` (a sweep directory), each
/// record is also written there as it completes (a local sweep resumes after a kill).
#[pyfunction]
#[pyo3(signature = (plan_json, indices, jobs=1, store=None))]
pub fn sweep_batch(
    py: Python<'_>,
    plan_json: &str,
    indices: Vec<usize>,
    jobs: usize,
    store: Option<PathBuf>,
) -> PyResult<Vec<String>> {
    guard(|| {
        let plan = plan_of(plan_json)?;
        let store = store
            .map(|d| Store::open(&d, &plan))
            .transpose()
            .map_err(sweep_error)?;
        if let Some(&i) = indices.iter().find(|&&i| i >= plan.len()) {
            return Err(bad_input(format!(
                "run index {i} of a sweep of {} runs",
                plan.len()
            )));
        }
        let records = std::sync::Mutex::new(Vec::with_capacity(indices.len()));
        py.detach(|| {
            run_batch(&plan, &indices, jobs, &|_, _| {}, &|r| {
                if let Some(s) = &store {
                    s.write(&r)?;
                }
                if let Ok(mut v) = records.lock() {
                    v.push(r);
                }
                Ok(())
            })
        })
        .map_err(sweep_error)?;
        let mut records = records.into_inner().unwrap_or_default();
        records.sort_by_key(|r| indices.iter().position(|&i| i == r.index));
        records
            .iter()
            .map(|r| serde_json::to_string(r).map_err(failed))
            .collect()
    })
}

/// Writes records (JSON text from [`sweep_batch`]) into the sweep directory `dir`.
#[pyfunction]
pub fn sweep_store(plan_json: &str, dir: PathBuf, records: Vec<String>) -> PyResult<()> {
    guard(|| {
        let plan = plan_of(plan_json)?;
        let store = Store::open(&dir, &plan).map_err(sweep_error)?;
        for text in records {
            let r: Record = serde_json::from_str(&text)
                .map_err(|e| bad_input(format!("not a sweep record: {e}")))?;
            store.write(&r).map_err(sweep_error)?;
        }
        Ok(())
    })
}

/// Writes the results table and the failing runs' scenarios of the sweep directory `dir`;
/// returns `(pass, fail, error, table path)`.
#[pyfunction]
pub fn sweep_finish(
    plan_json: &str,
    dir: PathBuf,
    sweep_file: &str,
) -> PyResult<(usize, usize, usize, PathBuf)> {
    guard(|| {
        let plan = plan_of(plan_json)?;
        let store = Store::open(&dir, &plan).map_err(sweep_error)?;
        let o = store.finish(&plan, sweep_file).map_err(sweep_error)?;
        Ok((o.pass, o.fail, o.error, o.table))
    })
}
