//! The figures of a run (paper Figs. 13–16: belt speeds, pressures, road type, slip) and of a
//! comparison (overlays of every controller).

use std::path::{Path, PathBuf};

use absbench_core::units::BAR_TO_PA;
use absbench_sim::Channel;
use absbench_sim::metrics::RoadClass;
use plotters::style::RGBColor;

use super::Outcome;
use super::plot::{Marker, PALETTE, Panel, Series, figure, tick};

/// The real (bench) signals: drawn last, on top.
const REAL: RGBColor = RGBColor(20, 20, 20);
/// The controller's estimates.
const ESTIMATE: RGBColor = RGBColor(230, 120, 20);
/// The simplified model's run.
const SIMULATED: RGBColor = RGBColor(44, 160, 44);
/// The wheel.
const WHEEL: RGBColor = RGBColor(31, 119, 180);
/// Measured (sensor) signals.
const MEASURED: RGBColor = RGBColor(0, 170, 200);
/// References and commands.
const REFERENCE: RGBColor = RGBColor(214, 39, 40);
/// The driver.
const DRIVER: RGBColor = RGBColor(150, 150, 150);
/// Event markers.
const EVENT: RGBColor = RGBColor(110, 110, 110);

/// A peak slip at or above this is "no interior peak" (a curve still rising at s = 1: ice).
const NO_PEAK_SLIP: f64 = 0.999;
/// Longest figure title, characters.
const MAX_TITLE: usize = 115;

/// The figure title: what the test is (scenario name and description) and who controls it.
fn title(o: &Outcome, what: &str) -> String {
    let d = o.scenario.description.trim();
    let t = if d.is_empty() {
        format!("{} ({what})", o.scenario.name)
    } else {
        format!("{} ({what}): {d}", o.scenario.name)
    };
    if t.chars().count() > MAX_TITLE {
        let cut: String = t.chars().take(MAX_TITLE - 1).collect();
        format!("{cut}…")
    } else {
        t
    }
}

/// Marks each surface change (when the wheel entered the segment) on a run.
fn mu_jumps(o: &Outcome, color: RGBColor, out: &mut Vec<Marker>) {
    for g in o.summary.segments.iter().skip(1) {
        if let Some(t) = g.from_s {
            if out
                .iter()
                .any(|m| (m.t_s - t).abs() < 5e-3 && m.label.starts_with('µ'))
            {
                continue;
            }
            out.push(Marker {
                t_s: t,
                label: format!("µ jump → {}", g.road),
                color,
            });
        }
    }
}

/// The peak slip s* where the curve has an interior peak, NaN (not drawn) where it has none.
fn interior_peaks(slip_peak: &[f64]) -> Vec<f64> {
    slip_peak
        .iter()
        .map(|&s| if s < NO_PEAK_SLIP { s } else { f64::NAN })
        .collect()
}

/// The time the belt speed falls below the controller's cut-out speed after the application.
fn cutout_time_s(o: &Outcome) -> Option<f64> {
    let t = o.trace.get(Channel::Time);
    let v = o.trace.get(Channel::BeltSpeed);
    let app = o.summary.brake_application_s?;
    let cut = o.scenario.cutout_speed_mps();
    (0..t.len())
        .find(|&k| t[k] >= app && v[k] < cut)
        .map(|k| t[k])
}

/// Writes `stem.png` and `stem.svg`: (a) belt speeds: real (measured), simulated (the simplified model,
/// when given), estimated v̂, and the wheel's ω·re; (b) pressures; (c) road type against the true
/// surface's class; (d) slip with s_ref and s*; and, when the tyre ran at a slip angle or camber,
/// the lateral panels of [`curve_figure`].
pub(crate) fn run_figure(
    stem: &Path,
    o: &Outcome,
    simulated: Option<&Outcome>,
) -> anyhow::Result<[PathBuf; 2]> {
    run_figure_with(stem, o, simulated, steered(o))
}

/// Whether the run had the tyre at a slip angle or a camber at some moment (then its figure gets
/// the lateral panels of [`curve_figure`]).
fn steered(o: &Outcome) -> bool {
    [Channel::SlipAngle, Channel::Camber]
        .iter()
        .any(|&c| o.trace.get(c).iter().any(|&x| x != 0.0 && x.is_finite()))
}

/// [`run_figure`] with two more panels for braking in a curve: (e) the lateral force Fy with its
/// free-rolling reference Fy0, (f) the side-force coefficient µy beside the longitudinal µ.
pub(crate) fn curve_figure(stem: &Path, o: &Outcome) -> anyhow::Result<[PathBuf; 2]> {
    run_figure_with(stem, o, None, true)
}

