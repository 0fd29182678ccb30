//! Figures in the manner of the paper's Figs. 13–16: panels of time series, written as PNG and SVG.
//!
//! How a panel is drawn, for reading it as an ABS engineer would:
//! - series are drawn in order, so the last (the real signal) lies on top;
//! - the legend sits in a strip between the panel's caption and its plot, never on the data;
//! - events ([`Marker`]: µ jumps, the ABS cut-out) are dashed vertical lines with a label;
//! - a series with many samples per pixel column (a long stop, where pressure cycles would merge
//!   into a solid band) is drawn as its min/max envelope per column, lightly filled, with the
//!   column mean as its line; a shorter one keeps every sample (first/min/max/last per column).

use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Line colours, in series order (used for overlays of several controllers).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// Width of a panel, px.
const PANEL_W: u32 = 560;
/// Height of a panel, px.
const PANEL_H: u32 = 400;
/// Pixel columns the data of a panel is reduced to (about the plot width).
const COLUMNS: usize = 470;
/// Above this many samples per column a series is drawn as its envelope.
const ENVELOPE_SAMPLES_PER_COLUMN: usize = 16;
/// Legend font size, px.
const LEGEND_FONT: u32 = 12;

/// One line of a panel.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points (x, y) in x order; non-finite points are skipped and break the line.
    pub points: Vec<(f64, f64)>,
    /// Line colour.
    pub color: RGBColor,
    /// Line width, px.
    pub width: u32,
}

impl Series {
    /// A series from parallel x and y slices, with `y` scaled by `scale`; width 1.
    pub fn new(
        label: impl Into<String>,
        x: &[f64],
        y: &[f64],
        scale: f64,
        color: RGBColor,
    ) -> Self {
        let points = x.iter().zip(y).map(|(&x, &y)| (x, y * scale)).collect();
        Self {
            label: label.into(),
            points,
            color,
            width: 1,
        }
    }

    /// The same series with line width `width`.
    #[must_use]
    pub fn width(mut self, width: u32) -> Self {
        self.width = width;
        self
    }

    /// Whether the series has at least one finite point.
    pub fn has_data(&self) -> bool {
        self.points
            .iter()
            .any(|(x, y)| x.is_finite() && y.is_finite())
    }
}

/// An event on the time axis, drawn as a dashed vertical line on every panel.
#[derive(Debug, Clone)]
pub struct Marker {
    /// Time, s.
    pub t_s: f64,
    /// Short label, e.g. "→ ice".
    pub label: String,
    /// Colour.
    pub color: RGBColor,
}

/// One panel (sub-figure) of a figure.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Caption, e.g. "(a) belt speeds".
    pub title: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// The lines, bottom first.
    pub series: Vec<Series>,
    /// Fixed y range; `None` fits the data.
    pub y_range: Option<(f64, f64)>,
}

/// A tick label without trailing zeros: `100`, `2.5`, `0.05`.
pub fn tick(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s
    };
    if s == "-0" { "0".to_owned() } else { s }
}

fn data_range(panels: &[Panel]) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for p in panels {
        for s in &p.series {
            for &(x, y) in &s.points {
                if x.is_finite() && y.is_finite() {
                    lo = lo.min(x);
                    hi = hi.max(x);
                }
            }
        }
    }
    if lo.is_finite() && hi > lo {
        (lo, hi)
    } else {
        (0.0, 1.0)
    }
}

fn y_range(panel: &Panel, x0: f64, x1: f64) -> (f64, f64) {
    if let Some(r) = panel.y_range {
        return r;
    }
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for s in &panel.series {
        for &(x, y) in &s.points {
            if y.is_finite() && x >= x0 && x <= x1 {
                lo = lo.min(y);
                hi = hi.max(y);
            }
        }
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-3);
    (lo.min(0.0), hi + pad)
}

/// One pixel column of a series.
#[derive(Debug, Clone, Copy)]
struct Column {
    x_mid: f64,
    first: (f64, f64),
    last: (f64, f64),
    min: (f64, f64),
    max: (f64, f64),
    sum: f64,
    count: usize,
}

