//! Figures in the manner of the paper's Figs. 13–16: panels of time series, written as PNG and SVG.

use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Line colours, in series order.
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

/// Most points drawn per series (longer series are decimated by a fixed stride).
const MAX_POINTS: usize = 2500;

/// One line of a panel.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points (x, y); non-finite points are skipped and break the line.
    pub points: Vec<(f64, f64)>,
    /// Line colour.
    pub color: RGBColor,
}

impl Series {
    /// A series from parallel x and y slices, with `y` scaled by `scale`.
    pub fn new(
        label: impl Into<String>,
        x: &[f64],
        y: &[f64],
        scale: f64,
        color: RGBColor,
    ) -> Self {
        let n = x.len().min(y.len());
        let stride = n.div_ceil(MAX_POINTS).max(1);
        let mut points: Vec<(f64, f64)> = (0..n)
            .step_by(stride)
            .map(|i| (x[i], y[i] * scale))
            .collect();
        if n > 0 && !(n - 1).is_multiple_of(stride) {
            points.push((x[n - 1], y[n - 1] * scale));
        }
        Self {
            label: label.into(),
            points,
            color,
        }
    }

    /// Whether the series has at least one finite point.
    pub fn has_data(&self) -> bool {
        self.points
            .iter()
            .any(|(x, y)| x.is_finite() && y.is_finite())
    }
}

/// One panel (sub-figure) of a figure.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Caption, e.g. "(a) belt speeds".
    pub title: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
    /// Fixed y range; `None` fits the data.
    pub y_range: Option<(f64, f64)>,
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

fn y_range(panel: &Panel) -> (f64, f64) {
    if let Some(r) = panel.y_range {
        return r;
    }
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for s in &panel.series {
        for &(_, y) in &s.points {
            if y.is_finite() {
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

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    panels: &[Panel],
    cols: usize,
    x_range: Option<(f64, f64)>,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing failed: {e:?}");
    root.fill(&WHITE).map_err(e)?;
    let root = root.titled(title, ("sans-serif", 22)).map_err(e)?;
    let rows = panels.len().div_ceil(cols).max(1);
    let areas = root.split_evenly((rows, cols));
    let (x0, x1) = x_range
        .filter(|(a, b)| a.is_finite() && b.is_finite() && b > a)
        .unwrap_or_else(|| data_range(panels));
    for (area, panel) in areas.iter().zip(panels) {
        let (y0, y1) = y_range(panel);
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc(&panel.y_label)
            .label_style(("sans-serif", 12))
            .axis_desc_style(("sans-serif", 13))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(e)?;
        let mut any = false;
        for s in panel.series.iter().filter(|s| s.has_data()) {
            let color = s.color;
            // Split the line at non-finite points.
            let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
            for &(x, y) in &s.points {
                if x.is_finite() && y.is_finite() {
                    runs.last_mut()
                        .expect("non-empty")
                        .push((x, y.clamp(y0, y1)));
                } else if !runs.last().expect("non-empty").is_empty() {
                    runs.push(Vec::new());
                }
            }
            let mut first = true;
            for run in runs.into_iter().filter(|r| !r.is_empty()) {
                // Width 1: plotters joins thick polylines with unlimited miters, and the fast
                // pressure reversals of ABS cycling would draw long spikes.
                let drawn = chart
                    .draw_series(LineSeries::new(run, color.stroke_width(1)))
                    .map_err(e)?;
                if first {
                    drawn.label(s.label.clone()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                    });
                    first = false;
                    any = true;
                }
            }
        }
        if any {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(160, 160, 160))
                .label_font(("sans-serif", 12))
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(e)?;
        }
    }
    root.present().map_err(e)?;
    Ok(())
}

/// Writes `stem.png` and `stem.svg` with the panels in a grid of `cols` columns; the time axis spans
/// `x_range` (default: all the data). Returns both paths.
///
/// # Errors
/// If a file cannot be written or drawing fails.
pub fn figure(
    stem: &Path,
    title: &str,
    panels: &[Panel],
    cols: usize,
    x_range: Option<(f64, f64)>,
) -> anyhow::Result<[PathBuf; 2]> {
    crate::fonts::register();
    let rows = panels.len().div_ceil(cols).max(1) as u32;
    let size = (560 * cols as u32, 40 + 380 * rows);
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        draw(&root, title, panels, cols, x_range)
            .with_context(|| format!("writing {}", png.display()))?;
    }
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        draw(&root, title, panels, cols, x_range)
            .with_context(|| format!("writing {}", svg.display()))?;
    }
    for p in [&png, &svg] {
        if !p.is_file() {
            anyhow::bail!("{}: plot was not written", p.display());
        }
    }
    Ok([png, svg])
}
