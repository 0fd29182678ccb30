//! The report's figures: the k series per surface, and one figure per test with every
//! controller's run (belt and wheel speed, slip).

use std::path::PathBuf;

use absbench_r13h::{R13hReport, TestResult};
use rayon::prelude::*;

use crate::output::OutputDir;
use crate::sim_cmd::figure;
use crate::sim_cmd::plot::{self, PALETTE, Panel, Series};

/// One written figure.
#[derive(Debug, Clone)]
pub struct Figure {
    /// Its name (the file stem, and the key of the Markdown image).
    pub name: String,
    /// The PNG.
    pub png: PathBuf,
    /// The SVG.
    pub svg: PathBuf,
}

/// The figure name of a test id (`lock/snow/40kph` → `lock-snow-40kph`).
pub fn test_figure_name(id: &str) -> String {
    id.replace('/', "-")
}

fn k_panels(report: &R13hReport) -> Vec<Panel> {
    report
        .surfaces
        .iter()
        .map(|s| {
            let p: Vec<f64> = s.series.iter().map(|q| q.pressure_bar).collect();
            let free: Vec<f64> = s
                .series
                .iter()
                .map(|q| {
                    if q.locked {
                        f64::NAN
                    } else {
                        q.z.unwrap_or(f64::NAN)
                    }
                })
                .collect();
            let locked: Vec<f64> = s
                .series
                .iter()
                .map(|q| {
                    if q.locked {
                        q.z.unwrap_or(f64::NAN)
                    } else {
                        f64::NAN
                    }
                })
                .collect();
            let flat = |v: f64| vec![v; p.len()];
            Panel {
                title: format!("{}: k = {:.3}, µ* = {:.3}", s.surface, s.k, s.mu_peak),
                y_label: "z = 0.566 / t".to_owned(),
                series: vec![
                    Series::new("z, wheel not locked", &p, &free, 1.0, PALETTE[0]).width(2),
                    Series::new(
                        "z, wheel locked above 20 km/h",
                        &p,
                        &locked,
                        1.0,
                        PALETTE[1],
                    ),
                    Series::new("µ* of the curve", &p, &flat(s.mu_peak), 1.0, PALETTE[2]),
                    Series::new("k", &p, &flat(s.k), 1.0, PALETTE[3]),
                ],
                y_range: None,
            }
        })
        .collect()
}

fn test_panels(tests: &[(&str, &TestResult)]) -> Vec<Panel> {
    let mut out = Vec::new();
    for (controller, t) in tests {
        let Some(c) = t.curves.first() else { continue };
        let head = format!("{controller}: {}", t.verdict.label());
        out.push(Panel {
            title: format!("{head}, speeds"),
            y_label: "speed (km/h)".to_owned(),
            series: vec![
                Series::new("belt", &c.t_s, &c.belt_kph, 1.0, PALETTE[0]).width(2),
                Series::new("wheel", &c.t_s, &c.wheel_kph, 1.0, PALETTE[1]),
            ],
            y_range: None,
        });
        out.push(Panel {
            title: format!("{head}, slip and pressure"),
            y_label: "slip (-), pressure (100 bar)".to_owned(),
            series: vec![
                Series::new("slip", &c.t_s, &c.slip, 1.0, PALETTE[2]),
                Series::new(
                    "caliper pressure / 100 bar",
                    &c.t_s,
                    &c.pressure_bar,
                    0.01,
                    PALETTE[3],
                ),
            ],
            y_range: Some((0.0, 1.05)),
        });
    }
    out
}

/// Writes every figure into `dir` (in parallel) and returns them in report order.
///
/// # Errors
/// If a figure cannot be drawn or written.
pub fn all(dir: &OutputDir, report: &R13hReport) -> anyhow::Result<Vec<Figure>> {
    let mut jobs: Vec<(String, String, Vec<Panel>, usize, &'static str)> = vec![(
        "k-series".to_owned(),
        "Appendix 2: the k series (ABS off, constant pressures, 40 → 20 km/h)".to_owned(),
        k_panels(report),
        2,
        "brake pressure (bar)",
    )];
    if let Some(first) = report.controllers.first() {
        for (n, t) in first.tests.iter().enumerate() {
            let tests: Vec<(&str, &TestResult)> = report
                .controllers
                .iter()
                .filter_map(|c| c.tests.get(n).map(|t| (c.controller.as_str(), t)))
                .collect();
            jobs.push((
                test_figure_name(&t.id),
                format!("{} ({})", t.id, t.paragraph),
                test_panels(&tests),
                2,
                "time (s)",
            ));
        }
    }
    jobs.par_iter()
        .filter(|(_, _, panels, _, _)| !panels.is_empty())
        .map(|(name, title, panels, cols, x_desc)| {
            let [png, svg] = figure(dir, name, |stem| {
                plot::figure_x(stem, title, panels, *cols, None, &[], x_desc)
            })?;
            Ok(Figure {
                name: name.clone(),
                png,
                svg,
            })
        })
        .collect()
}