/// The lateral panels of a curve run.
fn lateral_panels(o: &Outcome) -> [Panel; 2] {
    let tr = &o.trace;
    let t = tr.get(Channel::Time);
    let kn = 1e-3;
    [
        Panel {
            title: "(e) lateral force".into(),
            y_label: "force (kN)".into(),
            series: vec![
                Series::new(
                    "Fy0 (free rolling)",
                    t,
                    tr.get(Channel::FreeRollingLateralForce),
                    kn,
                    SIMULATED,
                )
                .width(2),
                Series::new("Fy (real)", t, tr.get(Channel::LateralForce), kn, REAL),
            ],
            y_range: None,
        },
        Panel {
            title: "(f) friction coefficients".into(),
            y_label: "µ".into(),
            series: vec![
                Series::new("µ (along the belt)", t, tr.get(Channel::Mu), 1.0, WHEEL),
                Series::new("µy (side force)", t, tr.get(Channel::MuY), 1.0, REAL),
            ],
            y_range: None,
        },
    ]
}

fn run_figure_with(
    stem: &Path,
    o: &Outcome,
    simulated: Option<&Outcome>,
    lateral: bool,
) -> anyhow::Result<[PathBuf; 2]> {
    let tr = &o.trace;
    let t = tr.get(Channel::Time);
    let bar = 1.0 / BAR_TO_PA;
    // Bottom to top: estimates and models first, the real signal last.
    let mut speeds = Vec::new();
    if let Some(s) = simulated {
        speeds.push(Series::new(
            "belt (simulated)",
            s.trace.get(Channel::Time),
            s.trace.get(Channel::BeltSpeed),
            1.0,
            SIMULATED,
        ));
    }
    speeds.push(Series::new(
        "belt (estimated v̂)",
        t,
        tr.get(Channel::BeltSpeedEst),
        1.0,
        ESTIMATE,
    ));
    speeds.push(Series::new(
        "wheel ω·re",
        t,
        tr.get(Channel::WheelSpeed),
        1.0,
        WHEEL,
    ));
    let mut real = Series::new("belt (real)", t, tr.get(Channel::BeltSpeedMeas), 1.0, REAL);
    if !real.has_data() {
        real = Series::new("belt (real)", t, tr.get(Channel::BeltSpeed), 1.0, REAL);
    }
    speeds.push(real.width(2));
    let mut pressures = vec![
        Series::new(
            "driver demand",
            t,
            tr.get(Channel::PressureDemand),
            bar,
            DRIVER,
        ),
        Series::new("command", t, tr.get(Channel::PressureCmd), bar, REFERENCE),
    ];
    if let Some(s) = simulated {
        pressures.push(Series::new(
            "caliper (simulated)",
            s.trace.get(Channel::Time),
            s.trace.get(Channel::PressureCaliper),
            bar,
            SIMULATED,
        ));
    }
    pressures.push(Series::new(
        "caliper (measured)",
        t,
        tr.get(Channel::PressureMeas),
        bar,
        MEASURED,
    ));
    pressures.push(Series::new(
        "caliper (real)",
        t,
        tr.get(Channel::PressureCaliper),
        bar,
        REAL,
    ));
    let classes = &o.scenario.road_classes;
    let true_class: Vec<f64> = tr
        .get(Channel::MuPeak)
        .iter()
        .map(|&m| {
            if m.is_finite() {
                classes.centre(classes.of_peak_mu(m))
            } else {
                f64::NAN
            }
        })
        .collect();
    let road = vec![
        Series::new(
            "road type (controller)",
            t,
            tr.get(Channel::RoadType),
            1.0,
            ESTIMATE,
        ),
        Series::new("true surface class", t, &true_class, 1.0, REAL).width(2),
    ];
    // s* only where the curve has an interior peak (none on ice: µ still rises at s = 1).
    let peak = interior_peaks(tr.get(Channel::SlipPeak));
    let slip = vec![
        Series::new("s* (peak of µ(s))", t, &peak, 1.0, SIMULATED).width(2),
        Series::new("s_ref", t, tr.get(Channel::SlipRef), 1.0, REFERENCE),
        Series::new(
            "slip (estimated ŝ)",
            t,
            tr.get(Channel::SlipEst),
            1.0,
            ESTIMATE,
        ),
        Series::new("slip (real)", t, tr.get(Channel::Slip), 1.0, REAL),
    ];
    let mut panels = vec![
        Panel {
            title: "(a) belt and wheel speeds".into(),
            y_label: "speed (m/s)".into(),
            series: speeds,
            y_range: None,
        },
        Panel {
            title: "(b) brake pressures".into(),
            y_label: "pressure (bar)".into(),
            series: pressures,
            y_range: None,
        },
        Panel {
            title: format!(
                "(c) kind of road (ice {}, snow {}, wet {}, dry {})",
                tick(classes.centre(RoadClass::Ice)),
                tick(classes.centre(RoadClass::Snow)),
                tick(classes.centre(RoadClass::Wet)),
                tick(classes.centre(RoadClass::Dry))
            ),
            y_label: "road type (0 low µ … 1 high µ)".into(),
            series: road,
            y_range: Some((0.0, 1.0)),
        },
        Panel {
            title: "(d) slip".into(),
            y_label: "slip".into(),
            series: slip,
            y_range: Some((0.0, 1.0)),
        },
    ];
    if lateral {
        panels.extend(lateral_panels(o));
    }
    let mut markers = Vec::new();
    mu_jumps(o, EVENT, &mut markers);
    if let Some(tc) = cutout_time_s(o) {
        markers.push(Marker {
            t_s: tc,
            label: format!("ABS cut-out ({} m/s)", tick(o.scenario.cutout_speed_mps())),
            color: EVENT,
        });
    }
    let title = title(o, &format!("controller {}", o.summary.controller));
    // The time axis spans the bench's run; a simplified model that does not stop is cut there.
    let x_range = match (t.first(), t.last()) {
        (Some(&a), Some(&b)) => Some((a, b)),
        _ => None,
    };
    figure(stem, &title, &panels, 2, x_range, &markers)
}

