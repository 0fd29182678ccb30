//! A user may replace either fuzzy block with their own file; bad files give clear errors.

use std::io::Write;

use absbench_control::{
    ControlError, ControllerConfig, PaperFuzzy, PaperFuzzyParams, build, shipped,
};
use absbench_core::{Controller, Measurement, Signals, units::BAR_TO_PA};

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
