//! Running a sweep's runs: one run by index ([`run_one`]), a batch on local threads
//! ([`run_batch`]), each giving a [`Record`], the row of the results table.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::SweepError;
use super::plan::Plan;
use crate::runner::{self, RunSpec};

/// The outcome of one run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// It ran and every required figure is `true`.
    Pass,
    /// It ran and a required figure is not `true` (its scenario is written out).
    Fail,
    /// It did not run: its scenario was refused, or the run could not be set up.
    Error,
}

impl Status {
    /// `pass`, `fail` or `error`, as in the table.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Pass => "pass",
            Status::Fail => "fail",
            Status::Error => "error",
        }
    }
}

/// One run's row: what depends only on the sweep file and the index (no wall time, no
/// worker), so that the table is the same from 1 worker, N workers or a cluster.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// The run index.
    pub index: usize,
    /// The run's name (`NAME-000012`, the scenario's `name`).
    pub name: String,
    /// The parameters' values, in [`Plan::columns`] order.
    pub parameters: Vec<Value>,
    /// The outcome.
    pub status: Status,
    /// The figures, in [`Plan::figures`] order (`null` for a run that did not run).
    pub figures: Vec<Value>,
    /// The effective scenario's hash (`scenario_hash` of `summary.json`), when it loaded.
    pub scenario_hash: Option<String>,
    /// Why it failed or did not run.
    pub reason: Option<String>,
}

/// The value at `path` (`books.controller_passive`, `phases[3].rms_force_error_n`) in `v`;
/// below a `null` (`safety` of a run without a fault) it is `null`.
pub fn lookup<'a>(v: &'a Value, path: &str) -> Option<&'a Value> {
    let mut here = v;
    for part in path.split('.') {
        if here.is_null() {
            return Some(here);
        }
        let (key, mut rest) = part.split_once('[').map_or((part, ""), |(k, r)| (k, r));
        here = here.get(key)?;
        while let Some((i, tail)) = rest.split_once(']') {
            here = here.get(i.parse::<usize>().ok()?)?;
            rest = tail.strip_prefix('[').unwrap_or(tail);
        }
    }
    Some(here)
}

/// The run's summary as `summary.json` holds it, without the provenance keys: the metrics
/// and `regulated_reason`.
fn summary_of(s: &crate::scenario::ScenarioFile, out: &runner::RunOutput) -> Value {
    let mut v = serde_json::to_value(&out.metrics).unwrap_or(Value::Null);
    if let Value::Object(m) = &mut v {
        m.insert(
            "regulated_reason".into(),
            serde_json::json!(crate::report::scenario::regulation_reason(s, &out.metrics)),
        );
    }
    v
}

/// The figures of `phorce audit` on run `s` (its run `out` read, not run again), under
/// `audit.` (`crate::audit::Audit::figures`). A scenario the audit cannot set up (its
/// robot, controller or plant) is `inconclusive`, with the reason.
fn audit_figures(s: &crate::scenario::ScenarioFile, out: &runner::RunOutput) -> Value {
    match crate::audit::audit(s, &crate::audit::AuditOptions::default(), Some(out)) {
        Ok(a) => a.figures(),
        Err(e) => serde_json::json!({
            "verdict": crate::audit::AuditVerdict::Inconclusive.as_str(),
            "passive": Value::Null,
            "failed": "",
            "reason": format!("not audited: {e}"),
            "instantaneous_min_margin_w": Value::Null,
        }),
    }
}

/// Runs run `index` of `plan` (its main run, as `phorce run` runs it), reporting the
/// fraction done to `progress`.
///
/// # Errors
/// [`SweepError::Figure`] when a figure of the plan is not a key of the run's summary (the
/// whole sweep would collect nothing there). A scenario that is refused or a run that cannot
/// be set up is a [`Status::Error`] record, not an error.
pub fn run_one(
    plan: &Plan,
    index: usize,
    progress: &mut dyn FnMut(f64),
) -> Result<Record, SweepError> {
    let point = plan.point(index);
    let mut record = Record {
        index,
        name: plan.run_name(index),
        parameters: point.parameters,
        status: Status::Error,
        figures: vec![Value::Null; plan.figures.len()],
        scenario_hash: None,
        reason: None,
    };
    let s = match plan.scenario_with(&point.sets) {
        Ok(s) => s,
        Err(e) => {
            record.reason = Some(e.to_string());
            return Ok(record);
        }
    };
    record.scenario_hash = Some(crate::cli::load::scenario_hash(&s));
    let out = match runner::run(&RunSpec::main(&s), progress) {
        Ok(o) => o,
        Err(e) => {
            record.reason = Some(e.to_string());
            return Ok(record);
        }
    };
    let mut summary = summary_of(&s, &out);
    if plan.audit
        && let Value::Object(m) = &mut summary
    {
        m.insert("audit".into(), audit_figures(&s, &out));
    }
    for (slot, f) in record.figures.iter_mut().zip(&plan.figures) {
        *slot = lookup(&summary, f)
            .cloned()
            .ok_or_else(|| SweepError::Figure {
                figure: f.clone(),
                known: summary
                    .as_object()
                    .map(|m| m.keys().cloned().collect::<Vec<_>>().join(", "))
                    .unwrap_or_default(),
            })?;
    }
    let failed: Vec<String> = plan
        .require
        .iter()
        .filter_map(|r| {
            let i = plan.figures.iter().position(|f| f == r)?;
            (record.figures[i] != Value::Bool(true)).then(|| format!("{r} = {}", record.figures[i]))
        })
        .collect();
    if failed.is_empty() {
        record.status = Status::Pass;
    } else {
        record.status = Status::Fail;
        let mut why = failed.join(", ");
        if let Some(Value::String(r)) = lookup(&summary, "regulated_reason") {
            why.push_str(&format!(" (not regulated: {r})"));
        }
        record.reason = Some(why);
    }
    Ok(record)
}

/// Runs `indices` of `plan` on up to `jobs` std threads; each record is handed to `done` as
/// it completes (from the worker thread), and `progress(position in indices, fraction)`
/// reports the runs under way.
///
/// # Errors
/// The first error of [`run_one`] or of `done` (the workers stop taking runs, the runs
/// under way finish).
pub fn run_batch(
    plan: &Plan,
    indices: &[usize],
    jobs: usize,
    progress: &(dyn Fn(usize, f64) + Sync),
    done: &(dyn Fn(Record) -> Result<(), SweepError> + Sync),
) -> Result<(), SweepError> {
    let next = Mutex::new(0_usize);
    let stop = AtomicBool::new(false);
    let first_error: Mutex<Option<SweepError>> = Mutex::new(None);
    std::thread::scope(|scope| {
        for _ in 0..jobs.clamp(1, indices.len().max(1)) {
            scope.spawn(|| {
                while !stop.load(Ordering::Relaxed) {
                    let k = {
                        let Ok(mut n) = next.lock() else { return };
                        let k = *n;
                        *n += 1;
                        k
                    };
                    let Some(&index) = indices.get(k) else { return };
                    let r = run_one(plan, index, &mut |f| progress(k, f)).and_then(done);
                    progress(k, 1.0);
                    if let Err(e) = r {
                        stop.store(true, Ordering::Relaxed);
                        if let Ok(mut slot) = first_error.lock() {
                            slot.get_or_insert(e);
                        }
                        return;
                    }
                }
            });
        }
    });
    match first_error.into_inner() {
        Ok(None) => Ok(()),
        Ok(Some(e)) => Err(e),
        Err(_) => Err(SweepError::Internal("a sweep worker panicked".into())),
    }
}
