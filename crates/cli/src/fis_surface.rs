//! `absbench fis surface`: the control surface of one output over two inputs, drawn as a shaded
//! 3-D mesh like the paper's Figs. 9 and 12 (MATLAB's `gensurf`), plus the grid as CSV.

use std::fmt::Write as _;
use std::path::Path;
use std::process::ExitCode;

use absbench_fuzzy::Fis;
use anyhow::{Context, Result, bail};
use plotters::coord::{CoordTranslate, Shift};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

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
    // Both files go to the picture's folder: say so once, naming both, before writing either.
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty())
        && !dir.is_dir()
    {
        bail!(
            "--out {}: folder {} does not exist; nothing written (the picture {} and its grid {} go there)",
            out.display(),
            dir.display(),
            out.display(),
            csv_path.display()
        );
    }
    std::fs::write(&csv_path, csv).with_context(|| {
        format!(
            "{}: cannot write the grid (the picture {} was not drawn)",
            csv_path.display(),
            out.display()
        )
    })?;
    let title = format!(
        "{}: {} over {} and {}",
        fis.name(),
        vo.name,
        vi.name,
        vj.name
    );
    let others: Vec<String> = fis
        .inputs()
        .iter()
        .enumerate()
        .filter(|&(k, _)| k + 1 != i && k + 1 != j)
        .map(|(_, v)| format!("{} = {}", v.name, fmt_num(v.midpoint())))
        .collect();
    let plot = Plot {
        xs: &xs,
        zs: &zs,
        values: &values,
        title: &title,
        labels: [
            axis_label(&vi.name),
            axis_label(&vj.name),
            axis_label(&vo.name),
        ],
        others: &others,
    };
    let size = (1000, 760);
    let res = if svg {
        plot.draw(SVGBackend::new(out, size).into_drawing_area())
    } else {
        plot.draw(BitMapBackend::new(out, size).into_drawing_area())
    };
    res.with_context(|| {
        format!(
            "{}: cannot draw the picture (the grid {} was written)",
            out.display(),
            csv_path.display()
        )
    })?;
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

/// Unit suffixes of variable names (the workspace's convention, `belt_speed_mps`) and the unit
/// they stand for. A `.fis` file has no unit field, so the name is all there is.
const UNIT_SUFFIXES: [(&str, &str); 14] = [
    ("_rad_s2", "rad/s²"),
    ("_rad_s", "rad/s"),
    ("_per_s", "1/s"),
    ("_mps2", "m/s²"),
    ("_mps", "m/s"),
    ("_kmh", "km/h"),
    ("_bar", "bar"),
    ("_pa", "Pa"),
    ("_nm", "N·m"),
    ("_rad", "rad"),
    ("_n", "N"),
    ("_m", "m"),
    ("_s", "s"),
    ("_pct", "%"),
];

/// An axis label: the variable's name, followed by its unit in brackets when the name ends in a
/// known unit suffix (`belt_speed_mps` → `belt_speed_mps [m/s]`); otherwise the name alone.
fn axis_label(name: &str) -> String {
    let lower = name.to_ascii_lowercase();
    UNIT_SUFFIXES
        .iter()
        .find(|(suffix, _)| lower.len() > suffix.len() && lower.ends_with(suffix))
        .map_or_else(|| name.to_string(), |(_, unit)| format!("{name} [{unit}]"))
}