/// Writes `stem.png` and `stem.svg` overlaying every controller: belt speed, wheel speed, slip and
/// caliper pressure.
pub(crate) fn overlay_figure(stem: &Path, outcomes: &[Outcome]) -> anyhow::Result<[PathBuf; 2]> {
    overlay_with(stem, outcomes, false)
}

/// [`overlay_figure`] for braking in a curve: belt speed, slip, lateral force Fy and µy of every
/// controller.
pub(crate) fn curve_overlay_figure(
    stem: &Path,
    outcomes: &[Outcome],
) -> anyhow::Result<[PathBuf; 2]> {
    overlay_with(stem, outcomes, true)
}

fn overlay_with(stem: &Path, outcomes: &[Outcome], lateral: bool) -> anyhow::Result<[PathBuf; 2]> {
    let bar = 1.0 / BAR_TO_PA;
    let series = |ch: Channel, scale: f64| -> Vec<Series> {
        outcomes
            .iter()
            .enumerate()
            .map(|(i, o)| {
                Series::new(
                    o.summary.controller.clone(),
                    o.trace.get(Channel::Time),
                    o.trace.get(ch),
                    scale,
                    PALETTE[i % PALETTE.len()],
                )
            })
            .collect()
    };
    let curve_panels = [
        Panel {
            title: "(a) belt speed".into(),
            y_label: "speed (m/s)".into(),
            series: series(Channel::BeltSpeed, 1.0),
            y_range: None,
        },
        Panel {
            title: "(b) slip".into(),
            y_label: "slip".into(),
            series: series(Channel::Slip, 1.0),
            y_range: Some((0.0, 1.0)),
        },
        Panel {
            title: "(c) lateral force Fy".into(),
            y_label: "force (kN)".into(),
            series: series(Channel::LateralForce, 1e-3),
            y_range: None,
        },
        Panel {
            title: "(d) side-force coefficient µy".into(),
            y_label: "µy".into(),
            series: series(Channel::MuY, 1.0),
            y_range: None,
        },
    ];
    let straight_panels = [
        Panel {
            title: "(a) belt speed".into(),
            y_label: "speed (m/s)".into(),
            series: series(Channel::BeltSpeed, 1.0),
            y_range: None,
        },
        Panel {
            title: "(b) wheel speed ω·re".into(),
            y_label: "speed (m/s)".into(),
            series: series(Channel::WheelSpeed, 1.0),
            y_range: None,
        },
        Panel {
            title: "(c) slip".into(),
            y_label: "slip".into(),
            series: series(Channel::Slip, 1.0),
            y_range: Some((0.0, 1.0)),
        },
        Panel {
            title: "(d) caliper pressure".into(),
            y_label: "pressure (bar)".into(),
            series: series(Channel::PressureCaliper, bar),
            y_range: None,
        },
    ];
    let panels = if lateral {
        curve_panels
    } else {
        straight_panels
    };
    let mut markers = Vec::new();
    for (i, o) in outcomes.iter().enumerate() {
        mu_jumps(o, EVENT, &mut markers);
        // Each controller's cut-out in its own colour (unlabelled: the legend gives the colour).
        if let Some(tc) = cutout_time_s(o) {
            markers.push(Marker {
                t_s: tc,
                label: String::new(),
                color: PALETTE[i % PALETTE.len()],
            });
        }
    }
    let title = outcomes.first().map_or_else(
        || "controllers compared".to_owned(),
        |o| {
            title(
                o,
                "controllers compared; dashed: µ jumps and each one's ABS cut-out",
            )
        },
    );
    figure(stem, &title, &panels, 2, None, &markers)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_peak_slip_is_not_drawn() {
        let p = interior_peaks(&[0.15, 1.0, 0.999, 0.4]);
        assert_eq!(p[0], 0.15);
        assert!(p[1].is_nan() && p[2].is_nan());
        assert_eq!(p[3], 0.4);
    }
}
