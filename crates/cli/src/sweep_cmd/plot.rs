//! `absbench sweep plot`: heatmaps of a metric over two axes (one per controller when
//! `controller.kind` is an axis and not plotted), a curve per controller over one axis, and a
//! Markdown summary with the worst runs and their full parameters.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use absbench_sweep::Value;
use absbench_sweep::parts::{self, Manifest};
use anyhow::{Context, anyhow, bail};
use clap::Args;
use plotters::prelude::*;

use crate::fonts;

/// Curve colours, one per controller.
const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// Above this many distinct numeric values an axis is binned for the heatmap.
const MAX_CELLS: usize = 24;
/// Bins of a binned axis.
const BINS: usize = 12;

/// `absbench sweep plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// A `sweep run` (or `merge`) output folder.
    pub dir: PathBuf,
    /// The metric (a column of the runs table).
    #[arg(long, default_value = "adhesion_utilization")]
    pub metric: String,
    /// The heatmap's x axis and the curves' axis (default: the first axis other than
    /// controller.kind).
    #[arg(long)]
    pub x: Option<String>,
    /// The heatmap's y axis (default: the next axis).
    #[arg(long)]
    pub y: Option<String>,
    /// Output folder (default DIR/plots).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worst runs listed in the summary.
    #[arg(long, default_value_t = 10)]
    pub worst: usize,
    /// Whether a high value is the bad one (default: low is bad for utilisation, accuracy and
    /// kept side force; high is bad otherwise).
    #[arg(long)]
    pub higher_is_worse: Option<bool>,
}

/// The values of one column, as numbers where they are numbers.
struct Table {
    names: Vec<String>,
    rows: Vec<Vec<Value>>,
}

impl Table {
    fn col(&self, name: &str) -> anyhow::Result<usize> {
        self.names.iter().position(|n| n == name).ok_or_else(|| {
            anyhow!(
                "no column `{name}` in the runs table; columns: {}",
                self.names.join(", ")
            )
        })
    }
}

/// The categories of an axis column: distinct values in order (numbers ascending, text by first
/// appearance), or bins of a many-valued numeric axis.
enum Cats {
    Values(Vec<Value>),
    Bins { lo: f64, hi: f64 },
}

impl Cats {
    fn of(rows: &[Vec<Value>], c: usize) -> Cats {
        let mut vals: Vec<Value> = Vec::new();
        for r in rows {
            if !vals.contains(&r[c]) {
                vals.push(r[c].clone());
            }
        }
        let numeric = vals.iter().all(|v| v.as_f64().is_some());
        if numeric {
            vals.sort_by(|a, b| {
                a.as_f64()
                    .unwrap_or(0.0)
                    .total_cmp(&b.as_f64().unwrap_or(0.0))
            });
            if vals.len() > MAX_CELLS {
                let lo = vals[0].as_f64().unwrap_or(0.0);
                let hi = vals[vals.len() - 1].as_f64().unwrap_or(0.0);
                return Cats::Bins { lo, hi };
            }
        }
        Cats::Values(vals)
    }
    fn len(&self) -> usize {
        match self {
            Cats::Values(v) => v.len(),
            Cats::Bins { .. } => BINS,
        }
    }
    fn index(&self, v: &Value) -> Option<usize> {
        match self {
            Cats::Values(vals) => vals.iter().position(|x| x == v),
            Cats::Bins { lo, hi } => {
                let x = v.as_f64()?;
                let q = if hi > lo { (x - lo) / (hi - lo) } else { 0.0 };
                Some(((q * BINS as f64) as usize).min(BINS - 1))
            }
        }
    }
    fn label(&self, i: usize) -> String {
        match self {
            Cats::Values(v) => short(&v[i]),
            Cats::Bins { lo, hi } => {
                let w = (hi - lo) / BINS as f64;
                format!("{:.3}", lo + (i as f64 + 0.5) * w)
            }
        }
    }
}

fn short(v: &Value) -> String {
    match v {
        Value::Float(f) => format!("{}", (f * 1e4).round() / 1e4),
        o => o.display(),
    }
}