/// A tick label: up to 4 significant decimals, no `-0`.
fn tick(v: f64, span: f64) -> String {
    let v = if v.abs() <= 1e-9 * span.abs() { 0.0 } else { v };
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

struct Plot<'a> {
    xs: &'a [f64],
    zs: &'a [f64],
    values: &'a [f64],
    title: &'a str,
    /// Axis titles: the two inputs, then the output (vertical axis and colour bar).
    labels: [String; 3],
    /// The other inputs and the values they are held at.
    others: &'a [String],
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
            .margin_right(150)
            .margin_bottom(60)
            .build_cartesian_3d(x0..x1, lo..hi, z0..z1)
            .map_err(e)?;
        chart.with_projection(|mut p| {
            p.yaw = 0.75;
            p.pitch = 0.45;
            p.scale = 0.78;
            p.into_matrix()
        });
        let (sx, sy, sz) = (x1 - x0, hi - lo, z1 - z0);
        let fx = move |v: &f64| tick(*v, sx);
        let fy = move |v: &f64| tick(*v, sy);
        let fz = move |v: &f64| tick(*v, sz);
        chart
            .configure_axes()
            .light_grid_style(BLACK.mix(0.12))
            .max_light_lines(4)
            .label_style(("sans-serif", 15))
            .x_formatter(&fx)
            .y_formatter(&fy)
            .z_formatter(&fz)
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
        // Axis titles, placed outside the box next to the edges that carry the ticks: the lowest
        // bottom edge along each horizontal axis, and the leftmost vertical edge.
        let spec = chart.as_coord_spec();
        let px = |x: f64, y: f64, z: f64| spec.translate(&(x, y, z));
        let (xm, zm) = ((x0 + x1) / 2.0, (z0 + z1) / 2.0);
        let centre = px(xm, lo, zm);
        let lowest = |a: (i32, i32), b: (i32, i32)| if a.1 >= b.1 { a } else { b };
        let x_edge = lowest(px(xm, lo, z0), px(xm, lo, z1));
        let z_edge = lowest(px(x0, lo, zm), px(x1, lo, zm));
        let corners = [
            px(x0, hi, z0),
            px(x0, hi, z1),
            px(x1, hi, z0),
            px(x1, hi, z1),
        ];
        let top_left = corners.into_iter().min_by_key(|c| c.0).unwrap_or((24, 80));
        let font = ("sans-serif", 18).into_font().color(&BLACK);
        let centred = font.pos(Pos::new(HPos::Center, VPos::Center));
        let outward = |edge: (i32, i32), dist: f64| {
            let (dx, dy) = (f64::from(edge.0 - centre.0), f64::from(edge.1 - centre.1));
            let n = dx.hypot(dy).max(1.0);
            (
                edge.0 + (dx / n * dist) as i32,
                edge.1 + (dy / n * dist) as i32,
            )
        };
        root.draw(&Text::new(
            self.labels[0].clone(),
            outward(x_edge, 78.0),
            centred.clone(),
        ))
        .map_err(e)?;
        root.draw(&Text::new(
            self.labels[1].clone(),
            outward(z_edge, 78.0),
            centred.clone(),
        ))
        .map_err(e)?;
        root.draw(&Text::new(
            self.labels[2].clone(),
            (top_left.0, top_left.1 - 28),
            centred.clone(),
        ))
        .map_err(e)?;
        // The colour bar: the output's colour scale, with its name and range.
        let (w, h) = root.dim_in_pixel();
        let (bar_x, bar_w) = (w as i32 - 70, 22);
        let (bar_top, bar_bottom) = (150, h as i32 - 190);
        let span = f64::from(bar_bottom - bar_top);
        for y in bar_top..=bar_bottom {
            let t = f64::from(bar_bottom - y) / span;
            root.draw(&Rectangle::new(
                [(bar_x, y), (bar_x + bar_w, y + 1)],
                colour(t).filled(),
            ))
            .map_err(e)?;
        }
        root.draw(&Rectangle::new(
            [(bar_x, bar_top), (bar_x + bar_w, bar_bottom)],
            BLACK.stroke_width(1),
        ))
        .map_err(e)?;
        let right = ("sans-serif", 15)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Right, VPos::Center));
        for (t, v) in [(0.0, lo), (0.5, (lo + hi) / 2.0), (1.0, hi)] {
            let y = bar_bottom - (span * t) as i32;
            root.draw(&Text::new(tick(v, hi - lo), (bar_x - 6, y), right.clone()))
                .map_err(e)?;
        }
        let bar_title = ("sans-serif", 16)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Right, VPos::Bottom));
        root.draw(&Text::new(
            self.labels[2].clone(),
            (bar_x + bar_w, bar_top - 12),
            bar_title,
        ))
        .map_err(e)?;
        if !self.others.is_empty() {
            root.draw(&Text::new(
                format!("other inputs held at mid-range: {}", self.others.join(", ")),
                (24, h as i32 - 30),
                ("sans-serif", 15).into_font().color(&BLACK),
            ))
            .map_err(e)?;
        }
        root.present().map_err(e)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_show_the_unit_of_a_suffix() {
        assert_eq!(axis_label("belt_speed_mps"), "belt_speed_mps [m/s]");
        assert_eq!(axis_label("accel_mps2"), "accel_mps2 [m/s²]");
        assert_eq!(axis_label("Pressure_BAR"), "Pressure_BAR [bar]");
        assert_eq!(axis_label("slip"), "slip");
        assert_eq!(axis_label("_s"), "_s", "a suffix alone is a name");
        assert_eq!(tick(-1e-17, 84.0), "0");
        assert_eq!(tick(0.25, 1.0), "0.25");
        assert_eq!(tick(80.0, 84.0), "80");
    }
}
