//! A user may replace either fuzzy block with their own file; bad files give clear errors, files
//! of the wrong shape for their role are refused, and a block's faults are flagged.

use std::io::Write;

use absbench_control::{
    ControlError, ControllerConfig, PaperFuzzy, PaperFuzzyParams, RoadInput, build, shipped,
};
use absbench_core::{Controller, Measurement, Signals, fault, units::BAR_TO_PA};

fn write_tmp(text: &str) -> tempfile::NamedTempFile {
    let mut f = tempfile::Builder::new().suffix(".fis").tempfile().unwrap();
    f.write_all(text.as_bytes()).unwrap();
    f
}

#[test]
fn user_pressure_block_replaces_the_shipped_one() {
    // Same file, but "H" moved down to 20–30 bar: an engaged controller with e > 0 now commands
    // about 25 bar instead of about 75.
    let text = shipped::PRESSURE_FIS.replace(
        "MF5='H':'trapmf',[40 80 100 120]",
        "MF5='H':'trapmf',[20 24 26 30]",
    );
    assert_ne!(text, shipped::PRESSURE_FIS);
    let file = write_tmp(&text);
    let params = PaperFuzzyParams {
        pressure_fis: Some(file.path().to_path_buf()),
        ..PaperFuzzyParams::default()
    };
    let mut user = PaperFuzzy::new(&params).unwrap();
    let mut stock = PaperFuzzy::new(&PaperFuzzyParams::default()).unwrap();
    let u = user.pressure_block_bar(0.1, 0.0);
    let s = stock.pressure_block_bar(0.1, 0.0);
    approx::assert_abs_diff_eq!(u, 25.0, epsilon = 0.5);
    assert!(s > 60.0, "{s}");
    // Through the whole controller as well.
    let mut sig = Signals::default();
    let m0 = Measurement {
        wheel_omega_rad_s: 97.0,
        driver_demand_pa: 100.0 * BAR_TO_PA,
        ..Measurement::default()
    };
    user.step(&m0, 0.01, &mut sig);
    let m1 = Measurement {
        wheel_omega_rad_s: 97.0 * 0.85,
        brake_pressure_pa: 60.0 * BAR_TO_PA,
        ..m0
    };
    user.step(&m1, 0.01, &mut sig);
    assert_eq!(sig.abs_active, 1.0);
    assert!(
        sig.pressure_block_pa < 40.0 * BAR_TO_PA,
        "{}",
        sig.pressure_block_pa
    );
}

#[test]
fn user_road_block_replaces_the_shipped_one() {
    // Every road output term at 0.1: road type ≈ 0.1 everywhere.
    let mut text = shipped::ROAD_TYPE_FIS.to_string();
    for (name, mf) in [
        ("ice", "[0.25 0.35 0.45]"),
        ("snow", "[0.35 0.45 0.55]"),
        ("wet", "[0.52 0.62 0.72]"),
        ("dry", "[0.55 0.7 0.85]"),
    ] {
        text = text.replace(
            &format!("='{name}':'trimf',{mf}"),
            &format!("='{name}':'trimf',[0 0.1 0.2]"),
        );
    }
    let file = write_tmp(&text);
    let params = PaperFuzzyParams {
        road_fis: Some(file.path().to_path_buf()),
        ..PaperFuzzyParams::default()
    };
    let mut c = PaperFuzzy::new(&params).unwrap();
    approx::assert_abs_diff_eq!(c.road_type(1.2, 0.3), 0.1, epsilon = 1e-6);
}

#[test]
fn missing_file_names_the_path() {
    let params = PaperFuzzyParams {
        road_fis: Some("/nonexistent/road.fis".into()),
        ..PaperFuzzyParams::default()
    };
    let err = build(&ControllerConfig::PaperFuzzy(params)).err().unwrap();
    assert!(matches!(err, ControlError::FisLoad { .. }), "{err:?}");
    assert!(err.to_string().contains("/nonexistent/road.fis"), "{err}");
}

