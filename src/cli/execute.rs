//! Running scenarios with the progress display and writing their outputs (shared by `run`
//! and `reproduce`).

use std::io::Write as _;
use std::path::Path;
use std::time::Instant;

use serde_json::Value;

use super::CliError;
use super::load::Loaded;
use super::progress::{Job, Progress, duration_text};
use crate::report;
use crate::runner::suite;
use crate::say;
use crate::scenario::schema::Integrator;

/// Wall seconds per physics step used for the estimate before a run, by integrator, measured
/// on this machine (2 shared cores, release build, the whole job: setup, recording, outputs):
/// RK4 7.6 µs (`phorce reproduce`: the paper's 29 runs, 3.008e6 steps, mostly of 50 µs, in
/// 11.4 s on 2 threads), `imex` 14.8 µs (the same with `--set simulation.integrator=imex --set
/// simulation.physics_step=1e-3`: 1.354e5 steps in 1.0 s on 2 threads, where the runs' setup
/// weighs more); rounded up.
pub fn seconds_per_step(integrator: Integrator) -> f64 {
    match integrator {
        Integrator::Rk4 => 8e-6,
        Integrator::Imex => 1.5e-5,
    }
}
/// Runs estimated to take longer than this \[s\] (30 min) start only with `--yes`.
pub const LONG_RUN_S: f64 = 1800.0;
/// Runs estimated to take longer than this \[s\] have their estimate printed before they
/// start.
pub const ANNOUNCE_S: f64 = 30.0;

/// The physics steps of the whole job, the estimate of its wall time \[s\] on `threads`
/// worker threads (no less than its longest run alone), each run's steps at its integrator's
/// [`seconds_per_step`], and the mean of those over the job's steps \[s\].
pub fn estimate(scenarios: &[Loaded], threads: usize) -> (f64, f64, f64) {
    let mut total = 0.0;
    let mut work = 0.0;
    let mut longest: f64 = 0.0;
    for l in scenarios {
        let per_step = seconds_per_step(l.file.simulation.integrator);
        for spec in suite::specs(&l.file) {
            let h = spec.physics_step.unwrap_or(l.file.simulation.physics_step);
            let t = spec.duration() + spec.settle_with_impedance.unwrap_or(0.0);
            let steps = t / h;
            total += steps;
            work += steps * per_step;
            longest = longest.max(steps * per_step);
        }
    }
    let wall = (work / threads.max(1) as f64).max(longest);
    let mean = if total > 0.0 { work / total } else { 0.0 };
    (total, wall, mean)
}