/// Runs `absbench sweep plot`.
///
/// # Errors
/// A folder without rows, unknown columns, or files that cannot be written.
pub fn run(args: &PlotArgs) -> anyhow::Result<ExitCode> {
    let manifest = Manifest::read(&args.dir)?;
    let (names, rows) = parts::read_rows(&args.dir)?;
    if rows.is_empty() {
        bail!("{}: no rows under runs/", args.dir.display());
    }
    let t = Table { names, rows };
    let m = t.col(&args.metric)?;
    if !t.rows.iter().any(|r| r[m].as_f64().is_some()) {
        bail!("column `{}` has no numeric values to plot", args.metric);
    }
    let kind_axis = manifest.axes.iter().any(|a| a == "controller.kind");
    let others: Vec<&String> = manifest
        .axes
        .iter()
        .filter(|a| *a != "controller.kind")
        .collect();
    let x = match &args.x {
        Some(x) => x.clone(),
        None => others
            .first()
            .map(|s| (*s).clone())
            .unwrap_or_else(|| manifest.axes[0].clone()),
    };
    let y = match &args.y {
        Some(y) => Some(y.clone()),
        None => manifest
            .axes
            .iter()
            .filter(|a| **a != x && (*a != "controller.kind" || others.len() < 2))
            .find(|a| !(kind_axis && *a == "controller.kind" && others.len() >= 2))
            .cloned(),
    };
    for a in [Some(&x), y.as_ref()].into_iter().flatten() {
        if !manifest.axes.contains(a) {
            bail!(
                "`{a}` is not an axis of this sweep; axes: {}",
                manifest.axes.join(", ")
            );
        }
    }
    let out = args.out.clone().unwrap_or_else(|| args.dir.join("plots"));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    fonts::register();
    let xc = t.col(&x)?;
    let kc = if kind_axis {
        Some(t.col("controller.kind")?)
    } else {
        None
    };
    let stem = sanitize(&args.metric);
    let mut files = Vec::new();
    if let Some(y) = &y {
        let yc = t.col(y)?;
        // One heatmap per controller when the kind is an axis but not plotted.
        let groups: Vec<Option<Value>> = match kc {
            Some(k) if k != xc && k != yc => distinct(&t.rows, k).into_iter().map(Some).collect(),
            _ => vec![None],
        };
        for g in groups {
            let rows: Vec<&Vec<Value>> = t
                .rows
                .iter()
                .filter(|r| g.as_ref().is_none_or(|g| kc.is_some_and(|k| &r[k] == g)))
                .collect();
            let name = match &g {
                Some(g) => format!("heatmap-{stem}-{}", sanitize(&g.display())),
                None => format!("heatmap-{stem}"),
            };
            let title = match &g {
                Some(g) => format!("{} over {x} × {y} ({})", args.metric, g.display()),
                None => format!("{} over {x} × {y}", args.metric),
            };
            files.extend(heatmap(&out, &name, &title, &rows, xc, yc, m, &x, y)?);
        }
    }
    if let Some(k) = kc {
        files.extend(curves(
            &out,
            &format!("curves-{stem}"),
            &t.rows,
            xc,
            k,
            m,
            &x,
            &args.metric,
        )?);
    }
    let higher_is_worse = args.higher_is_worse.unwrap_or_else(|| {
        !["utilization", "accuracy", "kept"]
            .iter()
            .any(|w| args.metric.contains(w))
    });
    let md = summary_md(
        &manifest,
        &t,
        m,
        &args.metric,
        args.worst,
        higher_is_worse,
        kc,
        &files,
    );
    let md_path = out.join("summary.md");
    std::fs::write(&md_path, md).with_context(|| format!("writing {}", md_path.display()))?;
    eprintln!("{}: {} figures and summary.md", out.display(), files.len());
    Ok(ExitCode::SUCCESS)
}

fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn distinct(rows: &[Vec<Value>], c: usize) -> Vec<Value> {
    let mut v: Vec<Value> = Vec::new();
    for r in rows {
        if !v.contains(&r[c]) {
            v.push(r[c].clone());
        }
    }
    v
}

