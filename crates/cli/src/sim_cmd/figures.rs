//! The figures of a run (paper Figs. 13–16: belt speeds, pressures, road type, slip) and of a
//! comparison (overlays of every controller).

use std::path::{Path, PathBuf};

use absbench_core::units::BAR_TO_PA;
use absbench_sim::Channel;
use absbench_sim::metrics::RoadClass;

use super::Outcome;
use super::plot::{PALETTE, Panel, Series, figure};

/// Centre of the road block's output term for a road class (MODEL.md Table III).
fn class_centre(c: RoadClass) -> f64 {
    match c {
        RoadClass::Ice => 0.35,
        RoadClass::Snow => 0.45,
        RoadClass::Wet => 0.55,
        RoadClass::Dry => 0.70,
    }
}

/// Writes `stem.png` and `stem.svg`: (a) belt speeds: real (measured), simulated (the simplified model,
/// when given), estimated v̂, and the wheel's ω·re; (b) pressures; (c) road type against the true
/// surface's class; (d) slip with s_ref and s*.
pub(crate) fn run_figure(
    stem: &Path,
    o: &Outcome,
    simulated: Option<&Outcome>,
) -> anyhow::Result<[PathBuf; 2]> {
    let tr = &o.trace;
    let t = tr.get(Channel::Time);
    let bar = 1.0 / BAR_TO_PA;
    let mut speeds = vec![Series::new(
        "belt (real)",
        t,
        tr.get(Channel::BeltSpeedMeas),
        1.0,
        PALETTE[0],
    )];
    if !speeds[0].has_data() {
        speeds[0] = Series::new(
            "belt (real)",
            t,
            tr.get(Channel::BeltSpeed),
            1.0,
            PALETTE[0],
        );
    }
    if let Some(s) = simulated {
        speeds.push(Series::new(
            "belt (simulated)",
            s.trace.get(Channel::Time),
            s.trace.get(Channel::BeltSpeed),
            1.0,
            PALETTE[2],
        ));
    }
    speeds.push(Series::new(
        "belt (estimated)",
        t,
        tr.get(Channel::BeltSpeedEst),
        1.0,
        PALETTE[1],
    ));
    speeds.push(Series::new(
        "wheel ω·re",
        t,
        tr.get(Channel::WheelSpeed),
        1.0,
        PALETTE[4],
    ));
    let mut pressures = vec![
        Series::new(
            "driver demand",
            t,
            tr.get(Channel::PressureDemand),
            bar,
            PALETTE[5],
        ),
        Series::new("command", t, tr.get(Channel::PressureCmd), bar, PALETTE[3]),
        Series::new(
            "caliper (real)",
            t,
            tr.get(Channel::PressureCaliper),
            bar,
            PALETTE[0],
        ),
        Series::new(
            "measured",
            t,
            tr.get(Channel::PressureMeas),
            bar,
            PALETTE[7],
        ),
    ];
    if let Some(s) = simulated {
        pressures.push(Series::new(
            "caliper (simulated)",
            s.trace.get(Channel::Time),
            s.trace.get(Channel::PressureCaliper),
            bar,
            PALETTE[2],
        ));
    }
    let true_class: Vec<f64> = tr
        .get(Channel::MuPeak)
        .iter()
        .map(|&m| class_centre(RoadClass::of_peak_mu(m)))
        .collect();
    let road = vec![
        Series::new(
            "road type (controller)",
            t,
            tr.get(Channel::RoadType),
            1.0,
            PALETTE[1],
        ),
        Series::new("true surface class", t, &true_class, 1.0, PALETTE[0]),
    ];
    let slip = vec![
        Series::new("slip (real)", t, tr.get(Channel::Slip), 1.0, PALETTE[0]),
        Series::new(
            "slip (estimated)",
            t,
            tr.get(Channel::SlipEst),
            1.0,
            PALETTE[4],
        ),
        Series::new("s_ref", t, tr.get(Channel::SlipRef), 1.0, PALETTE[1]),
        Series::new("s* (peak)", t, tr.get(Channel::SlipPeak), 1.0, PALETTE[2]),
    ];
    let panels = [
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
            title: "(c) kind of road".into(),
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
    let title = format!("{}, controller {}", o.scenario.name, o.summary.controller);
    // The time axis spans the bench's run; a simplified model that does not stop is cut there.
    let x_range = match (t.first(), t.last()) {
        (Some(&a), Some(&b)) => Some((a, b)),
        _ => None,
    };
    figure(stem, &title, &panels, 2, x_range)
}

/// Writes `stem.png` and `stem.svg` overlaying every controller: belt speed, wheel speed, slip and
/// caliper pressure.
pub(crate) fn overlay_figure(stem: &Path, outcomes: &[Outcome]) -> anyhow::Result<[PathBuf; 2]> {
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
    let panels = [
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
    let name = outcomes
        .first()
        .map_or("comparison", |o| o.scenario.name.as_str());
    figure(
        stem,
        &format!("{name}: controllers compared"),
        &panels,
        2,
        None,
    )
}
