//! Plots, PNG and SVG, with the embedded DejaVu Sans font (no system fonts needed):
//! Fig. 7 style (force error and tank energy over time), Fig. 9/10 style (force error, tank
//! energy, height, x-y path) and, for a comparison matrix, one figure per situation with the
//! controllers overlaid.

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::runner::RunOutput;
use crate::runner::record::col;
use crate::scenario::ScenarioFile;

static FONT: Once = Once::new();

/// Registers DejaVu Sans as plotters' `sans-serif` (once per process).
fn register_font() {
    FONT.call_once(|| {
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

/// One line of a panel.
struct Series {
    label: String,
    points: Vec<(f64, f64)>,
}

/// One panel: axis labels and its lines.
struct Panel {
    x_label: &'static str,
    y_label: String,
    series: Vec<Series>,
    /// Horizontal reference lines (value, label).
    marks: Vec<(f64, String)>,
}

const COLORS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-6 * hi.abs().max(1.0)).max(1e-9);
    (lo - pad, hi + pad)
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Debug| format!("plot: {e:?}");
    let (x0, x1) = range(p.series.iter().flat_map(|s| s.points.iter().map(|q| q.0)));
    let (y0, y1) = range(
        p.series
            .iter()
            .flat_map(|s| s.points.iter().map(|q| q.1))
            .chain(p.marks.iter().map(|m| m.0)),
    );
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .x_label_area_size(32)
        .y_label_area_size(62)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc(p.x_label)
        .y_desc(p.y_label.as_str())
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| err(&e))?;
    for (i, (v, label)) in p.marks.iter().enumerate() {
        let c = RGBColor(120, 120, 120);
        let s = chart
            .draw_series(LineSeries::new(vec![(x0, *v), (x1, *v)], c.stroke_width(1)))
            .map_err(|e| err(&e))?;
        if !label.is_empty() {
            s.label(label.clone()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(1))
            });
        }
        let _ = i;
    }
    for (i, s) in p.series.iter().enumerate() {
        let c = COLORS[i % COLORS.len()];
        chart
            .draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(2)))
            .map_err(|e| err(&e))?
            .label(s.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2)));
    }
    if p.series.len() > 1 || !p.marks.is_empty() {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(RGBColor(200, 200, 200))
            .label_font(("sans-serif", 12))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| err(&e))?;
    }
    Ok(())
}

fn draw_all<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    panels: &[Panel],
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Debug| format!("plot: {e:?}");
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root
        .titled(title, ("sans-serif", 18))
        .map_err(|e| err(&e))?;
    let areas = root.split_evenly((panels.len(), 1));
    for (a, p) in areas.iter().zip(panels) {
        draw_panel(a, p)?;
    }
    root.present().map_err(|e| err(&e))
}

/// Writes `stem.png` and `stem.svg` in `dir`.
fn figure(dir: &Path, stem: &str, title: &str, panels: &[Panel]) -> Result<(), String> {
    register_font();
    let h = 230 * panels.len() as u32 + 40;
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    draw_all(
        BitMapBackend::new(&png, (900, h)).into_drawing_area(),
        title,
        panels,
    )
    .map_err(|e| format!("{}: {e}", png.display()))?;
    draw_all(
        SVGBackend::new(&svg, (900, h)).into_drawing_area(),
        title,
        panels,
    )
    .map_err(|e| format!("{}: {e}", svg.display()))
}

fn series(r: &RunOutput, label: &str, x: usize, y: usize) -> Series {
    Series {
        label: label.to_owned(),
        points: r
            .recording
            .rows()
            .iter()
            .filter(|row| row[x].is_finite() && row[y].is_finite())
            .map(|row| (row[x], row[y]))
            .collect(),
    }
}

fn force_error(r: &RunOutput, label: &str) -> Series {
    series(r, label, col::T, col::F_ERR + 2)
}

fn band(s: &ScenarioFile) -> Vec<(f64, String)> {
    let f = s.task.desired_force[2].abs() * crate::runner::metrics::REGULATION_BAND;
    vec![(f, "±2 % |f_d|".into()), (-f, String::new())]
}

/// The plots of one run: `force_tank` (Fig. 7 style) and, on a table, `phases` (Fig. 9/10
/// style: force error, tank energy, z, x-y).
///
/// # Errors
/// A message naming the file.
pub fn write_run(dir: &Path, r: &RunOutput, s: &ScenarioFile) -> Result<(), String> {
    let title = format!("{} ({})", r.name, r.metrics.controller);
    let fe = Panel {
        x_label: "t [s]",
        y_label: "f_ext,z − f_d,z [N]".into(),
        series: vec![force_error(r, "force error")],
        marks: band(s),
    };
    let tank = Panel {
        x_label: "t [s]",
        y_label: "tank energy T [J]".into(),
        series: vec![series(r, "T", col::T, col::TANK)],
        marks: vec![(s.tank.lower_limit, "T_l".into())],
    };
    figure(dir, "force_tank", &title, &[fe, tank])?;
    if s.environment.kind == "table" {
        let fe = Panel {
            x_label: "t [s]",
            y_label: "f_ext,z − f_d,z [N]".into(),
            series: vec![force_error(r, "force error")],
            marks: band(s),
        };
        let tank = Panel {
            x_label: "t [s]",
            y_label: "T [J]".into(),
            series: vec![series(r, "T", col::T, col::TANK)],
            marks: vec![],
        };
        let z = Panel {
            x_label: "t [s]",
            y_label: "z [m]".into(),
            series: vec![
                series(r, "end effector", col::T, col::X + 2),
                series(r, "set-point", col::T, col::SETPOINT + 2),
            ],
            marks: vec![(s.environment.height, "table".into())],
        };
        let xy = Panel {
            x_label: "x [m]",
            y_label: "y [m]".into(),
            series: vec![
                series(r, "end effector", col::X, col::X + 1),
                series(r, "set-point", col::SETPOINT, col::SETPOINT + 1),
            ],
            marks: vec![],
        };
        figure(dir, "phases", &title, &[fe, tank, z, xy])?;
    }
    Ok(())
}

/// For a comparison matrix: per situation, the controllers' force error and height.
///
/// # Errors
/// A message naming the file.
pub fn write_matrix(dir: &Path, s: &ScenarioFile, runs: &[RunOutput]) -> Result<(), String> {
    let Some(m) = &s.matrix else { return Ok(()) };
    for sit in &m.situations {
        let prefix = format!("{}/{}/", s.name, sit.name);
        let mine: Vec<&RunOutput> = runs
            .iter()
            .filter(|r| r.name.starts_with(&prefix))
            .collect();
        let label = |r: &RunOutput| r.metrics.controller.clone();
        let fe = Panel {
            x_label: "t [s]",
            y_label: "f_ext,z − f_d,z [N]".into(),
            series: mine.iter().map(|r| force_error(r, &label(r))).collect(),
            marks: vec![],
        };
        let z = Panel {
            x_label: "t [s]",
            y_label: "z [m]".into(),
            series: mine
                .iter()
                .map(|r| series(r, &label(r), col::T, col::X + 2))
                .collect(),
            marks: if sit.environment.kind == "free" {
                vec![]
            } else {
                vec![(sit.environment.height, "surface".into())]
            },
        };
        let x = Panel {
            x_label: "t [s]",
            y_label: "x [m]".into(),
            series: mine
                .iter()
                .map(|r| series(r, &label(r), col::T, col::X))
                .collect(),
            marks: vec![],
        };
        figure(
            dir,
            &sit.name,
            &format!("Table II: {}", sit.name),
            &[fe, z, x],
        )?;
    }
    Ok(())
}
