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
    /// The y-range; `None`: the range of the lines and marks, padded by 5 %. Lines that
    /// leave the range are cut at the panel's border.
    y_range: Option<(f64, f64)>,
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

/// How wide lines are stroked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stroke {
    /// One polyline per run: the backend joins the segments (SVG, whose viewers join lines
    /// properly).
    Polyline,
    /// Every segment on its own. plotters 0.3 fills a polyline wider than 1 px as a single
    /// polygon, which an almost reversing path (a jump, then back down within a pixel or
    /// two) turns into a spike through the panel below while the jump itself is left out
    /// (issue 5): segments have no joins, so nothing can spike.
    Segments,
}

/// The parts of the polyline `points` inside `[x.0, x.1] × [y.0, y.1]`: every segment that
/// leaves the box is cut at its border (Liang–Barsky), so that a line is never drawn over a
/// neighbouring panel; a line that leaves and comes back gives two runs.
fn clip(points: &[(f64, f64)], x: (f64, f64), y: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut run: Vec<(f64, f64)> = Vec::new();
    let lerp =
        |a: (f64, f64), b: (f64, f64), t: f64| (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let inside = [
            (-dx, a.0 - x.0),
            (dx, x.1 - a.0),
            (-dy, a.1 - y.0),
            (dy, y.1 - a.1),
        ]
        .iter()
        .all(|&(p, q)| {
            if p == 0.0 {
                q >= 0.0
            } else if p < 0.0 {
                t0 = t0.max(q / p);
                t0 <= t1
            } else {
                t1 = t1.min(q / p);
                t0 <= t1
            }
        });
        if !inside {
            if !run.is_empty() {
                runs.push(std::mem::take(&mut run));
            }
            continue;
        }
        if t0 > 0.0 || run.is_empty() {
            if !run.is_empty() {
                runs.push(std::mem::take(&mut run));
            }
            run.push(if t0 > 0.0 { lerp(a, b, t0) } else { a });
        }
        run.push(if t1 < 1.0 { lerp(a, b, t1) } else { b });
        if t1 < 1.0 {
            runs.push(std::mem::take(&mut run));
        }
    }
    if !run.is_empty() {
        runs.push(run);
    }
    runs
}

/// The number of decimals of tick labels over a range of width `span` with at most
/// `max_labels` ticks: those of the finest "nice" step (1, 2 or 5 × 10^k) that plotters
/// may choose.
fn label_decimals(span: f64, max_labels: usize) -> usize {
    if !(span.is_finite() && span > 0.0) {
        return 1;
    }
    let least = span / (max_labels.max(2) - 1) as f64;
    let decade = 10f64.powf(least.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * decade)
        .find(|s| *s >= least * (1.0 - 1e-9))
        .unwrap_or(10.0 * decade);
    (-step.log10() - 1e-9).ceil().clamp(0.0, 12.0) as usize
}

/// A tick label with `decimals` decimals; never `-0.0` (a tick at zero computed as `-1e-21`,
/// or a negative value that rounds to zero, prints as `0.0`).
fn tick_label(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|c| c == b'0' || c == b'.') => rest.to_owned(),
        _ => s,
    }
}

/// The pixels of a panel's plotting area: columns, rows.
type PixelBox = (std::ops::Range<i32>, std::ops::Range<i32>);

/// The number of tick labels on each axis (plotters' default).
const MAX_LABELS: usize = 10;

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    stroke: Stroke,
) -> Result<PixelBox, String> {
    let err = |e: &dyn std::fmt::Debug| format!("plot: {e:?}");
    let (x0, x1) = range(p.series.iter().flat_map(|s| s.points.iter().map(|q| q.0)));
    let (y0, y1) = p.y_range.unwrap_or_else(|| {
        range(
            p.series
                .iter()
                .flat_map(|s| s.points.iter().map(|q| q.1))
                .chain(p.marks.iter().map(|m| m.0)),
        )
    });
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .x_label_area_size(32)
        .y_label_area_size(74)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| err(&e))?;
    let (dx, dy) = (
        label_decimals(x1 - x0, MAX_LABELS),
        label_decimals(y1 - y0, MAX_LABELS),
    );
    let x_fmt = |v: &f64| tick_label(*v, dx);
    let y_fmt = |v: &f64| tick_label(*v, dy);
    chart
        .configure_mesh()
        .x_labels(MAX_LABELS)
        .y_labels(MAX_LABELS)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .x_desc(p.x_label)
        .y_desc(p.y_label.as_str())
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| err(&e))?;
    // The polylines to stroke: clipped to the panel, and split into segments where needed.
    let lines = |points: &[(f64, f64)], width: u32| -> Vec<Vec<(f64, f64)>> {
        let runs = clip(points, (x0, x1), (y0, y1));
        if stroke == Stroke::Segments && width > 1 {
            runs.iter()
                .flat_map(|r| r.windows(2).map(<[_]>::to_vec))
                .collect()
        } else {
            runs
        }
    };
    for (v, label) in &p.marks {
        let style = RGBColor(120, 120, 120).stroke_width(1);
        let drawn = chart
            .draw_series(
                lines(&[(x0, *v), (x1, *v)], 1)
                    .into_iter()
                    .map(|l| PathElement::new(l, style)),
            )
            .map_err(|e| err(&e))?;
        if !label.is_empty() {
            drawn
                .label(label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], style));
        }
    }
    for (i, s) in p.series.iter().enumerate() {
        let style = COLORS[i % COLORS.len()].stroke_width(2);
        chart
            .draw_series(
                lines(&s.points, 2)
                    .into_iter()
                    .map(|l| PathElement::new(l, style)),
            )
            .map_err(|e| err(&e))?
            .label(s.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], style));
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
    Ok(chart.plotting_area().get_pixel_range())
}

