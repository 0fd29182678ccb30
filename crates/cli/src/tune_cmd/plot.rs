//! The convergence plot: the best training cost per generation and so far, and the paper's.

use std::path::Path;

use absbench_tune::TuneResult;
use anyhow::{Context, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    r: &TuneResult,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing failed: {e:?}");
    root.fill(&WHITE).map_err(e)?;
    let best: Vec<(f64, f64)> = r
        .history
        .iter()
        .filter(|g| g.best.is_finite())
        .map(|g| (g.generation as f64, g.best))
        .collect();
    let so_far: Vec<(f64, f64)> = r
        .history
        .iter()
        .map(|g| (g.generation as f64, g.best_so_far))
        .collect();
    let n = r.history.len().max(1) as f64;
    let ys = best
        .iter()
        .chain(&so_far)
        .map(|p| p.1)
        .chain([r.start_cost]);
    let (mut y0, mut y1) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
        (a.min(y), b.max(y))
    });
    if !(y0.is_finite() && y1.is_finite()) {
        (y0, y1) = (-1.0, 0.0);
    }
    let pad = ((y1 - y0) * 0.08).max(1e-3);
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!("{title}: training cost per generation (lower is better)"),
            ("sans-serif", 18),
        )
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..n + 1.0, (y0 - pad)..(y1 + pad))
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("generation")
        .y_desc("cost J")
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(e)?;
    let blue = RGBColor(31, 119, 180);
    let red = RGBColor(214, 39, 40);
    let grey = RGBColor(120, 120, 120);
    chart
        .draw_series(LineSeries::new(best, blue.stroke_width(1)))
        .map_err(e)?
        .label("best of generation")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], blue));
    chart
        .draw_series(LineSeries::new(so_far, red.stroke_width(2)))
        .map_err(e)?
        .label("best so far")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], red));
    chart
        .draw_series(LineSeries::new(
            vec![(0.0, r.start_cost), (n + 1.0, r.start_cost)],
            grey.stroke_width(1),
        ))
        .map_err(e)?
        .label("paper-fuzzy")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], grey));
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 12))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// Writes `STEM.png` and `STEM.svg`.
///
/// # Errors
///
/// A drawing or I/O error, naming the file.
pub fn convergence(stem: &Path, title: &str, r: &TuneResult) -> anyhow::Result<()> {
    crate::fonts::register();
    let size = (800, 480);
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        draw(&root, title, r).with_context(|| format!("writing {}", png.display()))?;
    }
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        draw(&root, title, r).with_context(|| format!("writing {}", svg.display()))?;
    }
    Ok(())
}