#[test]
fn malformed_file_names_the_path_and_the_line() {
    let text = shipped::PRESSURE_FIS.replace(
        "MF3='Z':'trimf',[-0.04 0 0.04]",
        "MF3='Z':'trimf',[-0.04 zero]",
    );
    let bad_line = text.lines().position(|l| l.contains("zero]")).unwrap() + 1;
    let file = write_tmp(&text);
    let params = PaperFuzzyParams {
        pressure_fis: Some(file.path().to_path_buf()),
        ..PaperFuzzyParams::default()
    };
    let err = PaperFuzzy::new(&params).err().unwrap();
    let msg = err.to_string();
    assert!(msg.contains(&file.path().display().to_string()), "{msg}");
    assert!(
        msg.contains(&bad_line.to_string()),
        "line {bad_line} not in: {msg}"
    );
    if let ControlError::FisLoad { source, .. } = &err {
        assert_eq!(source.line(), Some(bad_line));
    } else {
        panic!("{err:?}");
    }
}

#[test]
fn wrong_shape_is_rejected() {
    let one_input = "[System]\nName='x'\nType='mamdani'\nNumInputs=1\nNumOutputs=1\nNumRules=1\n\
        AndMethod='min'\nOrMethod='max'\nImpMethod='min'\nAggMethod='max'\nDefuzzMethod='centroid'\n\
        [Input1]\nName='a'\nRange=[0 1]\nNumMFs=1\nMF1='t':'trimf',[0 0.5 1]\n\
        [Output1]\nName='y'\nRange=[0 1]\nNumMFs=1\nMF1='t':'trimf',[0 0.5 1]\n\
        [Rules]\n1, 1 (1) : 1\n";
    let file = write_tmp(one_input);
    let params = PaperFuzzyParams {
        road_fis: Some(file.path().to_path_buf()),
        ..PaperFuzzyParams::default()
    };
    let err = PaperFuzzy::new(&params).err().unwrap();
    assert!(
        matches!(
            err,
            ControlError::FisShape {
                block: "road-type",
                ..
            }
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("2 inputs"), "{err}");
}

#[test]
fn bad_parameters_name_the_field() {
    let params = PaperFuzzyParams {
        estimator: absbench_control::estimate::ObserverParams {
            forgetting: 1.5,
            ..Default::default()
        },
        ..PaperFuzzyParams::default()
    };
    let err = PaperFuzzy::new(&params).err().unwrap();
    assert!(err.to_string().contains("forgetting"), "{err}");
    let params = PaperFuzzyParams {
        cutout_speed_mps: f64::NAN,
        ..PaperFuzzyParams::default()
    };
    let err = build(&ControllerConfig::PaperFuzzy(params)).err().unwrap();
    assert!(err.to_string().contains("cutout_speed_mps"), "{err}");
}

fn shipped_file(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fis")
        .join(name)
}

fn shape_error(params: &PaperFuzzyParams) -> (String, &'static str, String) {
    match PaperFuzzy::new(params).expect_err("refused") {
        ControlError::FisShape {
            path,
            block,
            reason,
        } => (path.display().to_string(), block, reason),
        other => panic!("{other:?}"),
    }
}

#[test]
fn swapped_files_are_refused_naming_the_file_and_the_reason() {
    let road = shipped_file("road_type.fis");
    let pressure = shipped_file("pressure.fis");
    // Swapped: each block refuses the other's file.
    let params = PaperFuzzyParams {
        road_fis: Some(pressure.clone()),
        pressure_fis: Some(road.clone()),
        ..PaperFuzzyParams::default()
    };
    let (path, block, reason) = shape_error(&params);
    assert_eq!(block, "road-type");
    assert_eq!(path, pressure.display().to_string());
    assert!(reason.contains("must lie inside [0 1]"), "{reason}");
    let msg = PaperFuzzy::new(&params).err().unwrap().to_string();
    assert!(
        msg.contains("pressure.fis") && msg.contains("road-type"),
        "{msg}"
    );
    let params = PaperFuzzyParams {
        pressure_fis: Some(road.clone()),
        ..PaperFuzzyParams::default()
    };
    let (path, block, reason) = shape_error(&params);
    assert_eq!(block, "pressure");
    assert_eq!(path, road.display().to_string());
    assert!(reason.contains("at least 10 bar"), "{reason}");
    assert!(reason.contains("0 strictly inside"), "{reason}");
    // The slip file in the slope variant, and the slope file in the slip variant.
    let params = PaperFuzzyParams {
        road_input: RoadInput::Slope,
        road_fis: Some(road.clone()),
        ..PaperFuzzyParams::default()
    };
    let (_, _, reason) = shape_error(&params);
    assert!(reason.contains("slope"), "{reason}");
    let params = PaperFuzzyParams {
        road_fis: Some(shipped_file("road_type_slope.fis")),
        ..PaperFuzzyParams::default()
    };
    let (_, _, reason) = shape_error(&params);
    assert!(reason.contains("slip fraction"), "{reason}");
    // In-memory systems are checked too.
    let r = absbench_fuzzy::Fis::parse(shipped::ROAD_TYPE_FIS).unwrap();
    let p = absbench_fuzzy::Fis::parse(shipped::PRESSURE_FIS).unwrap();
    assert!(PaperFuzzy::from_fis(&PaperFuzzyParams::default(), p.clone(), r.clone()).is_err());
    assert!(PaperFuzzy::from_fis(&PaperFuzzyParams::default(), r, p).is_ok());
}

#[test]
fn a_pressure_block_in_pascal_is_refused() {
    let text = shipped::PRESSURE_FIS
        .replace("Range=[-5 120]", "Range=[-5e5 1.2e7]")
        .replace("[40 80 100 120]", "[4e6 8e6 1e7 1.2e7]");
    let file = write_tmp(&text);
    let params = PaperFuzzyParams {
        pressure_fis: Some(file.path().to_path_buf()),
        ..PaperFuzzyParams::default()
    };
    let (path, block, reason) = shape_error(&params);
    assert_eq!(block, "pressure");
    assert_eq!(path, file.path().display().to_string());
    assert!(reason.contains("not Pa"), "{reason}");
}

/// A two-input Sugeno system with the given ranges and rule outputs (`constant` or `linear`
/// parameter lists), one don't-care rule per output term, so that every rule always fires.
fn sugeno(ranges: [&str; 3], outputs: &[&str]) -> String {
    let mut t = format!(
        "[System]\nName='hostile'\nType='sugeno'\nNumInputs=2\nNumOutputs=1\nNumRules={n}\n\
         AndMethod='min'\nOrMethod='max'\nImpMethod='prod'\nAggMethod='sum'\nDefuzzMethod='wtsum'\n\
         [Input1]\nName='a'\nRange={}\nNumMFs=1\nMF1='t':'trimf',[-10 0 10]\n\
         [Input2]\nName='b'\nRange={}\nNumMFs=1\nMF1='t':'trimf',[-10 0 10]\n\
         [Output1]\nName='y'\nRange={}\nNumMFs={n}\n",
        ranges[0],
        ranges[1],
        ranges[2],
        n = outputs.len()
    );
    for (k, o) in outputs.iter().enumerate() {
        t += &format!("MF{}='z{}':{o}\n", k + 1, k + 1);
    }
    t += "[Rules]\n";
    for k in 0..outputs.len() {
        t += &format!("0 0, {} (1) : 1\n", k + 1);
    }
    t
}

const PRESSURE_RANGES: [&str; 3] = ["[-1 0.3]", "[-1 1]", "[-5 120]"];

/// Steps a controller built with the given files through a braking start (ABS engages on the
/// second sample) and returns the signals of every step.
fn steps(road: Option<&str>, pressure: Option<&str>) -> Vec<Signals> {
    let road_file = road.map(write_tmp);
    let pressure_file = pressure.map(write_tmp);
    let params = PaperFuzzyParams {
        road_fis: road_file.as_ref().map(|f| f.path().to_path_buf()),
        pressure_fis: pressure_file.as_ref().map(|f| f.path().to_path_buf()),
        ..PaperFuzzyParams::default()
    };
    let mut c = PaperFuzzy::new(&params).unwrap();
    let mut out = Vec::new();
    for k in 0..5 {
        let mut sig = Signals::default();
        let m = Measurement {
            t_s: k as f64 * 0.01,
            wheel_omega_rad_s: if k == 0 { 97.0 } else { 97.0 * 0.85 },
            brake_pressure_pa: 40.0 * BAR_TO_PA,
            driver_demand_pa: 100.0 * BAR_TO_PA,
            ..Measurement::default()
        };
        let cmd = c.step(&m, 0.01, &mut sig).pressure_pa;
        assert!(
            cmd.is_finite() && (0.0..=100.0 * BAR_TO_PA).contains(&cmd),
            "{cmd}"
        );
        out.push(sig);
    }
    out
}

#[test]
fn the_shipped_blocks_raise_no_fuzzy_fault() {
    let mask = fault::FUZZY_NO_RULE_FIRED | fault::FUZZY_NON_FINITE | fault::FUZZY_SATURATED;
    for sig in steps(None, None) {
        assert_eq!(sig.fault & mask, 0, "{sig:?}");
    }
}

#[test]
fn a_pressure_block_of_a_million_bar_is_clamped_and_flagged() {
    let text = sugeno(PRESSURE_RANGES, &["'constant',[1e6]"]);
    let sig = steps(None, Some(&text));
    for s in &sig {
        assert_ne!(s.fault & fault::FUZZY_SATURATED, 0, "{s:?}");
        assert_eq!(
            s.pressure_block_pa,
            120.0 * BAR_TO_PA,
            "clamped to the range"
        );
    }
}

#[test]
fn a_road_type_outside_its_range_is_clamped_and_flagged() {
    let text = sugeno(["[0 1.5]", "[0 1]", "[0 1]"], &["'constant',[1.7]"]);
    for s in steps(Some(&text), None) {
        assert_ne!(s.fault & fault::FUZZY_SATURATED, 0, "{s:?}");
        assert_eq!(s.road_type, 1.0);
    }
}

#[test]
fn a_block_that_fires_no_rule_is_flagged() {
    // The only rule needs e near 0.3 and de near 1: it never fires in a braking start.
    let text = shipped::PRESSURE_FIS
        .replace("NumRules=9", "NumRules=1")
        .split("[Rules]")
        .next()
        .unwrap()
        .to_string()
        + "[Rules]\n5 3, 5 (1) : 1\n";
    let text = text
        .replace("[0.08 0.2 0.3 0.3]", "[0.29 0.3 0.3 0.3]")
        .replace("[0 0.02 1 1]", "[0.99 1 1 1]");
    let sig = steps(None, Some(&text));
    for s in &sig {
        assert_ne!(s.fault & fault::FUZZY_NO_RULE_FIRED, 0, "{s:?}");
        // The midpoint of [-5 120]: what MATLAB returns, not an answer.
        assert_eq!(s.pressure_block_pa, 57.5 * BAR_TO_PA);
    }
}

#[test]
fn a_non_finite_sugeno_output_is_flagged() {
    // Two always-firing rules of 1.7e308 bar: their weighted sum overflows to +inf.
    let inf = sugeno(
        PRESSURE_RANGES,
        &["'constant',[1.7e308]", "'constant',[1.7e308]"],
    );
    // Two linear outputs that overflow to +inf and -inf at e = 0.21 (their sum is NaN).
    let nan = sugeno(
        PRESSURE_RANGES,
        &[
            "'linear',[-1.7e308 0 -1.7e308]",
            "'linear',[1.7e308 0 1.7e308]",
        ],
    );
    let sig = steps(None, Some(&inf));
    for s in &sig {
        assert_eq!(s.pressure_block_pa, f64::INFINITY);
        assert_ne!(s.fault & fault::FUZZY_NON_FINITE, 0, "inf: {s:?}");
    }
    // The first sample only: e = 0.3 · road type − 0 there (later e falls below the overflow).
    let s = steps(None, Some(&nan))[0];
    assert!(s.pressure_block_pa.is_nan(), "{s:?}");
    assert_ne!(s.fault & fault::FUZZY_NON_FINITE, 0, "NaN: {s:?}");
}

#[test]
fn a_negative_slip_still_fires_the_road_type_block() {
    // The wheel speeding up (read as faster than the belt estimate): ŝ < 0, below the shipped
    // block's slip range, whose 'zero' term starts at 0. The slip is clamped into the range, so
    // a rule still fires.
    let mut c = PaperFuzzy::new(&PaperFuzzyParams::default()).unwrap();
    let mut sig = Signals::default();
    let mut negative = 0;
    for k in 0..30 {
        let m = Measurement {
            t_s: k as f64 * 0.01,
            wheel_omega_rad_s: 40.0 * (1.0 + 0.01 * k as f64),
            driver_demand_pa: 20.0 * BAR_TO_PA,
            ..Measurement::default()
        };
        c.step(&m, 0.01, &mut sig);
        negative += usize::from(sig.slip_est < 0.0);
        assert_eq!(sig.fault & fault::FUZZY_NO_RULE_FIRED, 0, "k {k}: {sig:?}");
    }
    assert!(negative > 10, "the test needs ŝ < 0 ({negative} samples)");
}