/// A colour from a blue → green → yellow ramp, `q` in [0, 1].
fn ramp(q: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 4] = [
        (68.0, 1.0, 84.0),
        (49.0, 104.0, 142.0),
        (53.0, 183.0, 121.0),
        (253.0, 231.0, 37.0),
    ];
    let q = q.clamp(0.0, 1.0) * 3.0;
    let i = (q as usize).min(2);
    let f = q - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |x: f64, y: f64| (x + (y - x) * f).round().clamp(0.0, 255.0) as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Draws `$body` on a PNG and an SVG root of `$size`; evaluates to the two paths.
macro_rules! both_formats {
    ($out:expr, $name:expr, $size:expr, |$root:ident| $body:block) => {{
        let png = $out.join(format!("{}.png", $name));
        let svg = $out.join(format!("{}.svg", $name));
        {
            let $root = BitMapBackend::new(&png, $size).into_drawing_area();
            $body
            $root.present().map_err(|e| anyhow!("{}: {e}", png.display()))?;
        }
        {
            let $root = SVGBackend::new(&svg, $size).into_drawing_area();
            $body
            $root.present().map_err(|e| anyhow!("{}: {e}", svg.display()))?;
        }
        Ok::<Vec<PathBuf>, anyhow::Error>(vec![png, svg])
    }};
}

#[allow(clippy::too_many_arguments)]
fn heatmap(
    out: &Path,
    name: &str,
    title: &str,
    rows: &[&Vec<Value>],
    xc: usize,
    yc: usize,
    m: usize,
    xname: &str,
    yname: &str,
) -> anyhow::Result<Vec<PathBuf>> {
    let owned: Vec<Vec<Value>> = rows.iter().map(|r| (*r).clone()).collect();
    let xs = Cats::of(&owned, xc);
    let ys = Cats::of(&owned, yc);
    let (nx, ny) = (xs.len(), ys.len());
    let mut sum = vec![0.0; nx * ny];
    let mut cnt = vec![0usize; nx * ny];
    for r in rows {
        let (Some(i), Some(j), Some(v)) = (xs.index(&r[xc]), ys.index(&r[yc]), r[m].as_f64())
        else {
            continue;
        };
        if v.is_finite() {
            sum[j * nx + i] += v;
            cnt[j * nx + i] += 1;
        }
    }
    let cells: Vec<Option<f64>> = sum
        .iter()
        .zip(&cnt)
        .map(|(s, &c)| (c > 0).then(|| s / c as f64))
        .collect();
    let lo = cells
        .iter()
        .flatten()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let hi = cells
        .iter()
        .flatten()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    let span = if hi > lo { hi - lo } else { 1.0 };
    let caption = format!("{title}  (mean per cell; colour {lo:.3} → {hi:.3})");
    both_formats!(out, name, (900, 640), |root| {
        root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&caption, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(110)
            .build_cartesian_2d((0..nx - 1).into_segmented(), (0..ny - 1).into_segmented())
            .map_err(|e| anyhow!("{e}"))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(xname)
            .y_desc(yname)
            .x_labels(nx.min(MAX_CELLS) + 1)
            .y_labels(ny.min(MAX_CELLS) + 1)
            .x_label_formatter(&|v| match v {
                SegmentValue::CenterOf(i) if *i < nx => xs.label(*i),
                _ => String::new(),
            })
            .y_label_formatter(&|v| match v {
                SegmentValue::CenterOf(j) if *j < ny => ys.label(*j),
                _ => String::new(),
            })
            .draw()
            .map_err(|e| anyhow!("{e}"))?;
        for j in 0..ny {
            for i in 0..nx {
                let Some(v) = cells[j * nx + i] else {
                    continue;
                };
                let c = ramp((v - lo) / span);
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [
                            (SegmentValue::Exact(i), SegmentValue::Exact(j)),
                            (SegmentValue::Exact(i + 1), SegmentValue::Exact(j + 1)),
                        ],
                        c.filled(),
                    )))
                    .map_err(|e| anyhow!("{e}"))?;
                if nx * ny <= 200 {
                    let text = format!("{v:.3}");
                    let color = if (v - lo) / span > 0.6 { BLACK } else { WHITE };
                    chart
                        .draw_series(std::iter::once(Text::new(
                            text,
                            (SegmentValue::CenterOf(i), SegmentValue::CenterOf(j)),
                            ("sans-serif", 12).into_font().color(&color),
                        )))
                        .map_err(|e| anyhow!("{e}"))?;
                }
            }
        }
    })
}