/// Runs every run of every scenario in `scenarios` (in parallel on std threads), writes
/// `out/<name>/` for each, and returns `(name, summary)` per scenario and the wall time.
///
/// Before any work: `out` must be writable, and a job estimated above [`LONG_RUN_S`] needs
/// `yes` (its estimate is printed from [`ANNOUNCE_S`] on). After the runs, a step the
/// default step policy subdivided is said on the console.
///
/// # Errors
/// [`CliError::WriteFailed`] for an unwritable `out` or an output that cannot be written;
/// [`CliError::BadInput`] for a job too long without `yes`, or a run that cannot be set up
/// from its scenario (an unknown frame, a physics step the scenario refuses to subdivide),
/// naming the scenario's file.
pub fn execute(
    scenarios: &[Loaded],
    out: &Path,
    plots: bool,
    yes: bool,
) -> Result<(Vec<(String, Value)>, f64), CliError> {
    report::ensure_writable(out).map_err(CliError::WriteFailed)?;
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
    let (steps, wall, per_step) = estimate(scenarios, threads);
    if wall > LONG_RUN_S && !yes {
        return Err(CliError::BadInput(format!(
            "this job takes {steps:.3e} physics steps, estimated at {} of wall time \
             (~{:.0} µs per step on {threads} thread(s)), more than the {} that starts \
             without asking: pass --yes to start it",
            duration_text(wall),
            per_step * 1e6,
            duration_text(LONG_RUN_S)
        )));
    }
    if wall > ANNOUNCE_S {
        let _ = writeln!(
            std::io::stderr(),
            "estimated wall time {} ({steps:.3e} physics steps, ~{:.0} µs each, {threads} thread(s))",
            duration_text(wall),
            per_step * 1e6
        );
    }
    let start = Instant::now();
    let mut specs = Vec::new();
    for l in scenarios {
        specs.extend(suite::specs(&l.file));
    }
    let progress = Progress::new(
        specs
            .iter()
            .map(|s| Job {
                name: s.name.clone(),
                duration: s.duration(),
            })
            .collect(),
    );
    let result = suite::run_all(&specs, threads, &|i, f| progress.update(i, f));
    progress.finish(result.is_ok());
    let outputs = result.map_err(|e| {
        // Which scenario: the first whose runs failed to set up.
        let source = scenarios.first().map_or("", |l| l.shown.as_str());
        let source = if scenarios.len() == 1 {
            source.to_owned()
        } else {
            "one of the scenarios".to_owned()
        };
        // Every setup error comes from the scenario: an unknown frame, a step refused or
        // subdivided beyond the limit, a tank that cannot be initialised.
        CliError::BadInput(format!("{source}: {e}"))
    })?;
    for o in &outputs {
        let st = &o.metrics.physics_step;
        if st.subdivided {
            say!(
                "note: {}: simulation.physics_step = {} s is beyond the {} stability limit \
                 {:.3e} s, so the run took {:.3e} s steps (simulation.step_policy = \
                 \"subdivide\"; \"refuse\" stops instead)",
                o.name,
                st.requested_s,
                st.integrator,
                st.limit_s.unwrap_or(f64::NAN),
                o.metrics.physics_step_s
            );
        }
    }
    let mut summaries = Vec::new();
    let mut rest = outputs.as_slice();
    for l in scenarios {
        let n = suite::specs(&l.file).len();
        let (mine, tail) = rest.split_at(n.min(rest.len()));
        rest = tail;
        let prov = report::summary::scenario_provenance(l);
        let v = report::scenario::write(out, &l.file, mine, plots, &prov)
            .map_err(CliError::WriteFailed)?;
        summaries.push((l.file.name.clone(), v));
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
        if let Some(te) = v.get("task_energy") {
            notes.push(format!(
                "E_T eq25 {} / physical {} / drain {} J",
                cell(te.get("paper_eq25_j")),
                cell(te.get("physical_estimate_j")),
                cell(te.get("measured_drain_j"))
            ));
        }
        if let Some(d) = v.get("max_drop_below_table_m") {
            let mut note = format!("max drop below table {} m", cell(Some(d)));
            if let Some(w) = v.get("max_drop_below_table_without_rho_m") {
                note.push_str(&format!(" (without rho {} m)", cell(Some(w))));
            }
            notes.push(note);
        }
        if let Some(Value::Object(ph)) = v.get("rms_force_error_by_phase_n")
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
            cell(v.get("final_force_error_n")),
            cell(v.get("min_tank_energy_j")),
            notes.join("; ")
        );
        // Why not, on a line of its own under the row.
        if let Some(Value::String(why)) = v.get("regulated_reason") {
            let _ = writeln!(s, "{:<14} not regulated: {why}", "");
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::ScenarioFile;

    fn loaded(integrator: Integrator, h: f64) -> Loaded {
        let mut file = ScenarioFile::from_toml_str(
            include_str!("../../scenarios/paper-sim-a.toml"),
            "paper-sim-a.toml",
        )
        .unwrap();
        file.simulation.integrator = integrator;
        file.simulation.physics_step = h;
        Loaded {
            file,
            source: "paper-sim-a.toml".into(),
            shown: "paper-sim-a.toml".into(),
            overrides: Vec::new(),
        }
    }

    /// Each run's steps are costed at its own integrator's rate: paper-sim-a's runs under RK4
    /// at 50 µs and under `imex` at 1 ms, alone and together, on one and on two threads, against
    /// the steps counted from their durations (the same steps per run as `suite::specs` gives:
    /// duration / h).
    #[test]
    fn the_estimate_weighs_each_run_by_its_integrator() {
        let rk4 = loaded(Integrator::Rk4, 5e-5);
        let imex = loaded(Integrator::Imex, 1e-3);
        let (n_rk4, w_rk4, m_rk4) = estimate(std::slice::from_ref(&rk4), 1);
        let (n_imex, w_imex, m_imex) = estimate(std::slice::from_ref(&imex), 1);
        assert!((n_rk4 / n_imex - 20.0).abs() < 1e-9, "{n_rk4} vs {n_imex}");
        assert!((w_rk4 - n_rk4 * seconds_per_step(Integrator::Rk4)).abs() < 1e-9 * w_rk4);
        assert!((w_imex - n_imex * seconds_per_step(Integrator::Imex)).abs() < 1e-9 * w_imex);
        assert_eq!((m_rk4, m_imex), (8e-6, 1.5e-5));
        let both = [rk4, imex];
        let (n, w1, m) = estimate(&both, 1);
        assert!((n - (n_rk4 + n_imex)).abs() < 1e-6);
        assert!(
            (w1 - (w_rk4 + w_imex)).abs() < 1e-9 * w1,
            "one thread: the sum"
        );
        assert!((m - w1 / n).abs() < 1e-15, "the mean per step");
        // Two threads: half the work, but no less than the longest run alone.
        let (_, w2, _) = estimate(&both, 2);
        assert!(w2 < w1 && w2 >= 0.5 * w1 - 1e-9, "{w2} of {w1}");
    }
}
