//! `absbench fis surface`: the control surface of one output over two inputs, drawn as a shaded
//! 3-D mesh like the paper's Figs. 9 and 12 (MATLAB's `gensurf`), plus the grid as CSV.

use std::fmt::Write as _;
use std::path::Path;
use std::process::ExitCode;

use absbench_fuzzy::Fis;
use anyhow::{Context, Result, bail};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::fmt_num;

/// MATLAB's parula-like colour stops, low to high.
const STOPS: [(u8, u8, u8); 8] = [
    (53, 42, 135),
    (15, 92, 221),
    (7, 156, 207),
    (21, 177, 180),
    (89, 189, 140),
    (165, 190, 107),
    (225, 185, 82),
    (249, 251, 14),
];

fn colour(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |p: u8, q: u8| (f64::from(p) + f * (f64::from(q) - f64::from(p))).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            if k + 1 == n {
                b
            } else {
                a + (b - a) * k as f64 / (n - 1) as f64
            }
        })
        .collect()
}

/// Evaluates the grid, writes `out` (PNG or SVG by extension) and the CSV beside it.
pub fn run(
    fis: &Fis,
    file: &Path,
    out: &Path,
    output: usize,
    i: usize,
    j: usize,
    grid: usize,
) -> Result<ExitCode> {
    let n_in = fis.inputs().len();
    let n_out = fis.outputs().len();
    if n_in < 2 {
        bail!(
            "{}: a surface needs at least 2 inputs, the system has {n_in}",
            file.display()
        );
    }
    if n_out == 0 {
        bail!("{}: the system has no outputs", file.display());
    }
    if !(1..=n_in).contains(&i) || !(1..=n_in).contains(&j) || i == j {
        bail!("--inputs {i},{j}: need two different inputs in 1..={n_in}");
    }
    if !(1..=n_out).contains(&output) {
        bail!(
            "--output {output}: the system has {n_out} output{}",
            if n_out == 1 { "" } else { "s" }
        );
    }
    if !(2..=400).contains(&grid) {
        bail!("--grid {grid}: must be in 2..=400");
    }
    let ext = out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let svg = match ext.as_deref() {
        Some("png") => false,
        Some("svg") => true,
        _ => bail!(
            "--out {}: the picture must end in .png or .svg",
            out.display()
        ),
    };
    let (vi, vj, vo) = (
        &fis.inputs()[i - 1],
        &fis.inputs()[j - 1],
        &fis.outputs()[output - 1],
    );
    let xs = linspace(vi.range[0], vi.range[1], grid);
    let zs = linspace(vj.range[0], vj.range[1], grid);
    let mut x: Vec<f64> = fis
        .inputs()
        .iter()
        .map(absbench_fuzzy::Variable::midpoint)
        .collect();
    let mut scratch = fis.scratch();
    let mut y = vec![0.0; n_out];
    let mut values = vec![0.0; grid * grid];
    let mut csv = String::new();
    let _ = writeln!(
        csv,
        "{},{},{}",
        csv_field(&vi.name),
        csv_field(&vj.name),
        csv_field(&vo.name)
    );
    for (a, &xa) in xs.iter().enumerate() {
        for (b, &zb) in zs.iter().enumerate() {
            x[i - 1] = xa;
            x[j - 1] = zb;
            fis.eval_into(&x, &mut scratch, &mut y);
            values[a * grid + b] = y[output - 1];
            let _ = writeln!(
                csv,
                "{},{},{}",
                fmt_num(xa),
                fmt_num(zb),
                fmt_num(y[output - 1])
            );
        }
    }
    let csv_path = out.with_extension("csv");
    std::fs::write(&csv_path, csv)
        .with_context(|| format!("{}: cannot write", csv_path.display()))?;
    let title = format!(
        "{}: {} over {} and {}",
        fis.name(),
        vo.name,
        vi.name,
        vj.name
    );
    let plot = Plot {
        xs: &xs,
        zs: &zs,
        values: &values,
        title: &title,
        names: [&vi.name, &vj.name, &vo.name],
    };
    let size = (1000, 760);
    let res = if svg {
        plot.draw(SVGBackend::new(out, size).into_drawing_area())
    } else {
        plot.draw(BitMapBackend::new(out, size).into_drawing_area())
    };
    res.with_context(|| format!("{}: cannot draw", out.display()))?;
    println!("wrote {} and {}", out.display(), csv_path.display());
    Ok(ExitCode::SUCCESS)
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

struct Plot<'a> {
    xs: &'a [f64],
    zs: &'a [f64],
    values: &'a [f64],
    title: &'a str,
    names: [&'a str; 3],
}

impl Plot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        crate::fonts::register();
        let e = |err: DrawingAreaErrorKind<DB::ErrorType>| anyhow::anyhow!("{err}");
        root.fill(&WHITE).map_err(e)?;
        let g = self.xs.len();
        let finite = self.values.iter().copied().filter(|v| v.is_finite());
        let lo = finite.clone().fold(f64::INFINITY, f64::min);
        let hi = finite.fold(f64::NEG_INFINITY, f64::max);
        let (lo, hi) = if !lo.is_finite() {
            (0.0, 1.0)
        } else if hi - lo < 1e-12 * (1.0 + lo.abs()) {
            (lo - 0.5, hi + 0.5)
        } else {
            (lo, hi)
        };
        let (x0, x1) = (self.xs[0], self.xs[g - 1]);
        let (z0, z1) = (self.zs[0], self.zs[g - 1]);
        let pad = |a: f64, b: f64| if b > a { (a, b) } else { (a - 0.5, b + 0.5) };
        let (x0, x1) = pad(x0, x1);
        let (z0, z1) = pad(z0, z1);
        let mut chart = ChartBuilder::on(&root)
            .caption(self.title, ("sans-serif", 26))
            .margin(24)
            .build_cartesian_3d(x0..x1, lo..hi, z0..z1)
            .map_err(e)?;
        chart.with_projection(|mut p| {
            p.yaw = 0.75;
            p.pitch = 0.45;
            p.scale = 0.78;
            p.into_matrix()
        });
        chart
            .configure_axes()
            .light_grid_style(BLACK.mix(0.12))
            .max_light_lines(4)
            .label_style(("sans-serif", 15))
            .draw()
            .map_err(e)?;
        // Quads, drawn far to near (painter's algorithm).
        let mut quads = Vec::with_capacity((g - 1) * (g - 1));
        for a in 0..g - 1 {
            for b in 0..g - 1 {
                let p = |da: usize, db: usize| {
                    (
                        self.xs[a + da],
                        self.values[(a + da) * g + b + db],
                        self.zs[b + db],
                    )
                };
                let pts = [p(0, 0), p(1, 0), p(1, 1), p(0, 1)];
                if pts.iter().any(|q| !q.1.is_finite()) {
                    continue;
                }
                let mean = pts.iter().map(|q| q.1).sum::<f64>() / 4.0;
                let c = (pts[0].0 + pts[2].0) / 2.0;
                let d = (pts[0].2 + pts[2].2) / 2.0;
                let depth = chart.as_coord_spec().projected_depth(&c, &mean, &d);
                quads.push((depth, pts, colour((mean - lo) / (hi - lo))));
            }
        }
        quads.sort_by_key(|q| std::cmp::Reverse(q.0));
        chart
            .draw_series(
                quads
                    .iter()
                    .map(|(_, pts, c)| Polygon::new(pts.to_vec(), c.filled())),
            )
            .map_err(e)?;
        chart
            .draw_series(quads.iter().map(|(_, pts, _)| {
                let mut v = pts.to_vec();
                v.push(pts[0]);
                PathElement::new(v, BLACK.mix(0.35).stroke_width(1))
            }))
            .map_err(e)?;
        let legend = format!(
            "axes: {} (left), {} (right), vertical: {} (from {:.4} to {:.4})",
            self.names[0], self.names[1], self.names[2], lo, hi
        );
        let (_, h) = root.dim_in_pixel();
        root.draw(&Text::new(
            legend,
            (24, h as i32 - 30),
            ("sans-serif", 17).into_font().color(&BLACK),
        ))
        .map_err(e)?;
        root.present().map_err(e)?;
        Ok(())
    }
}