#[allow(clippy::too_many_arguments)]
fn curves(
    out: &Path,
    name: &str,
    rows: &[Vec<Value>],
    xc: usize,
    kc: usize,
    m: usize,
    xname: &str,
    metric: &str,
) -> anyhow::Result<Vec<PathBuf>> {
    let xs = Cats::of(rows, xc);
    let numeric_x = matches!(&xs, Cats::Values(v) if v.iter().all(|v| v.as_f64().is_some()))
        || matches!(xs, Cats::Bins { .. });
    let kinds = distinct(rows, kc);
    let mut lines: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for k in &kinds {
        let mut acc: BTreeMap<usize, (f64, usize)> = BTreeMap::new();
        for r in rows.iter().filter(|r| &r[kc] == k) {
            if let (Some(i), Some(v)) = (xs.index(&r[xc]), r[m].as_f64())
                && v.is_finite()
            {
                let e = acc.entry(i).or_insert((0.0, 0));
                e.0 += v;
                e.1 += 1;
            }
        }
        let pts = acc
            .into_iter()
            .map(|(i, (s, c))| {
                let x = match (&xs, numeric_x) {
                    (Cats::Values(v), true) => v[i].as_f64().unwrap_or(i as f64),
                    (Cats::Bins { lo, hi }, _) => lo + (i as f64 + 0.5) * (hi - lo) / BINS as f64,
                    _ => i as f64,
                };
                (x, s / c as f64)
            })
            .collect();
        lines.push((k.display(), pts));
    }
    let all: Vec<(f64, f64)> = lines.iter().flat_map(|l| l.1.iter().copied()).collect();
    if all.is_empty() {
        return Ok(Vec::new());
    }
    let (x0, x1) = bounds(all.iter().map(|p| p.0));
    let (y0, y1) = bounds(all.iter().map(|p| p.1));
    let caption = format!("mean {metric} over {xname}, one curve per controller");
    both_formats!(out, name, (900, 560), |root| {
        root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&caption, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| anyhow!("{e}"))?;
        chart
            .configure_mesh()
            .x_desc(xname)
            .y_desc(metric)
            .x_label_formatter(&|x| {
                if numeric_x {
                    format!("{}", (x * 1e3).round() / 1e3)
                } else {
                    let i = x.round();
                    if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < xs.len() {
                        xs.label(i as usize)
                    } else {
                        String::new()
                    }
                }
            })
            .draw()
            .map_err(|e| anyhow!("{e}"))?;
        for (n, (label, pts)) in lines.iter().enumerate() {
            let color = PALETTE[n % PALETTE.len()];
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(2)))
                .map_err(|e| anyhow!("{e}"))?
                .label(label.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                });
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
                .map_err(|e| anyhow!("{e}"))?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| anyhow!("{e}"))?;
    })
}

fn bounds(it: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = it.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if hi > lo {
        let pad = (hi - lo) * 0.05;
        (lo - pad, hi + pad)
    } else {
        (lo - 0.5, hi + 0.5)
    }
}

