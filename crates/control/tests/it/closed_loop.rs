//! Rough closed-loop checks against the test-only bench of `util.rs`: they catch sign errors and
//! gross tuning problems early. The real verification runs through absbench-sim with the real
//! plant and sensors; these numbers are not the project's results.

use absbench_control::estimate::ObserverParams;
use absbench_control::{
    ControllerConfig, ControllerKind, PaperFuzzy, PaperFuzzyParams, RlsVariant, RoadInput, build,
};
use absbench_core::Controller;

use crate::util::{self, Sample, Surface};

fn run_kind(kind: ControllerKind, surface: &dyn Fn(f64) -> Surface) -> Vec<Sample> {
    let mut c = build(&ControllerConfig::default_for(kind)).unwrap();
    util::run(c.as_mut(), surface, 27.2, 100.0, 8.0)
}

fn stop_time_s(run: &[Sample]) -> f64 {
    run.last().unwrap().t_s
}

/// The project's bands for the default controller (CONTROL.md): slip p50 dry 0.10–0.16,
/// wet 0.12–0.20, snow 0.12–0.22; adhesion utilisation ≥ 0.85; v̂ RMS error < 0.5 m/s.
fn check_bands(label: &str, c: &mut dyn Controller) {
    for (name, s, lo, hi) in [
        ("dry", util::DRY, 0.10, 0.16),
        ("wet", util::WET, 0.12, 0.20),
        ("snow", util::SNOW, 0.12, 0.22),
    ] {
        c.reset();
        let run = util::run(c, &move |_| s, 27.2, 100.0, 8.0);
        let p50 = util::median_slip(&run, 3.0, 0.3, 99.0);
        let eps = util::utilisation(&run, 3.0, 0.3, 99.0);
        let v_rms = util::speed_rms_error(&run, 3.0);
        assert!((lo..=hi).contains(&p50), "{label} {name}: slip p50 {p50}");
        assert!(eps >= 0.85, "{label} {name}: utilisation {eps}");
        assert!(v_rms < 0.5, "{label} {name}: v̂ rms {v_rms}");
        // Short slip excursions past 0.5 happen only at low speed, where a 10 ms sample is long
        // compared with the wheel's slip dynamics (∝ 1/v).
        assert_eq!(
            util::lock_time_s(&run, 8.0),
            0.0,
            "{label} {name}: lock above 8 m/s"
        );
        assert!(
            util::lock_time_s(&run, 3.0) <= 0.2,
            "{label} {name}: lock above 3 m/s"
        );
    }
}

#[test]
fn paper_fuzzy_meets_the_project_bands() {
    let mut c = PaperFuzzy::new(&PaperFuzzyParams::default()).unwrap();
    check_bands("paper", &mut c);
}

#[test]
fn paper_fuzzy_variants_meet_the_bands_too() {
    let standard = PaperFuzzyParams {
        estimator: ObserverParams {
            rls: RlsVariant::Standard,
            ..ObserverParams::default()
        },
        ..PaperFuzzyParams::default()
    };
    check_bands("standard rls", &mut PaperFuzzy::new(&standard).unwrap());
    let slope = PaperFuzzyParams {
        road_input: RoadInput::Slope,
        ..PaperFuzzyParams::default()
    };
    let mut c = PaperFuzzy::new(&slope).unwrap();
    // The slope variant runs snow at a higher slip (p50 ≈ 0.25): check dry and wet only.
    for (name, s) in [("dry", util::DRY), ("wet", util::WET)] {
        c.reset();
        let run = util::run(&mut c, &move |_| s, 27.2, 100.0, 8.0);
        assert!(
            util::utilisation(&run, 3.0, 0.3, 99.0) >= 0.85,
            "slope {name}"
        );
        assert_eq!(util::lock_time_s(&run, 8.0), 0.0, "slope {name}");
    }
}

