//! `report.md` (and the text printed on stdout): the verdicts, per test and per controller, with
//! the measured figure beside the limit and the regulation's paragraph.

use std::fmt::Write as _;

use absbench_core::units::mps_to_kph;
use absbench_r13h::{AdhesionClass, R13hReport, Suite, TestResult};

use super::figures::{Figure, test_figure_name};
use crate::sim_cmd::report::{provenance, today_utc};

fn num(v: Option<f64>, unit: &str) -> String {
    match v {
        Some(x) if x.is_finite() => {
            if unit.is_empty() {
                format!("{x:.3}")
            } else {
                format!("{x:.3} {unit}")
            }
        }
        _ => "-".to_owned(),
    }
}

fn class(c: AdhesionClass) -> &'static str {
    match c {
        AdhesionClass::High => "high",
        AdhesionClass::Low => "low",
        AdhesionClass::Intermediate => "intermediate (not required)",
    }
}

fn limit(t: &TestResult) -> String {
    format!("{} {}", t.pass_if, num(Some(t.limit), t.unit))
}

/// The short verdict table printed on stdout.
pub fn text(r: &R13hReport) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "R13-H Annex 6 on the bench ({})", r.suite);
    for s in &r.surfaces {
        let _ = writeln!(
            out,
            "  k {:<12} {:.3} (µ* {:.3}, {:+.1} %), {}",
            s.surface,
            s.k,
            s.mu_peak,
            100.0 * s.k_error,
            class(s.class)
        );
    }
    for c in &r.controllers {
        let _ = writeln!(
            out,
            "{:<12} {:<5} {} passed, {} failed, {} not run (required tests)",
            c.controller,
            c.verdict.label(),
            c.passed,
            c.failed,
            c.not_run
        );
        for t in &c.tests {
            let _ = writeln!(
                out,
                "  {:<32} {:<7} {:>10}  limit {}{}",
                t.id,
                t.verdict.label(),
                num(t.measured, t.unit),
                limit(t),
                if t.required { "" } else { "  (not required)" }
            );
        }
    }
    let _ = writeln!(out, "{}", r.split_mu);
    let _ = writeln!(out, "suite ran in {:.1} s", r.elapsed_s);
    out
}

