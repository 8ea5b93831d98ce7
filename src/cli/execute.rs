//! Running scenarios with progress bars and writing their outputs (shared by `run` and
//! `reproduce`).

use std::path::Path;
use std::time::Instant;

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use serde_json::Value;

use super::CliError;
use crate::report;
use crate::runner::suite;
use crate::scenario::ScenarioFile;

/// Runs every run of every scenario in `scenarios` (in parallel on std threads), writes
/// `out/<name>/` for each, and returns `(name, summary)` per scenario and the wall time.
///
/// # Errors
/// [`CliError::BadInput`] for an unwritable `out` or a physics step the scenario refuses to
/// subdivide; [`CliError::Failed`] when a run cannot
/// be set up or an output cannot be written.
pub fn execute(
    scenarios: &[ScenarioFile],
    out: &Path,
    plots: bool,
) -> Result<(Vec<(String, Value)>, f64), CliError> {
    report::ensure_writable(out).map_err(CliError::BadInput)?;
    let start = Instant::now();
    let specs: Vec<_> = scenarios.iter().flat_map(suite::specs).collect();
    let multi = MultiProgress::new();
    let style = ProgressStyle::with_template("{prefix:>36} [{bar:30}] {percent:>3}%")
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
    let bars: Vec<ProgressBar> = specs
        .iter()
        .map(|s| {
            let b = multi.add(ProgressBar::new(1000));
            b.set_style(style.clone());
            b.set_prefix(s.name.clone());
            b
        })
        .collect();
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
    let outputs = suite::run_all(&specs, threads, &|i, f| {
        bars[i].set_position((f * 1000.0) as u64);
    })
    .map_err(|e| match e {
        // A step the scenario refuses to subdivide is bad input, like any invalid field.
        crate::runner::RunError::PhysicsStep { .. } => CliError::BadInput(e.to_string()),
        _ => CliError::Failed(e.to_string()),
    })?;
    for b in &bars {
        b.finish();
    }
    let mut summaries = Vec::new();
    let mut rest = outputs.as_slice();
    for s in scenarios {
        let n = suite::specs(s).len();
        let (mine, tail) = rest.split_at(n.min(rest.len()));
        rest = tail;
        let v = report::scenario::write(out, s, mine, plots).map_err(CliError::Failed)?;
        summaries.push((s.name.clone(), v));
    }
    Ok((summaries, start.elapsed().as_secs_f64()))
}

fn cell(v: Option<&Value>) -> String {
    match v {
        Some(Value::Number(n)) => n.as_f64().map_or_else(String::new, |x| format!("{x:.4}")),
        Some(Value::Bool(b)) => if *b { "yes" } else { "no" }.into(),
        Some(Value::Null) | None => "-".into(),
        Some(other) => other.to_string(),
    }
}

/// A plain-text table of the scenario summaries.
pub fn table(summaries: &[(String, Value)]) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<14} {:>9} {:>16} {:>12}  notes",
        "scenario", "regulated", "final error [N]", "min T [J]"
    );
    for (name, v) in summaries {
        let mut notes = Vec::new();
        if let Some(te) = v.get("task_energy_J") {
            notes.push(format!(
                "E_T eq25 {} / physical {} / drain {} J",
                cell(te.get("paper_eq25")),
                cell(te.get("physical_estimate")),
                cell(te.get("measured_drain"))
            ));
        }
        if let Some(d) = v.get("max_drop_below_table_m") {
            let mut note = format!("max drop below table {} m", cell(Some(d)));
            if let Some(w) = v.get("max_drop_below_table_without_rho_m") {
                note.push_str(&format!(" (without rho {} m)", cell(Some(w))));
            }
            notes.push(note);
        }
        if let Some(Value::Object(ph)) = v.get("rms_force_error_by_phase_N")
            && ph.len() > 1
        {
            let list: Vec<String> = ph
                .iter()
                .map(|(k, x)| format!("{k} {}", cell(Some(x))))
                .collect();
            notes.push(format!("RMS error by phase [N]: {}", list.join(", ")));
        }
        if let Some(Value::Object(p)) = v.get("properties") {
            let mut total = 0;
            let mut differ = Vec::new();
            for (prop, row) in p {
                if let (Some(Value::Object(meas)), Some(paper)) =
                    (row.get("measured"), row.get("paper"))
                {
                    for (c, t) in meas {
                        total += 1;
                        if paper.get(c) != Some(t) {
                            differ.push(format!("{prop}/{c}"));
                        }
                    }
                }
            }
            notes.push(format!(
                "Table II: {}/{total} entries as the paper{}",
                total - differ.len(),
                if differ.is_empty() {
                    String::new()
                } else {
                    format!(" (differs: {})", differ.join(", "))
                }
            ));
        }
        let _ = writeln!(
            s,
            "{:<14} {:>9} {:>16} {:>12}  {}",
            name,
            cell(v.get("regulated")),
            cell(v.get("final_force_error_N")),
            cell(v.get("min_tank_energy_J")),
            notes.join("; ")
        );
    }
    s
}