fn draw_all<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    panels: &[Panel],
    stroke: Stroke,
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Debug| format!("plot: {e:?}");
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root
        .titled(title, ("sans-serif", 18))
        .map_err(|e| err(&e))?;
    let areas = root.split_evenly((panels.len(), 1));
    for (a, p) in areas.iter().zip(panels) {
        draw_panel(a, p, stroke)?;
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
        Stroke::Segments,
    )
    .map_err(|e| format!("{}: {e}", png.display()))?;
    draw_all(
        SVGBackend::new(&svg, (900, h)).into_drawing_area(),
        title,
        panels,
        Stroke::Polyline,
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
        y_range: None,
    };
    let tank = Panel {
        x_label: "t [s]",
        y_label: "tank energy T [J]".into(),
        series: vec![series(r, "T", col::T, col::TANK)],
        marks: vec![(s.tank.lower_limit, "T_l".into())],
        y_range: None,
    };
    figure(dir, "force_tank", &title, &[fe, tank])?;
    if s.environment.kind == "table" {
        let fe = Panel {
            x_label: "t [s]",
            y_label: "f_ext,z − f_d,z [N]".into(),
            series: vec![force_error(r, "force error")],
            marks: band(s),
            y_range: None,
        };
        let tank = Panel {
            x_label: "t [s]",
            y_label: "T [J]".into(),
            series: vec![series(r, "T", col::T, col::TANK)],
            marks: vec![],
            y_range: None,
        };
        let z = Panel {
            x_label: "t [s]",
            y_label: "z [m]".into(),
            series: vec![
                series(r, "end effector", col::T, col::X + 2),
                series(r, "set-point", col::T, col::SETPOINT + 2),
            ],
            marks: vec![(s.environment.height, "table".into())],
            y_range: None,
        };
        let xy = Panel {
            x_label: "x [m]",
            y_label: "y [m]".into(),
            series: vec![
                series(r, "end effector", col::X, col::X + 1),
                series(r, "set-point", col::SETPOINT, col::SETPOINT + 1),
            ],
            marks: vec![],
            y_range: None,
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
            y_range: None,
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
            y_range: None,
        };
        let x = Panel {
            x_label: "t [s]",
            y_label: "x [m]".into(),
            series: mine
                .iter()
                .map(|r| series(r, &label(r), col::T, col::X))
                .collect(),
            marks: vec![],
            y_range: None,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_never_print_negative_zero() {
        assert_eq!(tick_label(-1e-21, 1), "0.0");
        assert_eq!(tick_label(-0.0, 2), "0.00");
        assert_eq!(tick_label(-0.04, 1), "0.0");
        assert_eq!(tick_label(-0.06, 1), "-0.1");
        assert_eq!(tick_label(-2.0, 0), "-2");
        assert_eq!(tick_label(-0.00002, 5), "-0.00002");
    }

    #[test]
    fn tick_decimals_follow_the_finest_step() {
        // Steps 2 (0..16 N), 0.2 (a 2 J tank), 0.01 (z), 1e-5 (the y of a straight path).
        assert_eq!(label_decimals(16.0, MAX_LABELS), 0);
        assert_eq!(label_decimals(2.2, MAX_LABELS), 1);
        assert_eq!(label_decimals(0.09, MAX_LABELS), 2);
        assert_eq!(label_decimals(6.5e-5, MAX_LABELS), 5);
        assert_eq!(label_decimals(0.0, MAX_LABELS), 1);
        assert_eq!(label_decimals(f64::NAN, MAX_LABELS), 1);
    }

    #[test]
    fn clipping_cuts_lines_at_the_border_and_splits_them() {
        let b = (0.0, 1.0);
        // Inside: unchanged.
        let inside = [(0.1, 0.1), (0.5, 0.9), (0.9, 0.2)];
        assert_eq!(clip(&inside, b, b), vec![inside.to_vec()]);
        // Out through the top and back: two runs, each ending or starting on y = 1.
        let runs = clip(&[(0.0, 0.5), (0.2, 1.5), (0.4, 0.5)], b, b);
        let close = |got: &[(f64, f64)], want: &[(f64, f64)]| {
            got.len() == want.len()
                && got
                    .iter()
                    .zip(want)
                    .all(|(g, w)| (g.0 - w.0).abs() < 1e-12 && (g.1 - w.1).abs() < 1e-12)
        };
        assert_eq!(runs.len(), 2);
        assert!(close(&runs[0], &[(0.0, 0.5), (0.1, 1.0)]), "{runs:?}");
        assert!(close(&runs[1], &[(0.3, 1.0), (0.4, 0.5)]), "{runs:?}");
        // Through the box from below to above: one cut segment.
        let runs = clip(&[(0.5, -1.0), (0.5, 2.0)], b, b);
        assert_eq!(runs, vec![vec![(0.5, 0.0), (0.5, 1.0)]]);
        // Entirely outside: nothing.
        assert!(clip(&[(2.0, 2.0), (3.0, -1.0)], b, b).is_empty());
        assert!(clip(&[(0.5, 0.5)], b, b).is_empty());
    }

    /// Issue 5: the force error of contact-loss jumps by 10 N within one sample (5 ms) when
    /// the force loop closes. Stroked as one 2 px polyline, plotters filled it as a single
    /// polygon that left the jump out and drew a spike into the tank panel below (this test
    /// fails that way with `Stroke::Polyline` at some of these widths).
    #[test]
    fn regression_a_jump_is_drawn_in_its_panel_and_not_through_the_next() {
        register_font();
        let points: Vec<(f64, f64)> = (0..2240)
            .map(|k| {
                let t = k as f64 * 0.005;
                let e = if t < 2.7 {
                    -10.0
                } else if t < 3.0 {
                    -10.0 + 5.45 * ((t - 2.7) / 0.3).sqrt()
                } else if t < 7.4 {
                    5.46 * (-(t - 3.0) / 0.1).exp() - 2.5 * (1.0 - (-(t - 3.0) / 0.5).exp())
                } else {
                    -10.0
                };
                (t, e)
            })
            .collect();
        let force = Panel {
            x_label: "t [s]",
            y_label: "force error [N]".into(),
            series: vec![Series {
                label: "force error".into(),
                points,
            }],
            marks: vec![(0.2, "band".into()), (-0.2, String::new())],
            y_range: None,
        };
        let below = Panel {
            x_label: "t [s]",
            y_label: "T [J]".into(),
            series: vec![],
            marks: vec![(0.5, String::new())],
            y_range: Some((0.0, 1.0)),
        };
        // The layout of `phases` (a title, four panels of 230 px) at several widths: whether
        // plotters' polygon spikes depends on where the points fall on the pixel grid.
        for w in (860..=940).step_by(4) {
            let h = 4 * 230 + 40;
            let mut buf = vec![0u8; (w * h * 3) as usize];
            let plot = {
                let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
                root.fill(&WHITE).unwrap();
                let root = root.titled("contact-loss", ("sans-serif", 18)).unwrap();
                let areas = root.split_evenly((4, 1));
                let plot = draw_panel(&areas[0], &force, Stroke::Segments).unwrap();
                for a in &areas[1..] {
                    draw_panel(a, &below, Stroke::Segments).unwrap();
                }
                root.present().unwrap();
                plot
            };
            let blue = |x: u32, y: u32| {
                let i = ((y * w + x) * 3) as usize;
                buf[i..i + 3] == [COLORS[0].0, COLORS[0].1, COLORS[0].2]
            };
            // The plotting area grown by the half-width of the line.
            let (cols, rows) = (
                plot.0.start - 1..plot.0.end + 1,
                plot.1.start - 1..plot.1.end + 1,
            );
            let outside = (0..h)
                .flat_map(|y| (0..w).map(move |x| (x, y)))
                .filter(|&(x, y)| {
                    blue(x, y) && !(cols.contains(&(x as i32)) && rows.contains(&(y as i32)))
                })
                .count();
            assert_eq!(
                outside, 0,
                "width {w}: force error pixels outside its plotting area"
            );
            // The jump is drawn: some column holds line pixels over most of the -4.5..5.5 N
            // jump (more than a third of the plot's height).
            let longest = (0..w)
                .map(|x| (0..h).filter(|&y| blue(x, y)).count())
                .max()
                .unwrap();
            assert!(
                3 * longest > rows.len(),
                "width {w}: longest vertical run {longest} px"
            );
        }
    }
}