#[allow(clippy::too_many_arguments)]
fn summary_md(
    manifest: &Manifest,
    t: &Table,
    m: usize,
    metric: &str,
    worst: usize,
    higher_is_worse: bool,
    kc: Option<usize>,
    files: &[PathBuf],
) -> String {
    let mut s = String::new();
    let status = t.col("status").ok();
    let error = t.col("error").ok();
    let failed: Vec<&Vec<Value>> = t
        .rows
        .iter()
        .filter(|r| status.is_some_and(|c| r[c] != Value::Str("completed".into())))
        .collect();
    let vals: Vec<f64> = t
        .rows
        .iter()
        .filter_map(|r| r[m].as_f64())
        .filter(|v| v.is_finite())
        .collect();
    let _ = writeln!(s, "# Sweep `{}`: {metric}\n", manifest.name);
    let _ = writeln!(
        s,
        "- base scenario: `{}`; spec: `{}`",
        manifest.scenario.display(),
        manifest.spec.display()
    );
    let _ = writeln!(
        s,
        "- rows: {} of {} runs; failed: {}; with a value of `{metric}`: {}",
        t.rows.len(),
        manifest.total_runs,
        failed.len(),
        vals.len()
    );
    if !vals.is_empty() {
        let mean = vals.iter().sum::<f64>() / vals.len() as f64;
        let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let _ = writeln!(s, "- `{metric}`: min {lo:.4}, mean {mean:.4}, max {hi:.4}");
    }
    let _ = writeln!(
        s,
        "- worst: the {} value{}",
        if higher_is_worse { "highest" } else { "lowest" },
        if higher_is_worse {
            " (--higher-is-worse false to flip)"
        } else {
            " (--higher-is-worse true to flip)"
        }
    );
    if let Some(k) = kc {
        let _ = writeln!(
            s,
            "\n## Per controller\n\n| controller | runs | mean {metric} | min | max |\n|---|---|---|---|---|"
        );
        for kind in distinct(&t.rows, k) {
            let v: Vec<f64> = t
                .rows
                .iter()
                .filter(|r| r[k] == kind)
                .filter_map(|r| r[m].as_f64())
                .filter(|v| v.is_finite())
                .collect();
            if v.is_empty() {
                continue;
            }
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let _ = writeln!(
                s,
                "| {} | {} | {mean:.4} | {lo:.4} | {hi:.4} |",
                kind.display(),
                v.len()
            );
        }
    }
    let axes: Vec<usize> = manifest.axes.iter().filter_map(|a| t.col(a).ok()).collect();
    let mut ranked: Vec<&Vec<Value>> = t
        .rows
        .iter()
        .filter(|r| r[m].as_f64().is_some_and(f64::is_finite))
        .collect();
    ranked.sort_by(|a, b| {
        let (x, y) = (a[m].as_f64().unwrap_or(0.0), b[m].as_f64().unwrap_or(0.0));
        if higher_is_worse {
            y.total_cmp(&x)
        } else {
            x.total_cmp(&y)
        }
    });
    let _ = writeln!(
        s,
        "\n## Worst {} runs\n\nEach is replayed by setting its values (below, by dotted path with 0-based \
         indices) in the base scenario and running it with `absbench run`.\n",
        worst.min(ranked.len())
    );
    let _ = write!(s, "| run_index | {metric} |");
    for &a in &axes {
        let _ = write!(s, " `{}` |", t.names[a]);
    }
    let _ = write!(s, "\n|---|---|");
    for _ in &axes {
        let _ = write!(s, "---|");
    }
    s.push('\n');
    for r in ranked.iter().take(worst) {
        let _ = write!(s, "| {} | {} |", r[0].display(), r[m].display());
        for &a in &axes {
            let _ = write!(s, " {} |", r[a].display());
        }
        s.push('\n');
    }
    for r in ranked.iter().take(worst) {
        let _ = writeln!(
            s,
            "\nrun {} (dotted path = value):\n```text",
            r[0].display()
        );
        for &a in &axes {
            let v = match &r[a] {
                Value::Str(t) => format!("{t:?}"),
                o => o.display(),
            };
            let _ = writeln!(s, "{} = {v}", t.names[a]);
        }
        s.push_str("```\n");
    }
    if !failed.is_empty() {
        let _ = writeln!(
            s,
            "\n## Failed runs ({})\n\n| run_index | error |\n|---|---|",
            failed.len()
        );
        for r in failed.iter().take(50) {
            let e = error.map_or(String::new(), |c| {
                r[c].display().replace('|', "\\|").replace('\n', " ")
            });
            let _ = writeln!(s, "| {} | {e} |", r[0].display());
        }
    }
    if !files.is_empty() {
        let _ = writeln!(s, "\n## Figures\n");
        for f in files
            .iter()
            .filter(|f| f.extension().is_some_and(|e| e == "png"))
        {
            let name = f
                .file_name()
                .map_or(String::new(), |n| n.to_string_lossy().into_owned());
            let _ = writeln!(s, "![{name}]({name})");
        }
    }
    s
}