/// How a series is drawn.
#[derive(Debug, PartialEq)]
enum Shape {
    /// Polylines (one per run of finite points).
    Lines(Vec<Vec<(f64, f64)>>),
    /// Per run: (x, min, max, mean) per column.
    Envelope(Vec<Vec<(f64, f64, f64, f64)>>),
}

/// Reduces `points` to pixel columns of `[x0, x1]`: polylines keeping each column's first, min,
/// max and last points (pixel-exact), or, above [`ENVELOPE_SAMPLES_PER_COLUMN`] samples per
/// column, the envelope. Non-finite points and points outside the range break the runs.
fn shape(points: &[(f64, f64)], x0: f64, x1: f64, columns: usize) -> Shape {
    let width = (x1 - x0) / columns as f64;
    let mut runs: Vec<Vec<Column>> = vec![Vec::new()];
    let mut in_range = 0usize;
    for &(x, y) in points {
        if !(x.is_finite() && y.is_finite() && x >= x0 && x <= x1) {
            if !runs.last().is_some_and(Vec::is_empty) {
                runs.push(Vec::new());
            }
            continue;
        }
        in_range += 1;
        let col = (((x - x0) / width) as usize).min(columns - 1);
        let x_mid = x0 + (col as f64 + 0.5) * width;
        let run = runs.last_mut().expect("non-empty");
        match run.last_mut() {
            Some(c) if c.x_mid == x_mid => {
                c.last = (x, y);
                if y < c.min.1 {
                    c.min = (x, y);
                }
                if y > c.max.1 {
                    c.max = (x, y);
                }
                c.sum += y;
                c.count += 1;
            }
            _ => run.push(Column {
                x_mid,
                first: (x, y),
                last: (x, y),
                min: (x, y),
                max: (x, y),
                sum: y,
                count: 1,
            }),
        }
    }
    runs.retain(|r| !r.is_empty());
    let used = runs.iter().map(Vec::len).sum::<usize>().max(1);
    if in_range > ENVELOPE_SAMPLES_PER_COLUMN * used {
        Shape::Envelope(
            runs.into_iter()
                .map(|r| {
                    r.into_iter()
                        .map(|c| (c.x_mid, c.min.1, c.max.1, c.sum / c.count as f64))
                        .collect()
                })
                .collect(),
        )
    } else {
        Shape::Lines(
            runs.into_iter()
                .map(|r| {
                    let mut line = Vec::with_capacity(4 * r.len());
                    for c in r {
                        let (a, b) = if c.min.0 <= c.max.0 {
                            (c.min, c.max)
                        } else {
                            (c.max, c.min)
                        };
                        for p in [c.first, a, b, c.last] {
                            if line.last() != Some(&p) {
                                line.push(p);
                            }
                        }
                    }
                    line
                })
                .collect(),
        )
    }
}

