//! Plots, PNG (at twice the SVG's size, 1800 px wide) and SVG, with the embedded DejaVu Sans
//! font (no system fonts needed): Fig. 7 style (force error and tank energy over time), the
//! combined Fig. 7 (a)/(b)/(c) under both tank readings, Fig. 9/10 style (force error, tank
//! energy, height, x-y path, with the phases as bands), the release figure (the graded
//! release against eq. (15)'s hard switch) and, for a comparison matrix, one figure per
//! situation with the controllers overlaid.
//!
//! The rules every panel follows (unit-tested below): ticks at a "nice" step (1, 2 or 5 ×
//! 10^k) with the decimals that step needs, so that no two labels read alike; a constant or
//! nearly constant series (spread below 10⁻⁴ of its magnitude) gets a range of one unit of its
//! leading digit on each side instead of a degenerate axis; x-y panels keep equal scales;
//! legends sit in a strip beside the plot, never over data; limits (`T_l`, `T^u`) are dashed
//! lines and the ±2 % regulation band a shaded strip, all named in the legend; axis labels are
//! typeset with subscripts and units.

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::runner::RunOutput;
use crate::runner::record::{self, name};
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
    /// Dashed (a second reading, a variant) rather than solid.
    dashed: bool,
}

/// A horizontal limit line (`T_l`, `T^u`, a surface height), dashed, named in the legend.
struct Mark {
    value: f64,
    label: String,
    color: RGBColor,
}

/// Marks far above what the lines reach (more than twice their largest value, like
/// `T^u = 2000 J` over a tank that holds 25 J) leave the range, and say so in the legend:
/// they would squash the data into a flat line.
fn fit_marks(marks: &mut [Mark], series: &[Series]) {
    let top = series
        .iter()
        .flat_map(|s| s.points.iter().map(|q| q.1))
        .filter(|v| v.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    if !top.is_finite() || top <= 0.0 {
        return;
    }
    for m in marks.iter_mut() {
        if m.value > 2.0 * top && !m.label.is_empty() {
            m.label.push_str(" (above the plot)");
            m.value = f64::NAN;
        }
    }
}

/// A shaded horizontal strip (the ±2 % regulation band), named in the legend.
struct Band {
    lo: f64,
    hi: f64,
    label: String,
}

/// A phase: a vertical span with its name written at the top of the plot.
struct PhaseBand {
    start: f64,
    end: f64,
    name: String,
}

/// One panel: axis labels and what it draws.
struct Panel {
    /// The x-axis label (rich text, see [`rich`]).
    x_label: &'static str,
    /// The y-axis label (rich text: `_{…}` is a subscript), written above the plot.
    y_label: String,
    series: Vec<Series>,
    marks: Vec<Mark>,
    bands: Vec<Band>,
    phases: Vec<PhaseBand>,
    /// Keep one unit on x as long as one unit on y (x-y paths).
    equal_scales: bool,
    /// A fixed y-range (else the range of lines, marks and bands, see [`Axis::fit`]).
    y_range: Option<(f64, f64)>,
}

impl Panel {
    fn new(x_label: &'static str, y_label: &str) -> Self {
        Self {
            x_label,
            y_label: y_label.to_owned(),
            series: Vec::new(),
            marks: Vec::new(),
            bands: Vec::new(),
            phases: Vec::new(),
            equal_scales: false,
            y_range: None,
        }
    }
}

const COLORS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];
/// `T_l`, a lower limit.
const LOWER: RGBColor = RGBColor(230, 120, 0);
/// `T^u`, an upper limit.
const UPPER: RGBColor = RGBColor(90, 90, 90);
/// The regulation band.
const BAND: RGBColor = RGBColor(150, 210, 150);

/// An axis: its range, its ticks and the decimals their step needs.
#[derive(Clone, Debug, PartialEq)]
struct Axis {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
    decimals: usize,
}

/// The smallest step `m × 10^k` (`m` ∈ {1, 2, 5}) that puts at most `max_ticks` ticks on a
/// span of `span`.
fn nice_step(span: f64, max_ticks: usize) -> f64 {
    let least = span / (max_ticks.max(2) - 1) as f64;
    let decade = 10f64.powf(least.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * decade)
        .find(|s| *s >= least * (1.0 - 1e-9))
        .unwrap_or(10.0 * decade)
}

/// The decimals a step `m × 10^k` needs: `max(0, −k)`.
fn step_decimals(step: f64) -> usize {
    (-(step.log10() + 1e-9).floor()).clamp(0.0, 12.0) as usize
}

impl Axis {
    /// The axis over `[lo, hi]` exactly, with ticks at the nice step for `max_ticks`.
    fn over(lo: f64, hi: f64, max_ticks: usize) -> Self {
        let step = nice_step(hi - lo, max_ticks);
        let decimals = step_decimals(step);
        let first = (lo / step - 1e-9).ceil() as i64;
        let last = (hi / step + 1e-9).floor() as i64;
        let scale = 10f64.powi(decimals as i32);
        let ticks = (first..=last)
            .map(|k| (k as f64 * step * scale).round() / scale)
            .collect();
        Self {
            lo,
            hi,
            ticks,
            decimals,
        }
    }

    /// The axis for `values`: their range padded by 5 %; a constant or nearly constant
    /// series (spread `≤ 10⁻⁴` of its magnitude) gets `mid ± 10^⌊log₁₀|mid|⌋` (`± 1` at 0);
    /// no finite value gives `[−1, 1]`.
    fn fit(values: impl Iterator<Item = f64>, max_ticks: usize) -> Self {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in values.filter(|v| v.is_finite()) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        if !lo.is_finite() {
            return Self::over(-1.0, 1.0, max_ticks);
        }
        let magnitude = lo.abs().max(hi.abs());
        if hi - lo <= 1e-4 * magnitude || hi == lo {
            let mid = 0.5 * (lo + hi);
            let unit = if mid.abs() > 0.0 {
                10f64.powf(mid.abs().log10().floor())
            } else {
                1.0
            };
            return Self::over(mid - unit, mid + unit, max_ticks);
        }
        let pad = 0.05 * (hi - lo);
        Self::over(lo - pad, hi + pad, max_ticks)
    }

