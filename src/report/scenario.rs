//! The outputs of one scenario: every run's `timeseries.csv`, plots and `summary.json` under
//! `out/<scenario>/` (sub-runs in sub-directories), and the scenario's summary object.

use std::path::Path;

use serde_json::{Map, Value, json};

use super::{Staging, csv, plot, summary, table_ii};
use crate::runner::metrics::REGULATION_BAND;
use crate::runner::{RunMetrics, RunOutput};
use crate::scenario::ScenarioFile;

/// The directory of a run relative to `out/<scenario>/`: `""` for the main run,
/// `"no-rho"` for `<scenario>/no-rho`.
fn sub_dir<'a>(scenario: &str, run: &'a str) -> &'a str {
    run.strip_prefix(scenario)
        .map_or(run, |r| r.trim_start_matches('/'))
}

/// Why a run with force control is not `regulated` (`None` when it is, or has no force
/// control): the divergence, or the largest force error over the final second of force
/// control against the band of [`REGULATION_BAND`] `· |f_d|`, and an empty tank when there
/// was one: during force control it withheld the force part; outside it (the first ticks of a
/// run that starts at `T(0) = T_l`, before the force loop closes) it rationed nothing.
pub fn regulation_reason(s: &ScenarioFile, m: &RunMetrics) -> Option<String> {
    if m.regulated != Some(false) {
        return None;
    }
    if let Some(t) = m.diverged_at_s {
        return Some(format!("the simulation diverged at {t:.3} s"));
    }
    let band = REGULATION_BAND * s.task.desired_force[2].abs();
    let mut why = if m.max_force_error_final_second_n.is_finite() {
        format!(
            "max |F_z - F_d,z| over the final second of force control is {:.4} N, outside the \
             {:.0} % band of |f_d| ({band:.4} N)",
            m.max_force_error_final_second_n,
            REGULATION_BAND * 100.0
        )
    } else {
        "the force error over the final second of force control is not finite".to_owned()
    };
    if let Some(t) = &m.tank {
        let during = t.depleted_in_force_control_ticks;
        let outside = t.depleted_ticks.saturating_sub(during);
        if during > 0 {
            why.push_str(&format!(
                "; the tank was at its lower limit on {during} ticks of force control, \
                 withholding the force part"
            ));
        }
        if outside > 0 {
            let at_start = if t.initial_j <= t.lower_limit_j {
                " (T(0) = T_l)"
            } else {
                ""
            };
            why.push_str(&format!(
                "; {}the tank was at its lower limit on {outside} ticks outside force \
                 control{at_start}, with the force part off (nothing withheld)",
                if during > 0 { "and " } else { "" }
            ));
        }
    }
    Some(why)
}

/// A run's `summary.json`: `prov`, its metrics, and `regulated_reason`.
fn run_summary(s: &ScenarioFile, r: &RunOutput, prov: &Map<String, Value>) -> Value {
    let mut v = summary::with_keys(
        prov,
        serde_json::to_value(&r.metrics).unwrap_or(Value::Null),
    );
    if let Value::Object(m) = &mut v {
        m.insert(
            "regulated_reason".into(),
            json!(regulation_reason(s, &r.metrics)),
        );
    }
    v
}

/// Writes all outputs of scenario `s` (runs `runs`) into `out/<name>/` (staged, then moved
/// into place) and returns its summary object; every JSON file starts with the keys of
/// `prov` (see [`summary::scenario_provenance`]).
///
/// # Errors
/// A message naming the file or directory that could not be written.
pub fn write(
    out: &Path,
    s: &ScenarioFile,
    runs: &[RunOutput],
    plots: bool,
    prov: &Map<String, Value>,
) -> Result<Value, String> {
    let staging = Staging::new(out, &s.name)?;
    for r in runs {
        let dir = staging.dir().join(sub_dir(&s.name, &r.name));
        std::fs::create_dir_all(&dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        csv::write(&dir.join("timeseries.csv"), &r.recording)?;
        if plots && s.matrix.is_none() {
            plot::write_run(&dir, r, s)?;
        }
        summary::write_json(&dir.join("summary.json"), &run_summary(s, r, prov))?;
    }
    let value = summary::with_keys(prov, scenario_summary(s, runs));
    if s.matrix.is_none() {
        // The main run's summary.json is the run's; add the scenario's comparison keys.
        summary::write_json(&staging.dir().join("scenario.json"), &value)?;
    } else {
        summary::write_json(&staging.dir().join("summary.json"), &value)?;
        if plots {
            plot::write_matrix(staging.dir(), s, runs)?;
        }
    }
    staging.commit()?;
    Ok(value)
}

fn num(v: f64) -> Value {
    serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number)
}

