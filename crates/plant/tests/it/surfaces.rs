//! Friction-curve files and surface schedules through the bench.

use absbench_core::units::G_MPS2;
use absbench_plant::{
    Bench, BenchConfig, BrakeModel, PlantError, Road, SegmentStart, SensorParams, SurfaceSchedule,
    SurfaceSegment, TabulatedCurve,
};
use std::io::Write;
use std::path::Path;

#[test]
fn the_shipped_measured_curve_loads_with_its_peak_near_0_15() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../surfaces/imma-belt-measured.csv");
    let t = TabulatedCurve::from_csv_path(&path).unwrap();
    let (s, mu) = t.peak();
    assert!((s - 0.15).abs() < 0.011, "{s}");
    assert!((mu - 1.0).abs() < 0.02, "{mu}");
    assert!(t.slips().len() >= 25);
    assert!(t.mu(1.0) > 0.6 && t.mu(1.0) < 0.9);
}

#[test]
fn a_missing_file_names_the_file() {
    let e = TabulatedCurve::from_csv_path(Path::new("/no/such/belt.csv")).unwrap_err();
    assert!(matches!(e, PlantError::Io { .. }));
    assert!(e.to_string().contains("/no/such/belt.csv"), "{e}");
}

#[test]
fn malformed_files_name_the_file_and_line() {
    let cases = [
        ("slip,mu\n0,0\n0.1,abc\n", ":3:", "not a number"),
        (
            "slip,mu\n0,0\n0.2,1.0\n0.15,1.1\n",
            ":4:",
            "strictly increasing",
        ),
        (
            "# c\nslip,mu\n0,0\n0.2,-1.0\n",
            ":4:",
            "mu -1 must be finite and in [0, 3]",
        ),
        (
            "slip,mu\n0,0\n0.1,1e300\n",
            ":3:",
            "mu 1e300 must be finite and in [0, 3]",
        ),
        (
            "slip,mu\n0,0\n0.1,0.5\n0.2,50\n",
            ":4:",
            "mu 50 must be finite and in [0, 3]",
        ),
        ("slip,mu\n0.5,1.0\n", ": ", "at least 2"),
        ("mu,slip\n", ":1:", "header"),
        (
            "slip,mu\n0,0\n1.5,0.7\n",
            ":3:",
            "slip 1.5 must be finite and in [0, 1]",
        ),
    ];
    for (text, line, what) in cases {
        let mut f = tempfile::NamedTempFile::new().unwrap();
        f.write_all(text.as_bytes()).unwrap();
        let e = TabulatedCurve::from_csv_path(f.path())
            .unwrap_err()
            .to_string();
        let name = f.path().display().to_string();
        assert!(e.starts_with(&format!("{name}{line}")), "{e}");
        assert!(e.contains(what), "{e}");
    }
}

#[test]
fn a_mu_jump_by_distance_changes_the_deceleration_where_it_should() {
    let c = BenchConfig {
        brake: BrakeModel::Ideal,
        sensors: SensorParams::ideal(),
        surface: SurfaceSchedule::new(vec![
            SurfaceSegment::new(
                SegmentStart::Distance(0.0),
                Road::DryAsphalt.burckhardt(),
                "dry",
            ),
            SurfaceSegment::new(
                SegmentStart::Distance(20.0),
                Road::Snow.burckhardt(),
                "snow",
            ),
        ])
        .unwrap(),
        ..BenchConfig::default()
    };
    let max = c.params.max_pressure_pa;
    let mut b = Bench::new(c).unwrap();
    let dry_locked = Road::DryAsphalt.burckhardt().mu(1.0);
    let snow_locked = Road::Snow.burckhardt().mu(1.0);
    let mut seen_snow = false;
    for _ in 0..100_000 {
        b.step(max);
        let s = *b.state();
        if s.belt_distance_m < 19.9 && s.t_s > 0.2 {
            assert_eq!(s.segment, 0);
            assert!((s.belt_decel_mps2 - dry_locked * G_MPS2).abs() < 1e-9);
        } else if s.belt_distance_m >= 20.0 {
            seen_snow = true;
            assert_eq!(s.segment, 1);
            assert!((s.belt_decel_mps2 - snow_locked * G_MPS2).abs() < 1e-9);
            assert!((s.peak_mu - Road::Snow.burckhardt().peak().1).abs() < 1e-12);
            break;
        }
    }
    assert!(seen_snow);
}

#[test]
fn a_time_ramp_blends_mu_and_peak_continuously() {
    let c = BenchConfig {
        brake: BrakeModel::Ideal,
        sensors: SensorParams::ideal(),
        surface: SurfaceSchedule::new(vec![
            SurfaceSegment::new(
                SegmentStart::Time(0.0),
                Road::WetAsphalt.burckhardt(),
                "wet",
            ),
            SurfaceSegment {
                ramp: 0.5,
                ..SurfaceSegment::new(SegmentStart::Time(0.5), Road::Snow.burckhardt(), "snow")
            },
        ])
        .unwrap(),
        ..BenchConfig::default()
    };
    let max = c.params.max_pressure_pa;
    let mut b = Bench::new(c).unwrap();
    let mut prev_peak = f64::NAN;
    let (wet, snow) = (Road::WetAsphalt.burckhardt(), Road::Snow.burckhardt());
    for _ in 0..12_000 {
        b.step(max);
        let s = *b.state();
        if s.t_s > 0.5 && s.t_s < 1.0 {
            let w = (s.t_s - 0.5) / 0.5;
            assert!((s.surface_weight - w).abs() < 1e-9);
            let mu = (1.0 - w) * wet.mu(1.0) + w * snow.mu(1.0);
            assert!((s.mu - mu).abs() < 1e-9, "{s:?}");
            // The blended peak falls smoothly from wet to snow.
            if prev_peak.is_finite() {
                assert!(s.peak_mu <= prev_peak + 1e-12 && prev_peak - s.peak_mu < 1e-3);
            }
            prev_peak = s.peak_mu;
        }
    }
    assert!((prev_peak - snow.peak().1).abs() < 1e-3);
}