    /// The tick labels.
    #[cfg(test)]
    fn labels(&self) -> Vec<String> {
        self.ticks
            .iter()
            .map(|v| tick_label(*v, self.decimals))
            .collect()
    }
}

/// An [`Axis`] as a plotters coordinate whose key points are exactly its ticks.
struct Ticked {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
}

impl From<&Axis> for Ticked {
    fn from(a: &Axis) -> Self {
        Self {
            lo: a.lo,
            hi: a.hi,
            ticks: a.ticks.clone(),
        }
    }
}

impl plotters::coord::ranged1d::Ranged for Ticked {
    type FormatOption = plotters::coord::ranged1d::DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let span = self.hi - self.lo;
        if span == 0.0 || !span.is_finite() {
            return (limit.0 + limit.1) / 2;
        }
        let t = ((v - self.lo) / span).clamp(-10.0, 11.0);
        limit.0 + (f64::from(limit.1 - limit.0) * t + 1e-3).floor() as i32
    }

    fn key_points<H: plotters::coord::ranged1d::KeyPointHint>(&self, _hint: H) -> Vec<f64> {
        self.ticks.clone()
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// Widen `a` or `b` about its middle so that both have the same units per pixel on plots of
/// `wa` and `wb` pixels (equal scales), then re-tick.
fn equalise(a: &Axis, b: &Axis, wa: f64, wb: f64, max_ticks: usize) -> (Axis, Axis) {
    let (ua, ub) = ((a.hi - a.lo) / wa, (b.hi - b.lo) / wb);
    let widen = |x: &Axis, w: f64, u: f64| {
        let mid = 0.5 * (x.lo + x.hi);
        Axis::over(mid - 0.5 * u * w, mid + 0.5 * u * w, max_ticks)
    };
    if ua > ub {
        (a.clone(), widen(b, wb, ua))
    } else {
        (widen(a, wa, ub), b.clone())
    }
}

/// Where a piece of rich text sits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Place {
    /// On the baseline.
    Normal,
    /// Subscript (`_{…}`).
    Sub,
    /// Superscript (`^{…}`).
    Sup,
}

/// Rich text: `_{…}` is a subscript, `^{…}` a superscript; everything else is set as is.
fn rich(text: &str) -> Vec<(String, Place)> {
    let mut out = Vec::new();
    let mut rest = text;
    loop {
        let next = [("_{", Place::Sub), ("^{", Place::Sup)]
            .iter()
            .filter_map(|(m, p)| rest.find(m).map(|i| (i, *p)))
            .min_by_key(|(i, _)| *i);
        let Some((i, place)) = next else { break };
        if i > 0 {
            out.push((rest[..i].to_owned(), Place::Normal));
        }
        let after = &rest[i + 2..];
        let j = after.find('}').unwrap_or(after.len());
        out.push((after[..j].to_owned(), place));
        rest = after.get(j + 1..).unwrap_or("");
    }
    if !rest.is_empty() {
        out.push((rest.to_owned(), Place::Normal));
    }
    out
}

/// The width of rich `text` at `size` px, as `area` would set it.
fn rich_width<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, text: &str, size: f64) -> i32 {
    rich(text)
        .iter()
        .map(|(seg, place)| {
            let fs = if *place == Place::Normal {
                size
            } else {
                size * 0.72
            };
            area.estimate_text_size(seg, &("sans-serif", fs).into_text_style(area))
                .map_or(0, |(w, _)| w as i32)
        })
        .sum()
}

/// Draw rich `text` with its baseline-top at `(x, y)` (pixels of `area`), `size` px.
fn draw_rich<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    (x, y): (i32, i32),
    size: f64,
    color: &RGBColor,
) -> Result<i32, String> {
    let err = |e: &dyn std::fmt::Debug| format!("plot: {e:?}");
    let mut x = x;
    for (seg, place) in rich(text) {
        let (fs, dy) = match place {
            Place::Normal => (size, 0),
            Place::Sub => (size * 0.72, (size * 0.42) as i32),
            Place::Sup => (size * 0.72, -((size * 0.12) as i32)),
        };
        let font = ("sans-serif", fs).into_font().color(color);
        area.draw(&Text::new(seg.clone(), (x, y + dy), font.clone()))
            .map_err(|e| err(&e))?;
        let (w, _) = area.estimate_text_size(&seg, &font).map_err(|e| err(&e))?;
        x += w as i32;
    }
    Ok(x)
}

/// The drawing scale: 1 for SVG, 2 for PNG.
#[derive(Clone, Copy, Debug)]
struct Scale(f64);

impl Scale {
    fn px(self, v: f64) -> i32 {
        (v * self.0).round() as i32
    }
    fn pxu(self, v: f64) -> u32 {
        (v * self.0).round().max(1.0) as u32
    }
}

/// What a legend entry looks like.
#[derive(Clone)]
enum Key {
    Line(RGBColor, bool),
    Fill(RGBColor),
}

fn legend_entries(p: &Panel) -> Vec<(String, Key)> {
    let mut v: Vec<(String, Key)> = p
        .series
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.label.is_empty())
        .map(|(i, s)| {
            (
                s.label.clone(),
                Key::Line(COLORS[i % COLORS.len()], s.dashed),
            )
        })
        .collect();
    v.extend(
        p.marks
            .iter()
            .filter(|m| !m.label.is_empty())
            .map(|m| (m.label.clone(), Key::Line(m.color, true))),
    );
    v.extend(
        p.bands
            .iter()
            .filter(|b| !b.label.is_empty())
            .map(|b| (b.label.clone(), Key::Fill(BAND))),
    );
    v
}