/// Lays the legend entries out in rows of `width` px; returns (row, x offset) per entry and the
/// number of rows.
fn legend_layout(labels: &[&str], width: u32) -> (Vec<(u32, u32)>, u32) {
    let mut out = Vec::with_capacity(labels.len());
    let (mut row, mut x) = (0u32, 0u32);
    for l in labels {
        let w = 36 + (l.chars().count() as u32 * LEGEND_FONT * 11).div_ceil(20);
        if x > 0 && x + w > width {
            row += 1;
            x = 0;
        }
        out.push((row, x));
        x += w;
    }
    (out, if labels.is_empty() { 0 } else { row + 1 })
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    panels: &[Panel],
    cols: usize,
    x_range: Option<(f64, f64)>,
    markers: &[Marker],
    x_desc: &str,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing failed: {e:?}");
    root.fill(&WHITE).map_err(e)?;
    let root = root.titled(title, ("sans-serif", 18)).map_err(e)?;
    let rows = panels.len().div_ceil(cols).max(1);
    let areas = root.split_evenly((rows, cols));
    let (x0, x1) = x_range
        .filter(|(a, b)| a.is_finite() && b.is_finite() && b > a)
        .unwrap_or_else(|| data_range(panels));
    for (area, panel) in areas.iter().zip(panels) {
        let (y0, y1) = y_range(panel, x0, x1);
        let area = area.titled(&panel.title, ("sans-serif", 15)).map_err(e)?;
        // The legend strip, under the caption and above the plot.
        let drawn: Vec<&Series> = panel.series.iter().filter(|s| s.has_data()).collect();
        let labels: Vec<&str> = drawn.iter().map(|s| s.label.as_str()).collect();
        let (w, _) = area.dim_in_pixel();
        let (slots, legend_rows) = legend_layout(&labels, w.saturating_sub(70));
        let strip_h = legend_rows * (LEGEND_FONT + 5) + 4;
        let (strip, plot_area) = area.split_vertically(strip_h);
        for (s, &(row, x)) in drawn.iter().zip(&slots) {
            let (px, py) = (60 + x as i32, 2 + (row * (LEGEND_FONT + 5)) as i32);
            let mid = py + (LEGEND_FONT as i32) / 2 + 1;
            strip
                .draw(&PathElement::new(
                    vec![(px, mid), (px + 20, mid)],
                    s.color.stroke_width(s.width.max(2)),
                ))
                .map_err(e)?;
            strip
                .draw(&Text::new(
                    s.label.clone(),
                    (px + 25, py),
                    ("sans-serif", LEGEND_FONT).into_font(),
                ))
                .map_err(e)?;
        }
        let mut chart = ChartBuilder::on(&plot_area)
            .margin_left(6)
            .margin_right(14)
            .margin_top(4)
            .margin_bottom(4)
            .x_label_area_size(36)
            .y_label_area_size(54)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(&panel.y_label)
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .label_style(("sans-serif", 12))
            .axis_desc_style(("sans-serif", 13))
            .light_line_style(RGBColor(238, 238, 238))
            .bold_line_style(RGBColor(215, 215, 215))
            .draw()
            .map_err(e)?;
        for m in markers.iter().filter(|m| m.t_s >= x0 && m.t_s <= x1) {
            chart
                .draw_series(DashedLineSeries::new(
                    [(m.t_s, y0), (m.t_s, y1)],
                    5,
                    4,
                    m.color.stroke_width(1),
                ))
                .map_err(e)?;
            // The label just right of the line, at the top, on a white patch.
            let right = (m.t_s - x0) / (x1 - x0) > 0.8;
            let style = ("sans-serif", 11).into_font().color(&m.color).pos(Pos::new(
                if right { HPos::Right } else { HPos::Left },
                VPos::Top,
            ));
            let dx = if right { -3 } else { 3 };
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at((m.t_s, y1)) + Text::new(m.label.clone(), (dx, 3), style),
                ))
                .map_err(e)?;
        }
        let shapes: Vec<(&Series, Shape)> = drawn
            .iter()
            .map(|s| (*s, shape(&s.points, x0, x1, COLUMNS)))
            .collect();
        // Envelopes first (light fills), then every line in series order: the last lies on top.
        for (s, sh) in &shapes {
            if let Shape::Envelope(runs) = sh {
                for run in runs {
                    let mut poly: Vec<(f64, f64)> = run
                        .iter()
                        .map(|&(x, _, hi, _)| (x, hi.clamp(y0, y1)))
                        .collect();
                    poly.extend(run.iter().rev().map(|&(x, lo, _, _)| (x, lo.clamp(y0, y1))));
                    chart
                        .draw_series(std::iter::once(Polygon::new(
                            poly,
                            s.color.mix(0.28).filled(),
                        )))
                        .map_err(e)?;
                }
            }
        }
        for (s, sh) in &shapes {
            let lines: Vec<Vec<(f64, f64)>> = match sh {
                Shape::Lines(runs) => runs.clone(),
                Shape::Envelope(runs) => runs
                    .iter()
                    .map(|r| r.iter().map(|&(x, _, _, m)| (x, m)).collect())
                    .collect(),
            };
            for line in lines {
                let line: Vec<(f64, f64)> = line
                    .into_iter()
                    .map(|(x, y)| (x, y.clamp(y0, y1)))
                    .collect();
                // Thin lines: plotters joins thick polylines with unlimited miters, and the fast
                // pressure reversals of ABS cycling would draw long spikes (width > 1 only for
                // smooth signals).
                chart
                    .draw_series(LineSeries::new(line, s.color.stroke_width(s.width)))
                    .map_err(e)?;
            }
        }
    }
    root.present().map_err(e)?;
    Ok(())
}

