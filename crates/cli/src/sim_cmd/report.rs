//! Tables and reports: the comparison table of `compare`, and the paper report of `paper` (Markdown and a
//! self-contained HTML page with inline SVG figures) that sets our numbers beside the paper's.

use std::fmt::Write as _;
use std::path::PathBuf;

use absbench_sim::Channel;
use absbench_sim::metrics::{RoadClass, SegmentSummary, Summary};

use super::Outcome;
use super::curve::{CurveSection, CurveTest};
use super::plot::tick;

/// A table in three forms.
pub(crate) struct Table {
    /// Plain text for the terminal.
    pub text: String,
    /// Markdown.
    pub markdown: String,
    /// CSV.
    pub csv: String,
}

fn f(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.digits$}"),
        _ => "-".to_owned(),
    }
}

fn render(header: &[String], rows: &[Vec<String>]) -> Table {
    let widths: Vec<usize> = (0..header.len())
        .map(|j| {
            rows.iter()
                .map(|r| r[j].chars().count())
                .chain([header[j].chars().count()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let line = |cells: &[String]| -> String {
        cells
            .iter()
            .zip(&widths)
            .map(|(c, w)| format!("{c:<w$}"))
            .collect::<Vec<_>>()
            .join("  ")
            .trim_end()
            .to_owned()
    };
    let mut text = line(header) + "\n";
    for r in rows {
        text += &(line(r) + "\n");
    }
    let mut markdown = format!("| {} |\n", header.join(" | "));
    markdown += &format!("|{}\n", "---|".repeat(header.len()));
    for r in rows {
        markdown += &format!("| {} |\n", r.join(" | "));
    }
    let quote = |c: &String| {
        if c.contains([',', '"']) {
            format!("\"{}\"", c.replace('"', "\"\""))
        } else {
            c.clone()
        }
    };
    let mut csv = header.iter().map(quote).collect::<Vec<_>>().join(",") + "\n";
    for r in rows {
        csv += &(r.iter().map(quote).collect::<Vec<_>>().join(",") + "\n");
    }
    Table {
        text,
        markdown,
        csv,
    }
}

/// The comparison table of several controllers on one scenario.
pub(crate) fn comparison(outcomes: &[Outcome]) -> Table {
    let mut header: Vec<String> = [
        "controller",
        "stopped",
        "stopping_distance_m",
        "stopping_time_s",
        "adhesion_utilization",
        "adhesion_utilization_r13h",
        "wheel_lock_time_s",
        "side_force_kept",
        "belt_speed_estimate_rmse_mps",
        "road_type_accuracy",
        "pressure_cycles_per_s",
    ]
    .iter()
    .map(|s| (*s).to_owned())
    .collect();
    if let Some(o) = outcomes.first() {
        for g in &o.summary.segments {
            header.push(format!("slip_p50[{}:{}]", g.index, g.road));
        }
    }
    let rows: Vec<Vec<String>> = outcomes
        .iter()
        .map(|o| {
            let s = &o.summary;
            let mut r = vec![
                s.controller.clone(),
                if o.error.is_some() {
                    "failed".to_owned()
                } else {
                    s.stopped.to_string()
                },
                f(s.stopping_distance_m, 2),
                f(s.stopping_time_s, 3),
                f(s.adhesion_utilization, 3),
                f(s.adhesion_utilization_r13h, 3),
                format!("{:.3}", s.wheel_lock_time_s),
                f(s.side_force_kept, 3),
                f(s.belt_speed_estimate_rmse_mps, 3),
                f(s.road_type_accuracy, 3),
                f(s.pressure_cycles_per_s, 1),
            ];
            for g in &s.segments {
                r.push(f(g.slip_p50, 3));
            }
            r
        })
        .collect();
    render(&header, &rows)
}

/// One of the paper's tests, run on the real bench and on the simplified model.
pub(crate) struct PaperTest {
    /// File stem (`fig14-dry-wet`).
    pub stem: String,
    /// The "real" bench.
    pub real: Outcome,
    /// The "simulated" simplified model (ideal sensors, first-order valve lag only).
    pub simulated: Outcome,
    /// Every controller on the same bench and scenario.
    pub controllers: Vec<Summary>,
    /// The figure, PNG.
    pub figure_png: PathBuf,
    /// The figure, SVG.
    pub figure_svg: PathBuf,
}

/// The written report.
pub(crate) struct Report {
    /// Terminal summary with verdicts.
    pub text: String,
    /// report.md.
    pub markdown: String,
    /// report.html (self-contained).
    pub html: String,
}

/// What the paper reports for a test (Section IV): a sentence, and per segment the slip.
fn paper_says(stem: &str) -> (&'static str, &'static [&'static str]) {
    if stem.starts_with("fig13") {
        (
            "real, simulated and estimated belt speeds agree; the estimated brake pressure is close to \
             the measured one; the road type is identified",
            &["(not stated)"],
        )
    } else if stem.starts_with("fig14") {
        ("slip 0.13 on dry, 0.14–0.18 on wet", &["0.13", "0.14–0.18"])
    } else if stem.starts_with("fig15") {
        (
            "slip 0.15–0.16 on wet, 0.15–0.18 on snow; the pressure drops on snow",
            &["0.15–0.16", "0.15–0.18"],
        )
    } else if stem.starts_with("fig16") {
        (
            "the road type and the pressure follow the change",
            &["(not stated)", "(not stated)"],
        )
    } else {
        ("(not a test of the paper)", &[])
    }
}

/// The project's band for the median slip of a surface class.
pub(crate) fn slip_band(class: Option<RoadClass>) -> Option<(f64, f64)> {
    match class? {
        RoadClass::Dry => Some((0.10, 0.16)),
        RoadClass::Wet => Some((0.12, 0.20)),
        RoadClass::Snow => Some((0.12, 0.22)),
        RoadClass::Ice => None,
    }
}

/// Least adhesion utilisation (whole stop and each segment's µ/µ*).
pub(crate) const MIN_UTILIZATION: f64 = 0.85;
/// Largest belt-speed estimate RMS error, m/s.
pub(crate) const MAX_VHAT_RMSE_MPS: f64 = 0.5;

/// One pass/fail line.
pub(crate) struct Check {
    pub what: String,
    pub value: String,
    pub band: String,
    pub pass: bool,
}

fn segment_checks(g: &SegmentSummary, out: &mut Vec<Check>) {
    let label = format!("segment {} ({})", g.index, g.road);
    if let Some((lo, hi)) = slip_band(g.road_class) {
        out.push(Check {
            what: format!("{label}: slip p50"),
            value: f(g.slip_p50, 3),
            band: format!("{lo:.2}–{hi:.2}"),
            pass: g.slip_p50.is_some_and(|p| p >= lo && p <= hi),
        });
    }
    if g.samples > 0 {
        out.push(Check {
            what: format!("{label}: µ used / µ*"),
            value: f(g.mu_utilization, 3),
            band: format!("≥ {MIN_UTILIZATION:.2}"),
            pass: g.mu_utilization.is_some_and(|u| u >= MIN_UTILIZATION),
        });
    }
}

/// Every band check of one run (the results the reproduction must reach).
pub(crate) fn checks(s: &Summary) -> Vec<Check> {
    let mut out = Vec::new();
    for g in &s.segments {
        segment_checks(g, &mut out);
    }
    out.push(Check {
        what: "no locked wheel above the cut-out speed".into(),
        value: format!(
            "{:.3} s (longest episode {:.3} s)",
            s.wheel_lock_time_s, s.longest_lock_s
        ),
        band: "0 s".into(),
        pass: s.wheel_lock_time_s == 0.0,
    });
    out.push(Check {
        what: "adhesion utilisation (whole ABS stop)".into(),
        value: f(s.adhesion_utilization, 3),
        band: format!("≥ {MIN_UTILIZATION:.2}"),
        pass: s.adhesion_utilization.is_some_and(|u| u >= MIN_UTILIZATION),
    });
    out.push(Check {
        what: "belt-speed estimate RMS error".into(),
        value: format!("{} m/s", f(s.belt_speed_estimate_rmse_mps, 3)),
        band: format!("< {MAX_VHAT_RMSE_MPS:.1} m/s"),
        pass: s
            .belt_speed_estimate_rmse_mps
            .is_some_and(|e| e < MAX_VHAT_RMSE_MPS),
    });
    out
}

/// RMS difference of the belt speeds of two runs over their common samples (same record rate), m/s.
fn speed_difference_rms(a: &Outcome, b: &Outcome) -> Option<f64> {
    let va = a.trace.get(Channel::BeltSpeed);
    let vb = b.trace.get(Channel::BeltSpeed);
    let n = va.len().min(vb.len());
    (n > 0).then(|| {
        let s: f64 = (0..n).map(|k| (va[k] - vb[k]).powi(2)).sum();
        (s / n as f64).sqrt()
    })
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The glossary under the report's introduction (Markdown), with the metrics' default thresholds.
fn glossary() -> String {
    let c = absbench_sim::metrics::MetricsConfig::default();
    let cut = tick(c.cutout_speed_mps);
    let settle = tick(c.settle_s);
    let lock_slip = tick(c.lock_slip);
    let lock_v = tick(c.lock_min_speed_mps);
    let hi = tick(absbench_sim::metrics::R13H_HIGH_MPS);
    let lo = tick(absbench_sim::metrics::R13H_LOW_MPS);
    format!(
        "**Glossary.**\n\n\
| term | meaning |\n\
|---|---|\n\
| ABS window | from the brake application to the moment the belt speed falls below the controller's cut-out speed ({cut} m/s): below it every controller hands the driver's pressure back |\n\
| ε, adhesion utilisation | the achieved velocity drop over the ideal one in the ABS window, the ideal deceleration being µ*·g, the best the surface under the wheel allows at each moment: 1 is the physical limit |\n\
| R13-H window | ε restricted to {hi} ≥ v ≥ {lo} m/s (45 → 15 km/h), the speed range of the UN ECE R13-H adhesion-utilisation test |\n\
| µ, µ* | µ: the friction coefficient the tyre transmits at its slip; µ*: the peak of the surface's µ(s) curve (at slip s*) |\n\
| µ/µ* | mean µ used over mean µ* on a segment: how close the wheel runs to the top of the curve |\n\
| slip p10, p50, p90 | percentiles of the true slip on a segment, without the first {settle} s after the wheel entered it |\n\
| road type right | share of the ABS window's samples whose road-type output (nearest centre of the road-type block's output terms) names the true class of the surface (from its µ*, by the block's adhesion terms) |\n\
| wheel lock time | time with slip > {lock_slip} while the belt runs above {lock_v} m/s and ABS has not cut out |\n\
| max slip above cut-out (settled) | the largest slip in the ABS window, without the first {settle} s after the application and after each surface change (the settle window: the transient of a µ jump does not count) |\n\
| v̂ RMS error | RMS difference between the controller's belt-speed estimate and the true belt speed over the ABS window |\n\n"
    )
}

/// The report's provenance line: version, commit (from the build) and date.
pub(crate) fn provenance(date: &str) -> String {
    format!(
        "absbench {} (commit {}), run on {date}.",
        env!("CARGO_PKG_VERSION"),
        env!("ABSBENCH_GIT_COMMIT")
    )
}

/// Today's date (UTC) as YYYY-MM-DD, from the system clock ("unknown date" if it is before 1970).
pub(crate) fn today_utc() -> String {
    match std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH) {
        Ok(d) => {
            let (y, m, day) = civil_from_days((d.as_secs() / 86_400) as i64);
            format!("{y:04}-{m:02}-{day:02}")
        }
        Err(_) => "unknown date".to_owned(),
    }
}

/// The proleptic Gregorian date of `days` since 1970-01-01 (H. Hinnant's days-to-civil algorithm).
fn civil_from_days(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

/// The glossary line of the curve section's side-force measure.
const SIDE_FORCE_KEPT: &str = "side force kept: the mean |Fy| over the mean free-rolling |Fy0| \
     (the lateral force the tyre would give rolling freely at the same slip angle, camber, load and \
     surface) over the ABS window's rows, the same rows as ε; 1: braking costs no side force, 0: \
     none is left (a locked wheel slides)";

/// "yes" when the wheel locked above the cut-out speed.
fn locked(s: &Summary) -> &'static str {
    if s.wheel_locked_above_cutout {
        "yes"
    } else {
        "no"
    }
}

/// The table of every curve test and controller (Markdown): ε, side force kept, lock.
pub(crate) fn curve_table(curves: &[CurveTest]) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "| test | controller | stopping distance (m) | adhesion utilisation ε | side force kept | \
         wheel lock time (s) | longest lock (s) | locked above cut-out | v̂ RMS error (m/s) |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
    for c in curves {
        for o in &c.runs {
            let s = &o.summary;
            let _ = writeln!(
                md,
                "| {} | {}{} | {} | {} | {} | {:.3} | {:.3} | {} | {} |",
                c.stem,
                s.controller,
                if o.error.is_some() {
                    " (run failed)"
                } else {
                    ""
                },
                f(s.stopping_distance_m, 2),
                f(s.adhesion_utilization, 3),
                f(s.side_force_kept, 3),
                s.wheel_lock_time_s,
                s.longest_lock_s,
                locked(s),
                f(s.belt_speed_estimate_rmse_mps, 2)
            );
        }
    }
    md
}

/// The curve section of the report (Markdown) and its terminal lines.
fn curve_section(section: &CurveSection, md: &mut String, text: &mut String) {
    let _ = writeln!(
        md,
        "## Braking in a curve (not in the paper's figures)\n\n\
         These tests are not in the paper: they are absbench's own. Each is the paper's full-demand \
         stop from 27.2 m/s with the tyre steered to a constant slip angle (4° and 8°, on dry and on \
         wet asphalt), run with every controller kind on the same bench. A braking wheel at a slip \
         angle trades side force for brake force; the table sets the adhesion utilisation along \
         the belt (ε, as above) beside the {SIDE_FORCE_KEPT}. \"Locked above cut-out\" is the \
         wheel-lock measure above (slip > 0.5 while ABS is in charge). The belt-speed estimate's \
         error is shown because the eq.-6 estimate models the belt as slowed by the brake force \
         alone, while a cornering tyre also drags it: where v̂ stays above the belt, a \
         controller reads too much slip and releases the brake.\n"
    );
    let _ = writeln!(text, "== braking in a curve (not in the paper's figures)");
    if let Some(why) = &section.skipped {
        let _ = writeln!(md, "Not run: {why}.\n");
        let _ = writeln!(text, "  not run: {why}");
        return;
    }
    md.push_str(&curve_table(&section.tests));
    let _ = writeln!(md);
    for c in &section.tests {
        let own = c.own_run();
        let _ = writeln!(md, "### {}\n", c.stem);
        if !own.scenario.description.is_empty() {
            let _ = writeln!(md, "{}\n", own.scenario.description);
        }
        for o in &c.runs {
            let s = &o.summary;
            let _ = writeln!(
                text,
                "  {:<16} {:<11} ε {}, side force kept {}, lock {:.3} s (longest {:.3} s)",
                c.stem,
                s.controller,
                f(s.adhesion_utilization, 3),
                f(s.side_force_kept, 3),
                s.wheel_lock_time_s,
                s.longest_lock_s
            );
            if let Some(e) = &o.error {
                let _ = writeln!(
                    md,
                    "**{} failed:** {e} (partial results kept).\n",
                    s.controller
                );
            }
        }
        if let Some(why) = &own.summary.side_force_kept_reason {
            let _ = writeln!(
                md,
                "No side force kept for {}: {why}.\n",
                own.summary.controller
            );
        }
        for (suffix, fig) in [("", &c.figure), ("-controllers", &c.overlay)] {
            let png = fig[0]
                .file_name()
                .map(|n| format!("curve/{}/{}", c.stem, n.to_string_lossy()))
                .unwrap_or_default();
            let _ = writeln!(md, "![{}{suffix}]({png})\n", c.stem);
        }
    }
}

/// Builds the paper report.
pub(crate) fn paper_report(tests: &[PaperTest], curves: &CurveSection) -> Report {
    let mut text = String::new();
    let mut md = String::new();
    let mut html = String::new();
    let _ = writeln!(
        md,
        "# absbench: the paper's tests (Cabrera et al. 2005, Section IV)\n"
    );
    let _ = writeln!(md, "{}\n", provenance(&today_utc()));
    let _ = writeln!(
        md,
        "Every test starts at 27.2 m/s with the driver's full pressure from t = 0. \"Real\" is the \
         full bench model (hydraulic valve, notched-disc wheel sensor, noisy pressure sensor); \
         \"simulated\" is the simplified model (ideal sensors; the valve as a plain first-order lag, \
         without dead time or rate limits) run with the same controller; \"estimated\" is the \
         controller's eq.-6 belt-speed estimate. The paper's parameter tables were lost: the model's \
         numbers are absbench's reconstruction of them (`docs/model.md` in the source tree).\n"
    );
    let _ = writeln!(
        md,
        "Bands: slip p50 dry 0.10–0.16, wet 0.12–0.20, snow 0.12–0.22; no locked wheel \
         above the cut-out speed; adhesion utilisation ≥ 0.85; v̂ RMS error < 0.5 m/s.\n"
    );
    md += &glossary();
    let mut all_pass = 0usize;
    let mut all_total = 0usize;
    for t in tests {
        let s = &t.real.summary;
        let (says, paper_slips) = paper_says(&t.stem);
        let _ = writeln!(text, "== {} ({})", t.stem, s.controller);
        let _ = writeln!(md, "## {}\n", t.stem);
        if !t.real.scenario.description.is_empty() {
            let _ = writeln!(md, "{}\n", t.real.scenario.description);
        }
        if let Some(e) = &t.real.error {
            let _ = writeln!(md, "**The run failed:** {e} (partial results kept).\n");
            let _ = writeln!(text, "  run failed: {e}");
        }
        let _ = writeln!(md, "The paper reports: {says}.\n");
        let _ = writeln!(
            md,
            "| segment | class | entered at (s) | slip p10 | p50 | p90 | paper's slip | µ/µ* | road type right |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
        for g in &s.segments {
            let paper = paper_slips.get(g.index).copied().unwrap_or("-");
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                g.road,
                g.road_class.map_or("-", |c| c.name()),
                f(g.from_s, 2),
                f(g.slip_p10, 3),
                f(g.slip_p50, 3),
                f(g.slip_p90, 3),
                paper,
                f(g.mu_utilization, 3),
                f(g.road_type_accuracy, 2)
            );
            let _ = writeln!(
                text,
                "  {:<16} {:<4} slip p50 {} (p10 {}, p90 {}; paper {}), µ/µ* {}",
                g.road,
                g.road_class.map_or("-", |c| c.name()),
                f(g.slip_p50, 3),
                f(g.slip_p10, 3),
                f(g.slip_p90, 3),
                paper,
                f(g.mu_utilization, 3)
            );
        }
        let sim = &t.simulated.summary;
        let _ = writeln!(md);
        let _ = writeln!(md, "| measure | real bench | simulated model |");
        let _ = writeln!(md, "|---|---|---|");
        let rows: [(&str, String, String); 10] = [
            (
                "stopping distance (m)",
                f(s.stopping_distance_m, 2),
                f(sim.stopping_distance_m, 2),
            ),
            (
                "stopping time (s)",
                f(s.stopping_time_s, 3),
                f(sim.stopping_time_s, 3),
            ),
            (
                "adhesion utilisation",
                f(s.adhesion_utilization, 3),
                f(sim.adhesion_utilization, 3),
            ),
            (
                "adhesion utilisation, R13-H window",
                f(s.adhesion_utilization_r13h, 3),
                f(sim.adhesion_utilization_r13h, 3),
            ),
            (
                "wheel lock time (s)",
                format!("{:.3}", s.wheel_lock_time_s),
                format!("{:.3}", sim.wheel_lock_time_s),
            ),
            (
                "wheel lock time incl. after the cut-out (s)",
                format!("{:.3}", s.wheel_lock_time_raw_s),
                format!("{:.3}", sim.wheel_lock_time_raw_s),
            ),
            (
                "max slip above cut-out (settled)",
                f(s.max_slip_above_cutout, 3),
                f(sim.max_slip_above_cutout, 3),
            ),
            (
                "v̂ RMS error (m/s)",
                f(s.belt_speed_estimate_rmse_mps, 3),
                f(sim.belt_speed_estimate_rmse_mps, 3),
            ),
            (
                "road type accuracy",
                f(s.road_type_accuracy, 3),
                f(sim.road_type_accuracy, 3),
            ),
            (
                "pressure cycles per s",
                f(s.pressure_cycles_per_s, 1),
                f(sim.pressure_cycles_per_s, 1),
            ),
        ];
        for (k, a, b) in &rows {
            let _ = writeln!(md, "| {k} | {a} | {b} |");
        }
        let diff = speed_difference_rms(&t.real, &t.simulated);
        let _ = writeln!(
            md,
            "\nReal vs simulated belt speed: RMS difference {} m/s.\n",
            f(diff, 3)
        );
        let _ = writeln!(
            text,
            "  stop {} m in {} s, utilisation {} (R13-H {}), lock {:.3} s, v̂ RMSE {} m/s, real−simulated speed RMS {} m/s",
            f(s.stopping_distance_m, 2),
            f(s.stopping_time_s, 2),
            f(s.adhesion_utilization, 3),
            f(s.adhesion_utilization_r13h, 3),
            s.wheel_lock_time_s,
            f(s.belt_speed_estimate_rmse_mps, 3),
            f(diff, 3)
        );
        let _ = writeln!(md, "| check | ours | band | verdict |");
        let _ = writeln!(md, "|---|---|---|---|");
        for c in checks(s) {
            all_total += 1;
            all_pass += usize::from(c.pass);
            let verdict = if c.pass { "pass" } else { "FAIL" };
            let _ = writeln!(md, "| {} | {} | {} | {verdict} |", c.what, c.value, c.band);
            let _ = writeln!(
                text,
                "  [{verdict}] {}: {} (band {})",
                c.what, c.value, c.band
            );
        }
        let _ = writeln!(
            md,
            "\nEvery controller on the same bench (the oracle knows the true s* and speed: the \
             physical limit):\n"
        );
        let _ = writeln!(
            md,
            "| controller | stopping distance (m) | vs oracle | adhesion utilisation | wheel lock time (s) | slip p50 per segment |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|");
        let oracle_m = t
            .controllers
            .iter()
            .find(|c| c.controller == "oracle")
            .and_then(|c| c.stopping_distance_m);
        for c in &t.controllers {
            let rel = match (c.stopping_distance_m, oracle_m) {
                (Some(d), Some(o)) if o > 0.0 => format!("{:+.1} %", (d / o - 1.0) * 100.0),
                _ => "-".to_owned(),
            };
            let p50: Vec<String> = c.segments.iter().map(|g| f(g.slip_p50, 3)).collect();
            let _ = writeln!(
                md,
                "| {} | {} | {rel} | {} | {:.3} | {} |",
                c.controller,
                f(c.stopping_distance_m, 2),
                f(c.adhesion_utilization, 3),
                c.wheel_lock_time_s,
                p50.join(", ")
            );
        }
        let png = t
            .figure_png
            .file_name()
            .map(|n| format!("{}/{}", t.stem, n.to_string_lossy()))
            .unwrap_or_default();
        let _ = writeln!(md, "\n![{}]({png})\n", t.stem);
    }
    let _ = writeln!(md, "**{all_pass} of {all_total} checks pass.**\n");
    let _ = writeln!(text, "{all_pass} of {all_total} checks pass");
    curve_section(curves, &mut md, &mut text);
    let mut svgs: Vec<(String, PathBuf)> = tests
        .iter()
        .map(|t| (t.stem.clone(), t.figure_svg.clone()))
        .collect();
    for c in &curves.tests {
        svgs.push((c.stem.clone(), c.figure[1].clone()));
        svgs.push((format!("{}-controllers", c.stem), c.overlay[1].clone()));
    }

    // HTML: the Markdown's content as HTML, with the figures inlined as SVG.
    html += &html_page("absbench: the paper's tests", &md, &svgs);
    Report {
        text,
        markdown: md,
        html,
    }
}

/// A self-contained HTML page titled `title`: the report's Markdown `md` as HTML, with the figures
/// named in `svgs` (name, SVG file) inlined, and the reports' one style sheet.
pub(crate) fn html_page(title: &str, md: &str, svgs: &[(String, PathBuf)]) -> String {
    let mut html = String::new();
    let _ = writeln!(
        html,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>{}</title><style>\
         body{{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}}\
         table{{border-collapse:collapse;margin:0.5em 0 1em}}td,th{{border:1px solid #bbb;padding:3px 8px;text-align:left}}\
         th{{background:#eee}}.pass{{color:#176117}}.fail{{color:#b00;font-weight:bold}}\
         .fig svg{{max-width:100%;height:auto}}</style></head><body>",
        escape(title)
    );
    html += &markdown_to_html(md, svgs);
    html += "</body></html>\n";
    html
}

/// A small Markdown → HTML conversion for the report's own Markdown (headings, paragraphs, tables,
/// bold, images replaced by the inline SVG of the figure named in `figures`: name, SVG file).
fn markdown_to_html(md: &str, figures: &[(String, PathBuf)]) -> String {
    let mut out = String::new();
    let mut in_table = false;
    let inline = |s: &str| -> String {
        let e = escape(s);
        // **bold**
        let mut r = String::new();
        for (i, part) in e.split("**").enumerate() {
            if i % 2 == 1 {
                let _ = write!(r, "<strong>{part}</strong>");
            } else {
                r += part;
            }
        }
        r
    };
    for line in md.lines() {
        if line.starts_with('|') {
            let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
            if cells.iter().all(|c| c.chars().all(|ch| ch == '-')) {
                continue;
            }
            if !in_table {
                out += "<table><tr>";
                for c in &cells {
                    let _ = write!(out, "<th>{}</th>", inline(c));
                }
                out += "</tr>\n";
                in_table = true;
            } else {
                out += "<tr>";
                for c in &cells {
                    let class = match *c {
                        "pass" => " class=\"pass\"",
                        "FAIL" => " class=\"fail\"",
                        _ => "",
                    };
                    let _ = write!(out, "<td{class}>{}</td>", inline(c));
                }
                out += "</tr>\n";
            }
            continue;
        }
        if in_table {
            out += "</table>\n";
            in_table = false;
        }
        if let Some(h) = line.strip_prefix("### ") {
            let _ = writeln!(out, "<h3>{}</h3>", inline(h));
        } else if let Some(h) = line.strip_prefix("## ") {
            let _ = writeln!(out, "<h2>{}</h2>", inline(h));
        } else if let Some(h) = line.strip_prefix("# ") {
            let _ = writeln!(out, "<h1>{}</h1>", inline(h));
        } else if let Some(rest) = line.strip_prefix("![") {
            let stem = rest.split(']').next().unwrap_or("");
            if let Some((_, path)) = figures.iter().find(|(name, _)| name == stem) {
                let svg = std::fs::read_to_string(path).unwrap_or_default();
                let svg = match svg.find("<svg") {
                    Some(i) => &svg[i..],
                    None => "<p>(figure missing)</p>",
                };
                let _ = writeln!(out, "<div class=\"fig\">{svg}</div>");
            }
        } else if !line.trim().is_empty() {
            let _ = writeln!(out, "<p>{}</p>", inline(line));
        }
    }
    if in_table {
        out += "</table>\n";
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_are_civil() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(11_017), (2000, 3, 1));
        assert_eq!(civil_from_days(20_802), (2026, 12, 15));
    }

    #[test]
    fn provenance_names_version_and_commit() {
        let p = provenance("2026-12-15");
        assert!(
            p.contains(env!("CARGO_PKG_VERSION")) && p.contains("2026-12-15"),
            "{p}"
        );
        assert!(!p.contains("commit )"), "{p}");
    }
}