/// Draw the legend `entries` in `area` (a strip beside the plot), from its top.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, Key)],
    top: i32,
    sc: Scale,
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Debug| format!("plot: {e:?}");
    let fs = 14.0 * sc.0;
    for (i, (label, key)) in entries.iter().enumerate() {
        let y = top + i as i32 * sc.px(22.0);
        let (x0, x1) = (sc.px(6.0), sc.px(30.0));
        let mid = y + sc.px(8.0);
        match key {
            Key::Line(c, dashed) => {
                let style = c.stroke_width(sc.pxu(2.0));
                if *dashed {
                    for k in 0..3 {
                        let a = x0 + k * sc.px(9.0);
                        area.draw(&PathElement::new(
                            vec![(a, mid), (a + sc.px(5.0), mid)],
                            style,
                        ))
                        .map_err(|e| err(&e))?;
                    }
                } else {
                    area.draw(&PathElement::new(vec![(x0, mid), (x1, mid)], style))
                        .map_err(|e| err(&e))?;
                }
            }
            Key::Fill(c) => {
                area.draw(&Rectangle::new(
                    [(x0, mid - sc.px(5.0)), (x1, mid + sc.px(5.0))],
                    c.filled(),
                ))
                .map_err(|e| err(&e))?;
            }
        }
        draw_rich(area, label, (x1 + sc.px(6.0), y), fs, &BLACK)?;
    }
    Ok(())
}

/// The number of ticks per axis at most.
const MAX_TICKS: usize = 8;

/// Space above the plot for the y label and below for the x label and ticks (1x pixels).
const TOP: f64 = 30.0;
const BOTTOM: f64 = 44.0;
const LEFT: f64 = 78.0;
const RIGHT: f64 = 14.0;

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

/// Draw panel `p` in `area`; with `legend_width` (1x pixels) its legend goes in a strip of
/// that width on the right.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    stroke: Stroke,
    sc: Scale,
    legend_width: Option<f64>,
) -> Result<PixelBox, String> {
    let err = |e: &dyn std::fmt::Debug| format!("plot: {e:?}");
    let (w, h) = area.dim_in_pixel();
    let (plot_area, legend_area) = match legend_width {
        Some(lw) => {
            let (a, b) = area.split_horizontally(w.saturating_sub(sc.pxu(lw)));
            (a, Some(b))
        }
        None => (area.clone(), None),
    };
    let xs = || p.series.iter().flat_map(|s| s.points.iter().map(|q| q.0));
    let mut xa = if p.equal_scales {
        Axis::fit(xs(), MAX_TICKS)
    } else {
        // Time axes span the run exactly.
        let (lo, hi) = xs()
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        if lo.is_finite() && hi > lo {
            Axis::over(lo, hi, MAX_TICKS + 3)
        } else {
            Axis::fit(xs(), MAX_TICKS)
        }
    };
    let mut ya = match p.y_range {
        Some((lo, hi)) => Axis::over(lo, hi, MAX_TICKS),
        None => Axis::fit(
            p.series
                .iter()
                .flat_map(|s| s.points.iter().map(|q| q.1))
                .chain(p.marks.iter().map(|m| m.value))
                .chain(p.bands.iter().flat_map(|b| [b.lo, b.hi])),
            MAX_TICKS,
        ),
    };
    if p.equal_scales {
        let pw = f64::from(plot_area.dim_in_pixel().0) - (LEFT + RIGHT) * sc.0;
        let ph = f64::from(h) - (TOP + BOTTOM) * sc.0;
        (xa, ya) = equalise(&xa, &ya, pw.max(1.0), ph.max(1.0), MAX_TICKS);
    }
    let mut chart = ChartBuilder::on(&plot_area)
        .margin_top(sc.pxu(TOP))
        .margin_right(sc.pxu(RIGHT))
        .margin_left(sc.pxu(4.0))
        .margin_bottom(sc.pxu(4.0))
        .x_label_area_size(sc.pxu(BOTTOM - 4.0))
        .y_label_area_size(sc.pxu(LEFT - 4.0))
        .build_cartesian_2d(Ticked::from(&xa), Ticked::from(&ya))
        .map_err(|e| err(&e))?;
    let (dx, dy) = (xa.decimals, ya.decimals);
    let x_fmt = |v: &f64| tick_label(*v, dx);
    let y_fmt = |v: &f64| tick_label(*v, dy);
    chart
        .configure_mesh()
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .x_desc(p.x_label)
        .label_style(("sans-serif", 15.0 * sc.0))
        .axis_desc_style(("sans-serif", 16.0 * sc.0))
        .bold_line_style(RGBColor(228, 228, 228).stroke_width(sc.pxu(1.0)))
        .light_line_style(TRANSPARENT)
        .axis_style(RGBColor(60, 60, 60).stroke_width(sc.pxu(1.0)))
        .draw()
        .map_err(|e| err(&e))?;
    let (x0, x1, y0, y1) = (xa.lo, xa.hi, ya.lo, ya.hi);
    // Phases: alternate light bands, each named at the top of the plot.
    for (i, ph) in p.phases.iter().enumerate() {
        let (a, b) = (ph.start.max(x0), ph.end.min(x1));
        if b <= a {
            continue;
        }
        let shade = if i % 2 == 0 {
            RGBColor(244, 244, 250)
        } else {
            RGBColor(232, 234, 244)
        };
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(a, y0), (b, y1)],
                shade.filled(),
            )))
            .map_err(|e| err(&e))?;
        let style = ("sans-serif", 14.0 * sc.0)
            .into_font()
            .color(&RGBColor(70, 70, 110))
            .pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Top,
            ));
        chart
            .draw_series(std::iter::once(Text::new(
                ph.name.clone(),
                (0.5 * (a + b), y1 - 0.02 * (y1 - y0)),
                style,
            )))
            .map_err(|e| err(&e))?;
    }
    for b in &p.bands {
        let (lo, hi) = (b.lo.max(y0), b.hi.min(y1));
        if hi > lo {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x0, lo), (x1, hi)],
                    BAND.filled(),
                )))
                .map_err(|e| err(&e))?;
        }
    }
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
    let dashes = |points: &[(f64, f64)]| -> Vec<Vec<(f64, f64)>> {
        // 60 dashes over the x-range, each 60 % of its period, along the polyline's x.
        let period = (x1 - x0) / 60.0;
        let mut out = Vec::new();
        for run in clip(points, (x0, x1), (y0, y1)) {
            let mut dash = Vec::new();
            for q in run {
                let on = ((q.0 - x0) / period).fract() < 0.6;
                if on {
                    dash.push(q);
                } else if !dash.is_empty() {
                    out.push(std::mem::take(&mut dash));
                }
            }
            if !dash.is_empty() {
                out.push(dash);
            }
        }
        out.into_iter().filter(|d| d.len() > 1).collect()
    };
    let dense = |a: f64, b: f64, v: f64| -> Vec<(f64, f64)> {
        (0..=600)
            .map(|k| (a + (b - a) * f64::from(k) / 600.0, v))
            .collect()
    };
    for m in p.marks.iter().filter(|m| m.value.is_finite()) {
        let style = m.color.stroke_width(sc.pxu(2.0));
        chart
            .draw_series(
                dashes(&dense(x0, x1, m.value))
                    .into_iter()
                    .map(|l| PathElement::new(l, style)),
            )
            .map_err(|e| err(&e))?;
    }
    for (i, s) in p.series.iter().enumerate() {
        let width = sc.pxu(if s.dashed { 1.6 } else { 2.0 });
        let style = COLORS[i % COLORS.len()].stroke_width(width);
        let runs = if s.dashed {
            dashes(&s.points)
        } else {
            lines(&s.points, width)
        };
        chart
            .draw_series(runs.into_iter().map(|l| PathElement::new(l, style)))
            .map_err(|e| err(&e))?;
    }
    let (cols, rows) = chart.plotting_area().get_pixel_range();
    // The y label, typeset, above the plot's top-left corner.
    let base = plot_area.get_base_pixel();
    draw_rich(
        &plot_area,
        &p.y_label,
        (cols.start - base.0, rows.start - base.1 - sc.px(TOP - 6.0)),
        16.0 * sc.0,
        &BLACK,
    )?;
    if let Some(la) = legend_area {
        draw_legend(&la, &legend_entries(p), rows.start - base.1, sc)?;
    }
    Ok((cols, rows))
}