/// Writes `stem.png` and `stem.svg` with the panels in a grid of `cols` columns; the time axis spans
/// `x_range` (default: all the data); `markers` are drawn on every panel. Returns both paths.
///
/// # Errors
/// If a file cannot be written or drawing fails.
pub fn figure(
    stem: &Path,
    title: &str,
    panels: &[Panel],
    cols: usize,
    x_range: Option<(f64, f64)>,
    markers: &[Marker],
) -> anyhow::Result<[PathBuf; 2]> {
    figure_x(stem, title, panels, cols, x_range, markers, "time (s)")
}

/// [`figure`] with another quantity than time on the x axis, described by `x_desc` (with its unit).
///
/// # Errors
/// If a file cannot be written or drawing fails.
pub fn figure_x(
    stem: &Path,
    title: &str,
    panels: &[Panel],
    cols: usize,
    x_range: Option<(f64, f64)>,
    markers: &[Marker],
    x_desc: &str,
) -> anyhow::Result<[PathBuf; 2]> {
    crate::fonts::register();
    let rows = panels.len().div_ceil(cols).max(1) as u32;
    let size = (PANEL_W * cols as u32, 40 + PANEL_H * rows);
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        draw(&root, title, panels, cols, x_range, markers, x_desc)
            .with_context(|| format!("writing {}", png.display()))?;
    }
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        draw(&root, title, panels, cols, x_range, markers, x_desc)
            .with_context(|| format!("writing {}", svg.display()))?;
    }
    for p in [&png, &svg] {
        if !p.is_file() {
            anyhow::bail!("{}: plot was not written", p.display());
        }
    }
    Ok([png, svg])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_plain() {
        assert_eq!(tick(100.0), "100");
        assert_eq!(tick(2.5), "2.5");
        assert_eq!(tick(0.05), "0.05");
        assert_eq!(tick(-0.0), "0");
        assert_eq!(tick(12.0), "12");
    }

    #[test]
    fn dense_cycles_become_an_envelope_and_sparse_ones_keep_their_extremes() {
        // 40 s at 1 kHz of a 10-Hz square wave between 0 and 80: far denser than the columns.
        let pts: Vec<(f64, f64)> = (0..40_000)
            .map(|k| (k as f64 * 1e-3, if (k / 50) % 2 == 0 { 80.0 } else { 0.0 }))
            .collect();
        match shape(&pts, 0.0, 40.0, 400) {
            Shape::Envelope(runs) => {
                assert_eq!(runs.len(), 1);
                assert_eq!(runs[0].len(), 400);
                assert!(
                    runs[0]
                        .iter()
                        .all(|&(_, lo, hi, _)| lo == 0.0 && hi == 80.0)
                );
            }
            Shape::Lines(_) => panic!("expected an envelope"),
        }
        // 3 s of the same: 7.5 samples per column, drawn as lines that keep every extreme.
        match shape(&pts[..3000], 0.0, 3.0, 400) {
            Shape::Lines(runs) => {
                let ys: Vec<f64> = runs[0].iter().map(|p| p.1).collect();
                assert!(ys.contains(&0.0) && ys.contains(&80.0));
                assert!(runs[0].len() <= 4 * 400);
            }
            Shape::Envelope(_) => panic!("expected lines"),
        }
    }

    #[test]
    fn gaps_break_the_runs() {
        let pts = [(0.0, 1.0), (1.0, f64::NAN), (2.0, 2.0), (3.0, 3.0)];
        match shape(&pts, 0.0, 3.0, 10) {
            Shape::Lines(runs) => assert_eq!(runs.len(), 2),
            Shape::Envelope(_) => panic!("expected lines"),
        }
    }

    #[test]
    fn legend_wraps_into_rows() {
        let (slots, rows) = legend_layout(&["belt (real)"; 6], 300);
        assert!(rows >= 2, "{rows}");
        assert_eq!(slots[0], (0, 0));
    }
}