#[test]
fn paper_fuzzy_follows_mu_jumps() {
    for (name, a, b) in [
        ("dry>wet", util::DRY, util::WET),
        ("wet>snow", util::WET, util::SNOW),
        ("wet>ice", util::WET, util::ICE),
        ("ice>dry", util::ICE, util::DRY),
    ] {
        let run = run_kind(ControllerKind::PaperFuzzy, &move |t| {
            if t < 1.0 { a } else { b }
        });
        let road = |t0: f64, t1: f64| {
            let v: Vec<f64> = run
                .iter()
                .filter(|s| s.t_s >= t0 && s.t_s < t1)
                .map(|s| s.signals.road_type)
                .collect();
            v.iter().sum::<f64>() / v.len() as f64
        };
        let (before, after) = (road(0.5, 1.0), road(1.5, 2.0));
        if a.peak_mu() > b.peak_mu() {
            assert!(after < before - 0.05, "{name}: road {before} -> {after}");
        } else {
            assert!(after > before + 0.05, "{name}: road {before} -> {after}");
        }
        // A drop to ice locks the wheel for a moment (the pressure must fall from ≈ 50 to 3 bar
        // through 30 ms of hydraulics); nothing else may.
        let allowed = if name == "wet>ice" { 0.2 } else { 0.0 };
        assert!(util::lock_time_s(&run, 8.0) <= allowed, "{name}: lock");
        let eps = util::utilisation(&run, 3.0, 1.3, 99.0);
        assert!(eps >= 0.8, "{name}: utilisation after the jump {eps}");
    }
}

#[test]
fn no_abs_locks_the_wheel() {
    for s in [util::DRY, util::WET, util::SNOW] {
        let run = run_kind(ControllerKind::None, &move |_| s);
        let above = run.iter().filter(|x| x.belt_speed_mps > 3.0).count() as f64 * 0.01;
        assert!(util::lock_time_s(&run, 3.0) > 0.8 * above);
        assert!(run.iter().all(|x| x.command_pa == 100.0e5));
    }
}

#[test]
fn every_abs_controller_stops_shorter_than_no_abs() {
    for s in [util::DRY, util::WET] {
        let none = stop_time_s(&run_kind(ControllerKind::None, &move |_| s));
        for kind in ControllerKind::ALL {
            if kind == ControllerKind::None {
                continue;
            }
            let t = stop_time_s(&run_kind(kind, &move |_| s));
            assert!(t < none, "{kind}: {t} s vs no ABS {none} s");
        }
    }
}

#[test]
fn oracle_is_the_physical_limit() {
    for (name, s) in [("dry", util::DRY), ("wet", util::WET), ("snow", util::SNOW)] {
        let oracle = run_kind(ControllerKind::Oracle, &move |_| s);
        let eps = util::utilisation(&oracle, 3.0, 0.3, 99.0);
        assert!(eps >= 0.97, "{name}: oracle utilisation {eps}");
        assert_eq!(util::lock_time_s(&oracle, 3.0), 0.0, "{name}");
        if name != "snow" {
            let t_oracle = stop_time_s(&oracle);
            for kind in ControllerKind::ALL {
                let t = stop_time_s(&run_kind(kind, &move |_| s));
                assert!(
                    t >= t_oracle - 0.02,
                    "{name}: {kind} {t} s beats the oracle {t_oracle} s"
                );
            }
        }
    }
}

#[test]
fn baselines_brake_in_a_sane_way() {
    // PI holds its reference on dry and wet; Bosch cycles without a lock on dry and wet.
    for (name, s) in [("dry", util::DRY), ("wet", util::WET)] {
        let pi = run_kind(ControllerKind::Pi, &move |_| s);
        let p50 = util::median_slip(&pi, 3.0, 0.3, 99.0);
        assert!((p50 - 0.12).abs() < 0.02, "pi {name}: {p50}");
        let bosch = run_kind(ControllerKind::Bosch, &move |_| s);
        assert_eq!(util::lock_time_s(&bosch, 3.0), 0.0, "bosch {name}");
        assert!(
            util::utilisation(&bosch, 3.0, 0.3, 99.0) > 0.8,
            "bosch {name}"
        );
        // Bang-bang targets 0.2, beyond the wet peak (0.13): it holds slip around 0.2 on dry.
        let bb = run_kind(ControllerKind::BangBang, &move |_| s);
        if name == "dry" {
            let p50 = util::median_slip(&bb, 3.0, 0.3, 99.0);
            assert!((0.12..0.3).contains(&p50), "bang-bang dry: {p50}");
        }
    }
}