/// How a figure's panels are laid out.
#[derive(Clone, Copy, Debug)]
enum Layout {
    /// Stacked, each with its legend in a strip on the right.
    Column,
    /// `cols` columns filled row by row, one legend (the first panel's) in a row at the
    /// bottom; `col_titles` over the columns.
    Grid {
        cols: usize,
        col_titles: &'static [&'static str],
    },
}

/// 1x widths and heights.
const WIDTH: u32 = 900;
const GRID_WIDTH: u32 = 1100;
const PANEL_H: u32 = 240;
const TITLE_H: u32 = 44;
const LEGEND_W: f64 = 215.0;

fn size(panels: usize, layout: Layout) -> (u32, u32) {
    match layout {
        Layout::Column => (WIDTH, PANEL_H * panels as u32 + TITLE_H),
        Layout::Grid { cols, .. } => {
            let rows = panels.div_ceil(cols.max(1)) as u32;
            (GRID_WIDTH, PANEL_H * rows + TITLE_H + 30 + 40)
        }
    }
}

fn draw_all<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    panels: &[Panel],
    stroke: Stroke,
    sc: Scale,
    layout: Layout,
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Debug| format!("plot: {e:?}");
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (w, _) = root.dim_in_pixel();
    let (head, body) = root.split_vertically(sc.pxu(f64::from(TITLE_H)));
    // The title, shrunk to fit the width if it must.
    let mut fs = 19.0 * sc.0;
    let fit = 0.96 * f64::from(w);
    let tw = f64::from(rich_width(&head, title, fs));
    if tw > fit {
        fs *= fit / tw;
    }
    let tw = rich_width(&head, title, fs);
    draw_rich(
        &head,
        title,
        ((w as i32 - tw).max(0) / 2, sc.px(12.0)),
        fs,
        &BLACK,
    )?;
    match layout {
        Layout::Column => {
            let areas = body.split_evenly((panels.len(), 1));
            for (a, p) in areas.iter().zip(panels) {
                draw_panel(a, p, stroke, sc, Some(LEGEND_W))?;
            }
        }
        Layout::Grid { cols, col_titles } => {
            let (_, bh) = body.dim_in_pixel();
            let (heads, rest) = body.split_vertically(sc.pxu(30.0));
            let (grid, legend) = rest.split_vertically(bh - sc.pxu(30.0) - sc.pxu(40.0));
            let hs = heads.split_evenly((1, cols));
            for (a, t) in hs.iter().zip(col_titles) {
                let (aw, _) = a.dim_in_pixel();
                let tw = a
                    .estimate_text_size(t, &("sans-serif", 17.0 * sc.0).into_text_style(a))
                    .map_err(|e| err(&e))?
                    .0 as i32;
                draw_rich(
                    a,
                    t,
                    ((aw as i32 - tw) / 2, sc.px(4.0)),
                    17.0 * sc.0,
                    &BLACK,
                )?;
            }
            let rows = panels.len().div_ceil(cols.max(1));
            let areas = grid.split_evenly((rows, cols));
            for (a, p) in areas.iter().zip(panels) {
                draw_panel(a, p, stroke, sc, None)?;
            }
            // One legend for all: the entries of every panel, each named once, in a row.
            let mut entries: Vec<(String, Key)> = Vec::new();
            for p in panels {
                for e in legend_entries(p) {
                    if !entries.iter().any(|(l, _)| *l == e.0) {
                        entries.push(e);
                    }
                }
            }
            // Flowed left to right by their measured widths.
            let (lw, _) = legend.dim_in_pixel();
            let mut x = sc.px(10.0);
            let mut widths = Vec::new();
            for (label, _) in &entries {
                widths.push(rich_width(&legend, label, 14.0 * sc.0) + sc.px(56.0));
            }
            let total: i32 = widths.iter().sum();
            x = x.max((lw as i32 - total) / 2);
            for (e, w) in entries.into_iter().zip(widths) {
                let slot = legend
                    .clone()
                    .shrink((x, 0), (w.max(1) as u32, sc.pxu(40.0)));
                draw_legend(&slot, &[e], sc.px(8.0), sc)?;
                x += w;
            }
        }
    }
    root.present().map_err(|e| err(&e))
}