/// `report.md`.
pub fn report(suite: &Suite, r: &R13hReport, figs: &[Figure]) -> String {
    let mut md = String::new();
    let fig = |md: &mut String, name: &str| {
        if let Some(f) = figs.iter().find(|f| f.name == name) {
            let file = f
                .png
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let _ = writeln!(md, "\n![{name}]({file})\n");
        }
    };
    let _ = writeln!(md, "# UN ECE R13-H Annex 6 on the tire test bench\n");
    let _ = writeln!(md, "{}\n", provenance(&today_utc()));
    let _ = writeln!(
        md,
        "Suite: `{}`. The regulation's ABS tests, adapted to one wheel on a belt: the belt's speed is \
         the vehicle's speed, and the belt decelerates at µ·g (a quarter car). {}. The rolling-resistance \
         term of k's formula is {}. The bench's v_max (its largest belt speed) is {:.0} km/h, so the \
         lock test's high initial speed is {:.0} km/h.\n",
        r.suite,
        r.bench.k_m,
        r.bench.rolling_resistance,
        r.bench.max_belt_speed_kph,
        r.bench.lock_high_speed_kph
    );
    let _ = writeln!(
        md,
        "The paragraph numbers are those of R13-H Annex 6 and its Appendix 2 as remembered; the text \
         could not be consulted when this report's code was written, so check them against the \
         regulation before holding a verdict against it. A verdict is a result on this bench, not a \
         type approval.\n"
    );
    let _ = writeln!(md, "## Verdicts\n");
    let _ = writeln!(
        md,
        "A controller passes when every required test passes (tests on a surface that is neither high- nor low-adhesion are reported but not required).\n"
    );
    let _ = writeln!(md, "| controller | verdict | passed | failed | not run |");
    let _ = writeln!(md, "|---|---|---|---|---|");
    for c in &r.controllers {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} |",
            c.controller,
            c.verdict.label(),
            c.passed,
            c.failed,
            c.not_run
        );
    }
    let _ = writeln!(md, "\n## Utilisation of adhesion: k (Appendix 2 §1.1)\n");
    let a = &suite.adhesion;
    let _ = writeln!(
        md,
        "ABS off, a series of increasing constant brake pressures, each run from {:.0} km/h; t is the \
         time from {:.0} to {:.0} km/h and z = {:.3} / t. t_min is the fastest run without lock above \
         {:.0} km/h (lock below is allowed); t_m is the mean of the times within [t_min, {:.2}·t_min]; \
         k = {:.3} / t_m. The k found is checked against the curve's true µ* (tolerance {:.0} %).\n",
        mps_to_kph(a.k_initial_speed_mps),
        mps_to_kph(a.k_window_mps.0),
        mps_to_kph(a.k_window_mps.1),
        a.k_constant,
        mps_to_kph(a.k_window_mps.1),
        1.0 + a.k_band,
        a.k_constant,
        100.0 * a.k_check_tolerance
    );
    let _ = writeln!(
        md,
        "| surface | class | k | µ* | k vs µ* | t_min | t_m | runs averaged | runs in the series |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
    for s in &r.surfaces {
        let _ = writeln!(
            md,
            "| {} | {} | {:.3} | {:.3} | {:+.1} %{} | {:.3} s | {:.3} s | {} | {} |",
            s.surface,
            class(s.class),
            s.k,
            s.mu_peak,
            100.0 * s.k_error,
            s.k_note
                .as_ref()
                .map_or(String::new(), |n| format!(" ({n})")),
            s.t_min_s,
            s.t_m_s,
            s.runs_averaged,
            s.series.len()
        );
    }
    fig(&mut md, "k-series");
    let p = &r.mu_jump_pair;
    let _ = writeln!(
        md,
        "## µ-jump pair (Annex 6 §5.2.2)\n\n{} / {}: k_H = {:.3}, k_L = {:.3}, k_H / k_L = {:.2} (the annex asks k_H ≥ {} and k_H / k_L ≥ {}): the pair qualifies.\n",
        p.high, p.low, p.k_high, p.k_low, p.ratio, p.min_k_high, p.min_ratio
    );
    let _ = writeln!(md, "## The tests\n");
    let l = &suite.lock;
    let _ = writeln!(
        md,
        "**Lock**: slip ≥ {} for more than {} s while the belt is above {:.0} km/h (a design choice: \
         ten control periods, ten chances for the controller to release the brake; the longest \
         stretch is reported, so a stricter reading can be applied to it). **Reasonable time** (§5.2.3): {} valve rise times for the pressure \
         step from the low surface's peak to the high one's (dead time + the ramp at the rise rate + \
         3 τ), {:.3} s on this bench; the deceleration is the belt speed's slope over {} s and must \
         reach {} · k_H · g.\n",
        l.lock_slip,
        l.lock_duration_s,
        mps_to_kph(l.lock_min_speed_mps),
        suite.mu_jump.valve_time_factor,
        r.controllers
            .iter()
            .flat_map(|c| &c.tests)
            .find_map(|t| t.jump.as_ref().and_then(|j| j.reasonable_time_s))
            .unwrap_or(f64::NAN),
        suite.mu_jump.decel_window_s,
        suite.mu_jump.rise_fraction
    );
    if let Some(first) = r.controllers.first() {
        for (n, t0) in first.tests.iter().enumerate() {
            let _ = writeln!(
                md,
                "### {}: {}\n\n{}, {} from {:.0} km/h{}.\n",
                t0.id,
                t0.test,
                t0.paragraph,
                t0.surface,
                t0.initial_speed_kph,
                if t0.required {
                    ""
                } else {
                    "; not required (the surface is neither high- nor low-adhesion)"
                }
            );
            let _ = writeln!(md, "| controller | measured | limit | verdict | detail |");
            let _ = writeln!(md, "|---|---|---|---|---|");
            for c in &r.controllers {
                if let Some(t) = c.tests.get(n) {
                    let _ = writeln!(
                        md,
                        "| {} | {} | {} | {} | {} |",
                        c.controller,
                        num(t.measured, t.unit),
                        limit(t),
                        t.verdict.label(),
                        t.detail.replace('|', "/")
                    );
                }
            }
            fig(&mut md, &test_figure_name(&t0.id));
        }
    }
    let _ = writeln!(md, "## Split-µ (Annex 6 §5.3)\n\n{}\n", r.split_mu);
    let _ = writeln!(md, "The suite ran in {:.1} s.", r.elapsed_s);
    md
}
