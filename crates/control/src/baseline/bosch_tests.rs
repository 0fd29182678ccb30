//! Unit tests of the Bosch baseline (kept apart to keep `bosch.rs` short).
use super::*;

#[test]
fn accel_filter_is_the_mean_of_the_last_n_samples_and_resets_on_nan() {
    let mut f = AccelFilter::new();
    assert_eq!(f.push(4.0, 3), 4.0);
    assert_eq!(f.push(8.0, 3), 6.0);
    assert_eq!(f.push(0.0, 3), 4.0);
    assert_eq!(f.push(2.0, 3), 10.0 / 3.0);
    assert_eq!(f.push(2.0, 1), 2.0);
    assert!(f.push(f64::NAN, 3).is_nan());
    assert_eq!(f.push(1.0, 3), 1.0);
    for _ in 0..20 {
        f.push(5.0, 8);
    }
    assert_eq!(f.push(5.0, 100), 5.0);
}

#[test]
fn filter_length_grows_with_speed() {
    let p = BoschParams::default();
    assert_eq!(p.accel_filter_len(10.0), 1);
    assert_eq!(p.accel_filter_len(27.2), 2);
    assert_eq!(p.accel_filter_len(45.0), 3);
    assert_eq!(p.accel_filter_len(1e9), 8);
    assert_eq!(p.accel_filter_len(f64::NAN), 1);
}

#[test]
fn validate_names_each_new_field() {
    let d = BoschParams::default;
    let bad: [(&str, BoschParams); 8] = [
        (
            "accel_filter_samples",
            BoschParams {
                accel_filter_samples: 0,
                ..d()
            },
        ),
        (
            "accel_filter_samples",
            BoschParams {
                accel_filter_samples: 9,
                ..d()
            },
        ),
        (
            "accel_filter_speed_mps",
            BoschParams {
                accel_filter_speed_mps: -1.0,
                ..d()
            },
        ),
        (
            "dump_step_fraction",
            BoschParams {
                dump_step_fraction: 0.0,
                ..d()
            },
        ),
        (
            "dump_interval_samples",
            BoschParams {
                dump_interval_samples: 0,
                ..d()
            },
        ),
        (
            "runaway_slip",
            BoschParams {
                runaway_slip: f64::NAN,
                ..d()
            },
        ),
        (
            "hold_timeout_s",
            BoschParams {
                hold_timeout_s: 0.0,
                ..d()
            },
        ),
        (
            "reapply_fraction",
            BoschParams {
                reapply_fraction: 1.5,
                ..d()
            },
        ),
    ];
    assert!(d().validate().is_ok());
    for (field, p) in bad {
        match p.validate() {
            Err(ControlError::InvalidParam { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: {other:?}"),
        }
    }
}