/// Writes `stem.png` (2x) and `stem.svg` (1x) in `dir`.
fn figure(
    dir: &Path,
    stem: &str,
    title: &str,
    panels: &[Panel],
    layout: Layout,
) -> Result<(), String> {
    register_font();
    let (w, h) = size(panels.len(), layout);
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    draw_all(
        BitMapBackend::new(&png, (2 * w, 2 * h)).into_drawing_area(),
        title,
        panels,
        Stroke::Segments,
        Scale(2.0),
        layout,
    )
    .map_err(|e| format!("{}: {e}", png.display()))?;
    draw_all(
        SVGBackend::new(&svg, (w, h)).into_drawing_area(),
        title,
        panels,
        Stroke::Polyline,
        Scale(1.0),
        layout,
    )
    .map_err(|e| format!("{}: {e}", svg.display()))
}

/// The series `(x, y)` of `r`, the two columns picked from its layout by `cols`.
fn series(r: &RunOutput, label: &str, cols: impl Fn(&record::Layout) -> (usize, usize)) -> Series {
    let (x, y) = cols(r.recording.layout());
    Series {
        label: label.to_owned(),
        points: r
            .recording
            .rows()
            .filter(|row| row[x].is_finite() && row[y].is_finite())
            .map(|row| (row[x], row[y]))
            .collect(),
        dashed: false,
    }
}

fn force_error(r: &RunOutput, label: &str) -> Series {
    series(r, label, |c| (c.t, c.f_err + 2))
}

/// The ±2 % `|f_d|` band of the regulation criterion, for a desired force of `f_d` \[N\].
fn band_of(f_d: f64) -> Band {
    let f = f_d.abs() * crate::runner::metrics::REGULATION_BAND;
    Band {
        lo: -f,
        hi: f,
        label: format!("±2 % |f_{{d}}| = ±{}", tick_label(f, 2)) + " N",
    }
}

/// `T_l` and `T^u` as dashed lines.
fn tank_limits(lower: f64, upper: f64, suffix: &str) -> Vec<Mark> {
    vec![
        Mark {
            value: lower,
            label: format!("T_{{l}} = {} J{suffix}", short(lower)),
            color: LOWER,
        },
        Mark {
            value: upper,
            label: format!("T^{{u}} = {} J{suffix}", short(upper)),
            color: UPPER,
        },
    ]
}

/// A number as short as it reads: `0.001`, `4.232`, `20`.
fn short(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() || s == "-" {
        "0".into()
    } else {
        s.to_owned()
    }
}

/// The figure's label from the scenario description (`Fig. 7(b)`, `Fig. 9`, `Table II`), or
/// the scenario's name.
fn figure_label(s: &ScenarioFile) -> String {
    match s.description.split_once(':') {
        Some((head, _))
            if (head.starts_with("Fig.") || head.starts_with("Table")) && head.len() < 24 =>
        {
            head.to_owned()
        }
        _ => s.name.clone(),
    }
}

const Y_FORCE: &str = "f_{z} = f_{ext,z} − f_{d,z} [N]";
const Y_TANK: &str = "tank energy T [J]";

/// The phases of a run as bands.
fn phase_bands(r: &RunOutput) -> Vec<PhaseBand> {
    r.metrics
        .phases
        .iter()
        .map(|p| PhaseBand {
            start: p.start_s,
            end: p.end_s,
            name: p.name.clone(),
        })
        .collect()
}