/// The summary object of a scenario (the entry `scenarios.<name>` of `out/summary.json`).
pub fn scenario_summary(s: &ScenarioFile, runs: &[RunOutput]) -> Value {
    let mut m = Map::new();
    m.insert("description".into(), json!(s.description));
    if let Some(mx) = &s.matrix {
        // The headline keys come from the unified controller on the first contact situation.
        let headline = mx
            .situations
            .iter()
            .find(|x| x.environment.kind != "free")
            .and_then(|x| {
                let name = format!("{}/{}/unified", s.name, x.name);
                runs.iter().find(|r| r.name == name)
            });
        if let Some(h) = headline {
            let hm = &h.metrics;
            m.insert("headline_run".into(), json!(h.name));
            m.insert("regulated".into(), json!(hm.regulated));
            m.insert("regulated_reason".into(), json!(regulation_reason(s, hm)));
            m.insert("final_force_error_n".into(), num(hm.final_force_error_n));
            m.insert(
                "min_tank_energy_j".into(),
                hm.min_tank_energy_j.map_or(Value::Null, num),
            );
            m.insert("p0_m".into(), json!(hm.p0_m));
        }
        let t = table_ii::table(s, runs);
        m.extend(t);
        return Value::Object(m);
    }
    let Some(main) = runs.first() else {
        return Value::Object(m);
    };
    let mm = &main.metrics;
    m.insert("regulated".into(), json!(mm.regulated));
    m.insert("regulated_reason".into(), json!(regulation_reason(s, mm)));
    m.insert("final_force_error_n".into(), num(mm.final_force_error_n));
    m.insert(
        "min_tank_energy_j".into(),
        mm.min_tank_energy_j.map_or(Value::Null, num),
    );
    m.insert("p0_m".into(), json!(mm.p0_m));
    m.insert("physics_step_s".into(), num(mm.physics_step_s));
    m.insert("diverged_at_s".into(), json!(mm.diverged_at_s));
    if let (Some([paper, physical]), Some(tank)) = (mm.task_energy_j, &mm.tank) {
        m.insert(
            "task_energy".into(),
            json!({
                "paper_eq25_j": num(paper),
                "physical_estimate_j": num(physical),
                // The drain eqs. (24)-(25) estimate: the force part's, less its derivative
                // term's work (which under zero-order hold goes through the tank too).
                "measured_drain_j": num(tank
                    .drain_without_derivative_j
                    .unwrap_or(tank.net_drain_by_force_part_j)),
                "net_drain_by_force_part_j": num(tank.net_drain_by_force_part_j),
                "derivative_work_j": tank.derivative_work_j.map_or(Value::Null, num),
                "tank_initial_j": num(tank.initial_j),
                "tank_from_dissipation_j": num(tank.from_dissipation_j),
            }),
        );
    }
    let mut phases = Map::new();
    for p in &mm.phases {
        phases.insert(p.name.clone(), num(p.rms_force_error_n));
    }
    m.insert("rms_force_error_by_phase_n".into(), Value::Object(phases));
    if s.environment.kind == "table" {
        m.insert(
            "max_drop_below_table_m".into(),
            mm.max_drop_below_surface_m.map_or(Value::Null, num),
        );
        for r in &runs[1..] {
            if !r.metrics.shaping {
                m.insert(
                    "max_drop_below_table_without_rho_m".into(),
                    r.metrics.max_drop_below_surface_m.map_or(Value::Null, num),
                );
            }
        }
        if let Some(sh) = &s.controller.shaping {
            m.insert("d_max_m".into(), num(sh.d_max));
        }
    }
    m.insert(
        "passivity_ledger".into(),
        json!({
            "controller_residual_j": num(mm.books.controller_residual_j),
            "controller_passive": mm.books.controller_passive,
            "plant_residual_j": num(mm.books.plant_residual_j),
            "tank_ledger_residual_j": mm.tank.as_ref().map_or(Value::Null, |t| num(t.ledger_residual_j)),
        }),
    );
    // Which reading of the tank law each run used, and what it gave (Fig. 7 under both).
    let mut readings = Map::new();
    for r in runs {
        if let Some(t) = &r.metrics.tank {
            readings.insert(
                r.name.clone(),
                json!({
                    "detach": t.detach,
                    "release": t.release,
                    "lower_limit_j": num(t.lower_limit_j),
                    "initial_tank_energy_j": num(t.initial_j),
                    "regulated": r.metrics.regulated,
                    "final_force_error_n": num(r.metrics.final_force_error_n),
                    "min_tank_energy_j": num(t.min_j),
                    "final_tank_energy_j": num(t.final_j),
                    "tank_from_dissipation_j": num(t.from_dissipation_j),
                    "tank_refused_detached_j": num(t.refused_detached_j),
                    "bound_violations": t.bound_violations,
                }),
            );
        }
    }
    if !readings.is_empty() {
        m.insert("tank_readings".into(), Value::Object(readings));
    }
    let mut runs_v = Map::new();
    for r in runs {
        runs_v.insert(
            r.name.clone(),
            serde_json::to_value(&r.metrics).unwrap_or(Value::Null),
        );
    }
    m.insert("runs".into(), Value::Object(runs_v));
    Value::Object(m)
}
