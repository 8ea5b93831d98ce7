//! The status map of a sweep: one cell per run, the first grid axis across, every
//! combination of the others (and the random draws, labelled `draw k`: their values differ
//! along a row and are in the table) down, coloured by the run's status and labelled with the
//! requirements it failed; written by `phorce sweep` as `map.png` (2x) and
//! `map.svg` beside `results.csv`, from the records alone.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use serde_json::Value;

use super::exec::{Record, Status};
use super::plan::Plan;

const PASS: RGBColor = RGBColor(0x4c, 0xa8, 0x5a);
const FAIL: RGBColor = RGBColor(0xd9, 0x5f, 0x3b);
const ERROR: RGBColor = RGBColor(0x9e, 0x9e, 0x9e);
const CELL_W: i32 = 120;
const CELL_H: i32 = 34;
const LEFT: i32 = 250;
const TOP: i32 = 74;
const BOTTOM: i32 = 40;

/// A label as the table writes it, shortened for a cell (`1000.0` → `1e3`).
fn short(v: &Value) -> String {
    match v {
        Value::Number(n) => n.as_f64().map_or_else(
            || n.to_string(),
            |x| {
                let l = x.abs().log10();
                if x != 0.0 && !(-2.0..4.0).contains(&l) {
                    format!("{x:.0e}")
                } else {
                    format!("{}", (x * 1e3).round() / 1e3)
                }
            },
        ),
        Value::String(s) => s.clone(),
        Value::Null => "-".into(),
        other => other.to_string(),
    }
}

/// The cell's text: the failed requirements (the last part of each path), or the status.
fn cell_text(plan: &Plan, r: &Record) -> String {
    match r.status {
        Status::Pass => "pass".into(),
        Status::Error => "did not run".into(),
        Status::Fail => plan
            .require
            .iter()
            .filter(|q| {
                plan.figures
                    .iter()
                    .position(|f| f == *q)
                    .is_some_and(|i| r.figures[i] != Value::Bool(true))
            })
            .map(|q| {
                let last = q.rsplit('.').next().unwrap_or(q);
                format!("not {}", last.trim_start_matches("controller_"))
            })
            .collect::<Vec<_>>()
            .join(", "),
    }
}

/// The map's layout: `(columns, rows)`; the column of run `i` is `i / rows`.
fn shape(plan: &Plan) -> (usize, usize) {
    let cols = plan.axes.first().map_or(1, |a| a.levels.len()).max(1);
    (cols, plan.len() / cols)
}

fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    plan: &Plan,
    records: &[Record],
    k: f64,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let s = |v: i32| (f64::from(v) * k).round() as i32;
    let font = |size: i32| ("sans-serif", f64::from(s(size))).into_font();
    area.fill(&WHITE)?;
    let (cols, rows) = shape(plan);
    let title = format!("sweep {}: {} runs", plan.name, plan.len());
    area.draw(&Text::new(title, (s(10), s(8)), font(16)))?;
    if let Some(a) = plan.axes.first() {
        area.draw(&Text::new(
            plan.columns[a.column].clone(),
            (s(LEFT), s(32)),
            font(13),
        ))?;
        for (c, l) in a.levels.iter().enumerate() {
            let x = LEFT + c as i32 * CELL_W;
            area.draw(&Text::new(short(&l.label), (s(x + 8), s(52)), font(13)))?;
        }
    }
    let others: Vec<&str> = plan
        .columns
        .iter()
        .enumerate()
        .filter(|(i, _)| plan.axes.first().is_none_or(|a| a.column != *i))
        .map(|(_, c)| c.as_str())
        .collect();
    area.draw(&Text::new(others.join(" / "), (s(10), s(52)), font(13)))?;
    for r in records {
        let (c, row) = (r.index / rows, r.index % rows);
        if c >= cols {
            continue;
        }
        let x = LEFT + c as i32 * CELL_W;
        let y = TOP + row as i32 * CELL_H;
        let color = match r.status {
            Status::Pass => PASS,
            Status::Fail => FAIL,
            Status::Error => ERROR,
        };
        area.draw(&Rectangle::new(
            [(s(x + 1), s(y + 1)), (s(x + CELL_W - 1), s(y + CELL_H - 1))],
            color.filled(),
        ))?;
        area.draw(&Text::new(
            cell_text(plan, r),
            (s(x + 6), s(y + 10)),
            font(11).color(&WHITE),
        ))?;
        if c == 0 {
            let label: Vec<String> = r
                .parameters
                .iter()
                .enumerate()
                .filter(|(i, _)| plan.axes.first().is_none_or(|a| a.column != *i))
                .map(|(i, v)| {
                    // A random parameter differs along the row: name the draw instead.
                    if plan.randoms.iter().any(|r| r.column == i) {
                        format!("draw {}", r.index % plan.samples)
                    } else {
                        short(v)
                    }
                })
                .collect();
            area.draw(&Text::new(label.join(" / "), (s(10), s(y + 10)), font(12)))?;
        }
    }
    let y = TOP + rows as i32 * CELL_H + 12;
    for (i, (color, what)) in [
        (PASS, "pass (every requirement met)"),
        (FAIL, "fail (the requirements named)"),
        (ERROR, "did not run"),
    ]
    .iter()
    .enumerate()
    {
        let x = 10 + i as i32 * 250;
        area.draw(&Rectangle::new(
            [(s(x), s(y)), (s(x + 14), s(y + 14))],
            color.filled(),
        ))?;
        area.draw(&Text::new(*what, (s(x + 20), s(y)), font(12)))?;
    }
    area.present()
}

/// Writes `map.png` (2x) and `map.svg` of `records` (every run of `plan`) into `dir`.
///
/// # Errors
/// A message naming the file.
pub fn write(dir: &Path, plan: &Plan, records: &[Record]) -> Result<(), String> {
    // DejaVu Sans as plotters' `sans-serif`, as the run plots use (re-registering is cheap).
    let _ =
        plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
    let (cols, rows) = shape(plan);
    let w = (LEFT + cols as i32 * CELL_W + 20).max(780) as u32;
    let h = (TOP + rows as i32 * CELL_H + BOTTOM) as u32;
    let png = dir.join("map.png");
    let svg = dir.join("map.svg");
    draw(
        &BitMapBackend::new(&png, (2 * w, 2 * h)).into_drawing_area(),
        plan,
        records,
        2.0,
    )
    .map_err(|e| format!("{}: {e}", png.display()))?;
    draw(
        &SVGBackend::new(&svg, (w, h)).into_drawing_area(),
        plan,
        records,
        1.0,
    )
    .map_err(|e| format!("{}: {e}", svg.display()))
}