/// The plots of one run: `force_tank` (Fig. 7 style) and, on a table, `phases` (Fig. 9/10
/// style: force error, tank energy, z, x-y, with the phases as named bands).
///
/// # Errors
/// A message naming the file.
pub fn write_run(dir: &Path, r: &RunOutput, s: &ScenarioFile) -> Result<(), String> {
    let m = &r.metrics;
    let verdict = match m.regulated {
        Some(true) => "regulated".to_owned(),
        Some(false) => format!("not regulated ({} N)", signed(m.final_force_error_n)),
        None => format!("final f_{{z}} error {} N", signed(m.final_force_error_n)),
    };
    let tank_words = m.tank.as_ref().map_or(String::new(), |t| {
        format!(
            ", T_{{l}} = {} J, T(0) = {} J, {}",
            short(t.lower_limit_j),
            short(t.initial_j),
            reading_words(&t.detach)
        )
    });
    let controller = if m.controller == "unified" {
        String::new()
    } else {
        format!(" ({})", m.controller)
    };
    let title = format!(
        "{}, {}{controller}{tank_words}: {verdict}",
        figure_label(s),
        r.name,
    );
    let f_d = s.task.desired_force[2];
    let mut fe = Panel::new("t [s]", Y_FORCE);
    fe.series.push(force_error(r, "force error"));
    fe.bands.push(band_of(f_d));
    let mut tank = Panel::new("t [s]", Y_TANK);
    tank.series.push(series(r, "T", |c| (c.t, c.tank)));
    if let Some(t) = &m.tank {
        tank.marks = tank_limits(t.lower_limit_j, t.upper_limit_j, "");
        fit_marks(&mut tank.marks, &tank.series);
    }
    figure(dir, "force_tank", &title, &[fe, tank], Layout::Column)?;
    if s.environment.kind == "table" {
        let phases = phase_bands(r);
        let mut fe = Panel::new("t [s]", Y_FORCE);
        fe.series.push(force_error(r, "force error"));
        fe.bands.push(band_of(f_d));
        fe.phases = phases;
        let mut tank = Panel::new("t [s]", Y_TANK);
        tank.series.push(series(r, "T", |c| (c.t, c.tank)));
        if let Some(t) = &m.tank {
            tank.marks = tank_limits(t.lower_limit_j, t.upper_limit_j, "");
            fit_marks(&mut tank.marks, &tank.series);
        }
        tank.phases = phase_bands(r);
        let mut z = Panel::new("t [s]", "height z [m]");
        z.series.push(series(r, "end effector", |c| (c.t, c.x + 2)));
        z.series
            .push(series(r, "set-point", |c| (c.t, c.setpoint + 2)));
        z.marks.push(Mark {
            value: s.environment.height,
            label: format!("table top z = {} m", short(s.environment.height)),
            color: UPPER,
        });
        z.phases = phase_bands(r);
        let mut xy = Panel::new("x [m]", "y [m] (path seen from above, equal scales)");
        xy.series
            .push(series(r, "end effector", |c| (c.x, c.x + 1)));
        xy.series
            .push(series(r, "set-point", |c| (c.setpoint, c.setpoint + 1)));
        xy.equal_scales = true;
        let title = format!(
            "{} — {}: force error, tank, height and path by phase",
            figure_label(s),
            r.name
        );
        figure(dir, "phases", &title, &[fe, tank, z, xy], Layout::Column)?;
    }
    Ok(())
}

fn signed(v: f64) -> String {
    if v.is_finite() {
        format!("{v:+.2}")
    } else {
        "n/a".into()
    }
}

fn reading_words(detach: &str) -> &'static str {
    if detach == "paper-fig4" {
        "detach reading"
    } else {
        "eq. (12) reading"
    }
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
        let mut fe = Panel::new("t [s]", Y_FORCE);
        fe.series = mine.iter().map(|r| force_error(r, &label(r))).collect();
        fe.bands.push(band_of(s.task.desired_force[2]));
        let mut z = Panel::new("t [s]", "height z [m]");
        z.series = mine
            .iter()
            .map(|r| series(r, &label(r), |c| (c.t, c.x + 2)))
            .collect();
        if sit.environment.kind != "free" {
            z.marks.push(Mark {
                value: sit.environment.height,
                label: format!("surface z = {} m", short(sit.environment.height)),
                color: UPPER,
            });
        }
        let mut x = Panel::new("t [s]", "x [m]");
        x.series = mine
            .iter()
            .map(|r| series(r, &label(r), |c| (c.t, c.x)))
            .collect();
        let what = if sit.description.is_empty() {
            sit.name.clone()
        } else {
            let d = sit.description.split(';').next().unwrap_or("").trim();
            format!("{}: {d}", sit.name)
        };
        figure(
            dir,
            &sit.name,
            &format!("Table II — {what}"),
            &[fe, z, x],
            Layout::Column,
        )?;
    }
    Ok(())
}

/// A recorded run read back from `dir/timeseries.csv` and `dir/summary.json`; its columns
/// are found by name.
struct Recorded {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
    summary: serde_json::Value,
}

impl Recorded {
    fn read(dir: &Path) -> Option<Self> {
        let mut rd = ::csv::Reader::from_path(dir.join("timeseries.csv")).ok()?;
        let header: Vec<String> = rd.headers().ok()?.iter().map(str::to_owned).collect();
        // The columns the figures read must be there (an older layout is skipped).
        for n in [name::T, name::TANK, name::ALPHA, name::F_ERR_Z, name::F_D_Z] {
            header.iter().position(|h| h == n)?;
        }
        let rows = rd
            .records()
            .map(|r| {
                r.ok()
                    .map(|r| r.iter().map(|v| v.parse().unwrap_or(f64::NAN)).collect())
            })
            .collect::<Option<Vec<Vec<f64>>>>()?;
        let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
        Some(Self {
            header,
            rows,
            summary: serde_json::from_str(&text).ok()?,
        })
    }

    /// The index of the column `n` (checked present by [`Self::read`]).
    fn col(&self, n: &str) -> usize {
        self.header.iter().position(|h| h == n).unwrap_or(0)
    }

    fn series(&self, label: &str, y: &str, dashed: bool) -> Series {
        let (t, y) = (self.col(name::T), self.col(y));
        Series {
            label: label.to_owned(),
            points: self
                .rows
                .iter()
                .filter(|r| r[t].is_finite() && r[y].is_finite())
                .map(|r| (r[t], r[y]))
                .collect(),
            dashed,
        }
    }

    fn tank(&self, key: &str) -> f64 {
        self.summary["tank"][key].as_f64().unwrap_or(f64::NAN)
    }

    fn desired_force(&self) -> f64 {
        let f = self.col(name::F_D_Z);
        self.rows.last().map_or(f64::NAN, |r| r[f])
    }
}

