//! `phorce.run` and `phorce.audit`: the scenario runner and the passivity audits of the
//! `phorce` command, returning their summaries as JSON text (parsed by the Python package) and
//! the time series as one array.

use std::path::PathBuf;

use phorce::cli::{self, CliError};
use phorce::runner::{self, suite};
use pyo3::prelude::*;

use crate::array::{ArrayOf2, matrix};
use crate::controller::{load_loaded, load_scenario};
use crate::errors::{bad_input, failed, guard};

fn cli_error(e: CliError) -> PyErr {
    match e {
        CliError::BadInput(m) | CliError::WriteFailed(m) => bad_input(m),
        CliError::Internal(m) => failed(m),
    }
}

/// The names of the embedded scenarios.
pub fn known_names() -> Vec<&'static str> {
    cli::scenarios::PAPER
        .iter()
        .chain(cli::scenarios::EXTRA)
        .map(|(n, _)| *n)
        .collect()
}

/// The names of the scenarios shipped inside phorce (usable by name in `run`, `audit` and
/// `Controller.from_scenario`).
#[pyfunction]
pub fn scenario_names() -> Vec<&'static str> {
    known_names()
}

/// Runs every run of `scenario` (a TOML file or an embedded scenario's name) as `phorce run`
/// does. With `out`, writes `out/<name>/` (CSV, plots unless `plots=False`, summaries) as
/// the CLI does. Returns the scenario summary (JSON text), the column names (with units, see
/// `phorce::runner::record::Layout`), the phase names (the phase column holds indices into
/// them) and the main run's time series (rows, columns).
///
/// The GIL is released while the runs compute.
#[pyfunction]
#[pyo3(signature = (scenario, out=None, plots=true))]
pub fn run_json<'py>(
    py: Python<'py>,
    scenario: &str,
    out: Option<PathBuf>,
    plots: bool,
) -> PyResult<(String, Vec<String>, Vec<String>, ArrayOf2<'py>)> {
    guard(|| {
        let loaded = load_loaded(scenario)?;
        let s = &loaded.file;
        let specs = suite::specs(s);
        let outputs = py
            .detach(|| {
                let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
                suite::run_all(&specs, threads, &|_, _| {})
            })
            .map_err(|e| match e {
                runner::RunError::PhysicsStep { .. }
                | runner::RunError::Subdivision { .. }
                | runner::RunError::SampledLoop { .. } => bad_input(e.to_string()),
                _ => failed(e.to_string()),
            })?;
        let summary = match &out {
            Some(dir) => {
                phorce::report::ensure_writable(dir).map_err(bad_input)?;
                let prov = phorce::report::summary::scenario_provenance(&loaded);
                phorce::report::scenario::write(dir, s, &outputs, plots, &prov).map_err(failed)?
            }
            None => phorce::report::scenario::scenario_summary(s, &outputs),
        };
        let main = outputs
            .first()
            .ok_or_else(|| failed(format!("{}: the scenario has no runs", s.name)))?;
        let rec = &main.recording;
        let rows: Vec<&[f64]> = rec.rows().collect();
        let table = nalgebra::DMatrix::from_fn(rows.len(), rec.layout().len(), |r, c| rows[r][c]);
        let text = serde_json::to_string(&summary).map_err(failed)?;
        Ok((
            text,
            rec.layout().names().to_vec(),
            rec.phase_names().to_vec(),
            matrix(py, &table),
        ))
    })
}

/// Runs `phorce audit` on `scenario` into `out` (`out/<name>/audit.json`); returns whether
/// every audit passed and the audit's JSON text.
#[pyfunction]
#[pyo3(signature = (scenario, out, cases=256, seed=0x5eed))]
pub fn audit_json(
    py: Python<'_>,
    scenario: &str,
    out: PathBuf,
    cases: u32,
    seed: u64,
) -> PyResult<(bool, String)> {
    guard(|| {
        let s = load_scenario(scenario)?;
        let args = cli::audit::AuditArgs {
            scenario: scenario.to_owned(),
            set: Vec::new(),
            out: out.clone(),
            cases,
            seed,
        };
        let passed = py.detach(|| cli::audit::run(&args)).map_err(cli_error)?;
        let path = out.join(&s.name).join("audit.json");
        let text = std::fs::read_to_string(&path)
            .map_err(|e| failed(format!("cannot read {}: {e}", path.display())))?;
        Ok((passed, text))
    })
}
