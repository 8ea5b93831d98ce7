//! Table II from measurements: each controller on each situation gives a row of measured
//! numbers; fixed criteria (stated in `scenarios/table-ii.toml` and `docs/reproduction.md`)
//! turn the rows into the table's ticks and crosses.

use serde_json::{Map, Value, json};

use crate::runner::RunOutput;
use crate::scenario::ScenarioFile;

/// The paper's Table II: `(property, [impedance, force, unified])`.
pub const PAPER: [(&str, [bool; 3]); 6] = [
    ("compliance", [true, false, true]),
    ("force_regulation", [false, true, true]),
    ("unmodeled_environments", [true, false, true]),
    ("stability_in_non_contact", [true, false, true]),
    ("stability_in_transition", [true, false, true]),
    ("stability_in_contact", [true, true, true]),
];

/// The measured numbers of one run that the criteria use.
#[derive(Clone, Copy, Debug, Default)]
struct Row {
    diverged: bool,
    regulated: bool,
    final_error: f64,
    max_deviation: f64,
    final_speed: f64,
    in_contact_at_end: bool,
    first_contact: bool,
    contact_losses: u32,
    max_drop: f64,
    push_deflection: f64,
    deflection_after_release: f64,
    passive: bool,
}

fn row(r: &RunOutput, s: &ScenarioFile, situation: &str) -> Row {
    let m = &r.metrics;
    let rec = &r.recording;
    let c = rec.layout();
    let in_contact_at_end = rec.last().is_some_and(|last| last[c.contact] > 0.5);
    let mut out = Row {
        diverged: m.diverged_at_s.is_some(),
        regulated: m.regulated == Some(true),
        final_error: m.final_force_error_n,
        max_deviation: m.max_setpoint_deviation_m,
        final_speed: if m.diverged_at_s.is_some() {
            f64::INFINITY
        } else {
            m.final_speed_m_s
        },
        in_contact_at_end,
        first_contact: m.first_contact_s.is_some(),
        contact_losses: m.contact_losses,
        max_drop: m.max_drop_below_surface_m.unwrap_or(0.0),
        push_deflection: f64::NAN,
        deflection_after_release: f64::NAN,
        passive: m.books.controller_passive,
    };
    let sit = s
        .matrix
        .as_ref()
        .and_then(|mx| mx.situations.iter().find(|x| x.name == situation));
    if let Some(d) = sit.and_then(|x| x.disturbances.first()) {
        let dx = |row: &[f64]| (row[c.x] - row[c.setpoint]).abs();
        out.push_deflection = rec
            .rows()
            .filter(|row| row[c.t] >= d.start && row[c.t] <= d.start + d.duration)
            .map(dx)
            .fold(0.0, f64::max);
        let after = d.start + d.duration + 1.5;
        out.deflection_after_release = rec
            .rows()
            .find(|row| row[c.t] >= after - 1e-9)
            .map_or(f64::INFINITY, dx);
        if out.diverged {
            out.push_deflection = f64::INFINITY;
        }
    }
    out
}

fn num(v: f64) -> Value {
    serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number)
}

/// The `table` (one row per controller and situation) and `properties` (ticks) objects.
pub fn table(s: &ScenarioFile, runs: &[RunOutput]) -> Map<String, Value> {
    let mut out = Map::new();
    let Some(m) = &s.matrix else { return out };
    let mut rows = Vec::new();
    let get = |sit: &str, c: &str| -> Option<Row> {
        let name = format!("{}/{sit}/{c}", s.name);
        runs.iter().find(|r| r.name == name).map(|r| row(r, s, sit))
    };
    for sit in &m.situations {
        for c in &m.controllers {
            if let Some(r) = get(&sit.name, c) {
                rows.push(json!({
                    "situation": sit.name,
                    "controller": c,
                    "diverged": r.diverged,
                    "regulated": r.regulated,
                    "final_force_error_n": num(r.final_error),
                    "max_setpoint_deviation_m": num(r.max_deviation),
                    "final_speed_m_s": num(r.final_speed),
                    "in_contact_at_end": r.in_contact_at_end,
                    "contact_losses": r.contact_losses,
                    "max_drop_below_surface_m": num(r.max_drop),
                    "push_deflection_m": num(r.push_deflection),
                    "deflection_1_5s_after_release_m": num(r.deflection_after_release),
                    "controller_passive": r.passive,
                }));
            }
        }
    }
    out.insert("table".into(), Value::Array(rows));
    let mut props = Map::new();
    for (ci, c) in ["impedance", "force", "unified"].iter().enumerate() {
        let r = |sit: &str| {
            get(sit, c).unwrap_or(Row {
                diverged: true,
                ..Row::default()
            })
        };
        let free = r("free-motion");
        let nominal = r("wall-nominal");
        let stiffer = r("wall-stiffer");
        let softer = r("wall-softer");
        let loss = r("contact-loss");
        let settled = |x: &Row| {
            !x.diverged && x.in_contact_at_end && x.contact_losses <= 1 && x.final_speed < 0.01
        };
        let measured = [
            !free.diverged && free.push_deflection < 0.03 && free.deflection_after_release < 0.01,
            nominal.regulated && softer.regulated,
            settled(&stiffer) && settled(&softer),
            !free.diverged && free.max_deviation < 0.1 && free.final_speed < 0.01,
            !nominal.diverged
                && nominal.first_contact
                && nominal.contact_losses <= 1
                && !loss.diverged
                && loss.max_drop < 0.1
                && loss.final_speed < 0.01,
            settled(&nominal),
        ];
        for (pi, (p, paper)) in PAPER.iter().enumerate() {
            let e = props
                .entry((*p).to_owned())
                .or_insert_with(|| json!({"measured": {}, "paper": {}}));
            e["measured"][*c] = json!(measured[pi]);
            e["paper"][*c] = json!(paper[ci]);
        }
    }
    let agree = props.values().all(|v| v["measured"] == v["paper"]);
    out.insert("properties".into(), Value::Object(props));
    out.insert("agrees_with_paper".into(), json!(agree));
    out
}