/// The figures that compare runs of several scenarios, from what `out/` holds: `fig7` (the
/// paper's Fig. 7 (a)/(b)/(c), force error above and tank energy below, under the detach
/// reading and, dashed, under eq. (12)) and `release` (paper-sim-c from rest in contact: the
/// graded release against eq. (15)'s hard switch). A figure whose runs are not in `out/` is
/// skipped.
///
/// # Errors
/// A message naming the file that could not be written.
pub fn write_paper_figures(out: &Path) -> Result<(), String> {
    let panels = ["a", "b", "c"].map(|k| {
        let dir = out.join(format!("paper-sim-{k}"));
        Some((Recorded::read(&dir)?, Recorded::read(&dir.join("eq12"))?))
    });
    if panels.iter().all(Option::is_some) {
        let mut top = Vec::new();
        let mut bottom = Vec::new();
        for (detach, eq12) in panels.into_iter().flatten() {
            let mut fe = Panel::new("t [s]", Y_FORCE);
            fe.series.push(detach.series(
                "detach reading (Sec. III-D, Fig. 4)",
                name::F_ERR_Z,
                false,
            ));
            fe.series
                .push(eq12.series("eq. (12) as printed", name::F_ERR_Z, true));
            fe.bands.push(band_of(detach.desired_force()));
            top.push(fe);
            let mut t = Panel::new("t [s]", Y_TANK);
            t.series
                .push(detach.series("detach reading (Sec. III-D, Fig. 4)", name::TANK, false));
            t.series
                .push(eq12.series("eq. (12) as printed", name::TANK, true));
            let (l, l12, u) = (
                detach.tank("lower_limit_j"),
                eq12.tank("lower_limit_j"),
                detach.tank("upper_limit_j"),
            );
            t.marks.push(Mark {
                value: l,
                label: "T_{l} (detach reading)".into(),
                color: LOWER,
            });
            if (l12 - l).abs() > 1e-12 {
                t.marks.push(Mark {
                    value: l12,
                    label: "T_{l} (eq. (12) variant)".into(),
                    color: COLORS[3],
                });
            }
            t.marks.push(Mark {
                value: u,
                label: "T^{u}".into(),
                color: UPPER,
            });
            bottom.push(t);
        }
        let all: Vec<Panel> = top.into_iter().chain(bottom).collect();
        figure(
            out,
            "fig7",
            "Fig. 7 reproduced: force error (top) and tank energy (bottom) under both tank readings",
            &all,
            Layout::Grid {
                cols: 3,
                col_titles: &[
                    "(a) T_{l} = 10⁻³ J, T(0) = 10⁻³ J",
                    "(b) T_{l} = 1 J, T(0) = 10⁻³ J",
                    "(c) T_{l} = T(0) = E_{T} = 4.232 J",
                ],
            },
        )?;
    }
    let c = out.join("paper-sim-c");
    if let (Some(graded), Some(hard)) = (
        Recorded::read(&c.join("eq12-from-contact")),
        Recorded::read(&c.join("eq12-from-contact-hard-switch")),
    ) {
        let label = |r: &Recorded, what: &str| format!("{what}: {} switches", r.tank("switches"));
        let (lg, lh) = (label(&graded, "graded"), label(&hard, "hard α"));
        let mut t = Panel::new("t [s]", Y_TANK);
        t.series.push(graded.series(&lg, name::TANK, false));
        t.series.push(hard.series(&lh, name::TANK, false));
        t.marks.push(Mark {
            value: graded.tank("lower_limit_j"),
            label: "T_{l}".into(),
            color: LOWER,
        });
        let mut fe = Panel::new("t [s]", Y_FORCE);
        fe.series.push(graded.series(&lg, name::F_ERR_Z, false));
        fe.series.push(hard.series(&lh, name::F_ERR_Z, false));
        fe.bands.push(band_of(graded.desired_force()));
        let mut a = Panel::new("t [s]", "α (recorded at 200 Hz; the switch acts at 1 kHz)");
        a.series.push(graded.series(&lg, name::ALPHA, false));
        a.series.push(hard.series(&lh, name::ALPHA, false));
        a.y_range = Some((-0.1, 1.1));
        figure(
            out,
            "release",
            "paper-sim-c from rest in contact, eq. (12): the graded release against the hard α switch",
            &[t, fe, a],
            Layout::Column,
        )?;
    }
    std::fs::write(
        out.join("figures.stamp"),
        format!("{}\n", figure_sources_hash()),
    )
    .map_err(|e| format!("cannot write {}: {e}", out.join("figures.stamp").display()))
}