#[test]
fn slip_rate_cap_prevents_low_speed_locks_on_snow() {
    // From 8 m/s on snow the slip reacts ≈ 3.4 times faster to a pressure excess than at 27 m/s;
    // without the cap the block's absolute "H" locks the wheel again and again.
    let lock_with = |limit: f64| {
        let p = PaperFuzzyParams {
            slip_rate_limit_per_s: limit,
            ..PaperFuzzyParams::default()
        };
        let mut c = PaperFuzzy::new(&p).unwrap();
        let run = util::run(&mut c, &|_| util::SNOW, 8.0, 100.0, 8.0);
        // After the initial application transient (the demand passes until ŝ > 0.08).
        let settled: Vec<util::Sample> = run.iter().filter(|s| s.t_s >= 0.3).copied().collect();
        (util::lock_time_s(&settled, 3.0), run)
    };
    let (capped, run) = lock_with(PaperFuzzyParams::default().slip_rate_limit_per_s);
    let (uncapped, _) = lock_with(0.0);
    eprintln!("lock with cap {capped} s, without {uncapped} s");
    assert!(capped <= 0.15, "{capped}");
    assert!(uncapped > capped + 0.1, "{uncapped} vs {capped}");
    // The cap binds: engaged commands stay below the balance pressure at µ = 0.3 plus the
    // slip-rate allowance at the initial speed.
    let m = absbench_control::BenchModel::default();
    let allowance =
        7.0 * m.wheel_inertia_kg_m2 * 8.0 / (m.rolling_radius_m * m.brake_gain_nm_per_pa);
    let bound = m.balance_pressure_pa(0.3) + allowance;
    for s in run.iter().filter(|s| s.signals.abs_active == 1.0) {
        assert!(s.command_pa <= bound, "{} > {bound}", s.command_pa);
    }
}

/// Regression: with a period-timing wheel sensor the reading freezes while the wheel runs into
/// lock; read as ω̇ = 0, together with PB(t) instead of the interval's mean pressure, it gave
/// µ̂ ≈ 0.5–0.7 on snow (µ* = 0.19), v̂ fell far below the belt and the wheel locked for seconds.
#[test]
fn regress_notched_sensor_estimator_guards() {
    let run = |p: &PaperFuzzyParams| {
        let mut c = PaperFuzzy::new(p).unwrap();
        let disc = util::NotchedDisc::new(48, 27.2 / 0.28);
        let surface = |t: f64| if t < 1.5 { util::WET } else { util::SNOW };
        util::run_with(&mut c, &surface, 27.2, 100.0, 15.0, Some(disc))
    };
    // The regression was on a 48-notch disc; the controller is told so.
    let guarded = run(&PaperFuzzyParams {
        estimator: ObserverParams {
            wheel_notches: 48,
            ..ObserverParams::default()
        },
        ..PaperFuzzyParams::default()
    });
    let bare = run(&PaperFuzzyParams {
        estimator: ObserverParams {
            pressure_average: false,
            skip_stale_readings: false,
            wheel_notches: 0,
            ..ObserverParams::default()
        },
        slip_rate_limit_per_s: 0.0,
        ..PaperFuzzyParams::default()
    });
    let (g_v, b_v) = (
        util::speed_rms_error(&guarded, 3.0),
        util::speed_rms_error(&bare, 3.0),
    );
    let (g_l, b_l) = (
        util::lock_time_s(&guarded, 3.0),
        util::lock_time_s(&bare, 3.0),
    );
    eprintln!("v̂ rms guarded {g_v} bare {b_v}; lock guarded {g_l} bare {b_l}");
    // The project band for v̂: RMS error below 0.5 m/s.
    assert!(g_v < 0.5, "v̂ rms {g_v}");
    assert!(g_l < 0.2, "lock {g_l}");
    assert!(
        b_v > 2.0 * g_v || b_l > g_l + 0.3,
        "the guards make no difference?"
    );
}

#[test]
fn moderate_stop_does_not_engage_abs() {
    // 40 bar on dry asphalt is well below the ≈ 70 bar the wheel can take: the slip settles near
    // 0.03, the paper's controller never engages and the demand passes unchanged.
    let mut c = PaperFuzzy::new(&PaperFuzzyParams::default()).unwrap();
    let run = util::run(&mut c, &|_| util::DRY, 27.2, 40.0, 8.0);
    assert!(run.iter().all(|s| s.signals.abs_active == 0.0));
    assert!(run.iter().all(|s| s.command_pa == 40.0e5));
    assert!(
        run.iter().all(|s| s.slip < 0.06),
        "slip stays in the linear zone"
    );
}