/// FNV-1a (64 bit) of the code that draws the figures and of the scenarios they show: what
/// `docs/figures/STAMP` must hold for the shipped figures to be current (tested below).
pub fn figure_sources_hash() -> String {
    const SOURCES: [&str; 8] = [
        include_str!("plot.rs"),
        include_str!("scenario.rs"),
        include_str!("../../scenarios/paper-sim-a.toml"),
        include_str!("../../scenarios/paper-sim-b.toml"),
        include_str!("../../scenarios/paper-sim-c.toml"),
        include_str!("../../scenarios/polishing.toml"),
        include_str!("../../scenarios/contact-loss.toml"),
        include_str!("../../scenarios/table-ii.toml"),
    ];
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for src in SOURCES {
        for b in src.bytes().chain(std::iter::once(0)) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    format!("{h:016x}")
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
    fn ticks_carry_the_decimals_their_step_needs() {
        // A tank from 1.51 J down to 0 (paper-sim-c from contact): step 0.5 with one
        // decimal, so the ticks read 0.0 ... 1.5 and 1.51 J is not read as "2".
        let a = Axis::fit([0.0, 1.51].into_iter(), MAX_TICKS);
        assert_eq!(a.decimals, 1);
        assert_eq!(a.labels(), ["0.0", "0.5", "1.0", "1.5"]);
        // Steps 2 (0..16 N), 0.5 (a 3 J span), 0.01 (z), 2e-5 (the y of a nearly straight path).
        assert_eq!(step_decimals(nice_step(16.0, MAX_TICKS)), 0);
        assert_eq!(nice_step(3.0, MAX_TICKS), 0.5);
        assert_eq!(step_decimals(0.5), 1);
        assert_eq!(step_decimals(nice_step(0.06, MAX_TICKS)), 2);
        assert_eq!(step_decimals(nice_step(1.2e-4, MAX_TICKS)), 5);
        // Every label of every axis is distinct (no two ticks read alike), the ticks lie in
        // the range and there are at least two of them.
        for (lo, hi) in [
            (0.0, 1.51),
            (-5.2, 27.3),
            (0.4999, 0.5003),
            (0.0, 20.0),
            (1e-3, 0.0011),
        ] {
            let a = Axis::fit([lo, hi].into_iter(), MAX_TICKS);
            let l = a.labels();
            let mut u = l.clone();
            u.dedup();
            assert_eq!(l, u, "{lo}..{hi}: {l:?}");
            assert!(l.len() >= 2 && l.len() <= MAX_TICKS, "{lo}..{hi}: {l:?}");
            assert!(a.ticks.iter().all(|t| (a.lo..=a.hi).contains(t)));
        }
    }

    #[test]
    fn a_constant_series_gets_a_sensible_range() {
        // Table II's free-motion force error: -5 N to round-off. Not -4.999995..-5.000005.
        let a = Axis::fit([-4.999995, -5.000005, -5.0].into_iter(), MAX_TICKS);
        assert_eq!((a.lo, a.hi), (-6.0, -4.0));
        assert_eq!(a.labels(), ["-6.0", "-5.5", "-5.0", "-4.5", "-4.0"]);
        // A tank stuck at 1e-3 J: 0 to 2e-3 J; a zero signal: -1..1; nothing finite: -1..1.
        let t = Axis::fit(std::iter::repeat_n(1e-3, 100), MAX_TICKS);
        assert!((t.lo - 0.0).abs() < 1e-18 && (t.hi - 2e-3).abs() < 1e-18);
        assert_eq!(t.decimals, 4);
        assert_eq!(
            (
                Axis::fit([0.0].into_iter(), 8).lo,
                Axis::fit([0.0].into_iter(), 8).hi
            ),
            (-1.0, 1.0)
        );
        assert_eq!(Axis::fit([f64::NAN].into_iter(), 8).hi, 1.0);
        // A real small variation is kept: 0.65 m +- 1 mm.
        let z = Axis::fit([0.649, 0.651].into_iter(), MAX_TICKS);
        assert!(z.hi - z.lo < 0.01 && z.decimals >= 4);
    }

    #[test]
    fn equal_scales_widen_the_narrow_axis() {
        // A 5 cm circle on a 600 x 200 px plot: y keeps 0.1 m over 200 px, x gets 0.3 m.
        let x = Axis::over(-0.05, 0.05, 8);
        let y = Axis::over(-0.05, 0.05, 8);
        let (x2, y2) = equalise(&x, &y, 600.0, 200.0, 8);
        assert!(((x2.hi - x2.lo) / 600.0 - (y2.hi - y2.lo) / 200.0).abs() < 1e-12);
        assert!((x2.hi - x2.lo - 0.3).abs() < 1e-12);
        assert_eq!(y2, y);
    }

    #[test]
    fn rich_text_splits_subscripts() {
        let n = |t: &str| (t.to_owned(), Place::Normal);
        assert_eq!(
            rich("f_{ext,z} − f_{d,z} [N]"),
            vec![
                n("f"),
                ("ext,z".to_owned(), Place::Sub),
                n(" − f"),
                ("d,z".to_owned(), Place::Sub),
                n(" [N]"),
            ]
        );
        assert_eq!(
            rich("T^{u} = 20 J"),
            vec![n("T"), ("u".to_owned(), Place::Sup), n(" = 20 J")]
        );
        assert_eq!(rich("T [J]"), vec![n("T [J]")]);
        assert_eq!(rich("x_{"), vec![n("x"), (String::new(), Place::Sub)]);
    }

    /// The shipped figures in docs/figures were drawn by this plot code from these
    /// scenarios: `docs/figures/STAMP` holds [`figure_sources_hash`] of the code that drew
    /// them (written by `tools/figures`). A change to either without regenerating fails here.
    #[test]
    fn shipped_figures_are_current() {
        let stamp = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/figures/STAMP");
        let got = std::fs::read_to_string(&stamp).unwrap_or_default();
        assert_eq!(
            got.trim(),
            figure_sources_hash(),
            "docs/figures is older than the code that draws it: run tools/figures"
        );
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
        let mut force = Panel::new("t [s]", "force error [N]");
        force.series.push(Series {
            label: "force error".into(),
            points,
            dashed: false,
        });
        force.bands.push(Band {
            lo: -0.2,
            hi: 0.2,
            label: "band".into(),
        });
        let mut below = Panel::new("t [s]", "T [J]");
        below.marks.push(Mark {
            value: 0.5,
            label: String::new(),
            color: LOWER,
        });
        below.y_range = Some((0.0, 1.0));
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
                let plot = draw_panel(
                    &areas[0],
                    &force,
                    Stroke::Segments,
                    Scale(1.0),
                    None, // no legend strip: its key for the force error is blue too
                )
                .unwrap();
                for a in &areas[1..] {
                    draw_panel(a, &below, Stroke::Segments, Scale(1.0), None).unwrap();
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
