//! A run that fails halfway keeps what it has recorded.

use absbench_core::{BrakeCommand, Controller, Measurement, Signals};
use absbench_sim::{Channel, Runner, SimError};

use crate::util::{minimal, parse};

/// Passes the demand through, then returns NaN from t = 0.5 s on.
struct BreaksAtHalfSecond;

impl Controller for BreaksAtHalfSecond {
    fn name(&self) -> &'static str {
        "breaks"
    }
    fn reset(&mut self) {}
    fn step(&mut self, meas: &Measurement, _dt_s: f64, signals: &mut Signals) -> BrakeCommand {
        *signals = Signals::default();
        let p = if meas.t_s >= 0.5 {
            f64::NAN
        } else {
            meas.driver_demand_pa * 0.3
        };
        BrakeCommand { pressure_pa: p }
    }
}

#[test]
fn non_finite_command_stops_the_run_and_keeps_the_trace() {
    let s = parse(&minimal("dry-asphalt", "none", 27.2, 5.0)).unwrap();
    let runner = Runner::with_controller(
        &absbench_sim::RunPlan::new(&s).unwrap(),
        Box::new(BreaksAtHalfSecond),
    )
    .unwrap();
    let err = runner.run().unwrap_err();
    match err.error {
        SimError::NonFinite { t_s, channel } => {
            assert!((t_s - 0.5).abs() < 1e-9, "{t_s}");
            assert_eq!(channel, "pressure_cmd_pa");
        }
        other => panic!("unexpected error {other}"),
    }
    // 0 … 0.5 s at 1 kHz, plus the failing sample.
    let t = err.trace.get(Channel::Time);
    assert!(t.len() >= 500 && t.len() <= 502, "{}", t.len());
    assert!(t[t.len() - 1] <= 0.5 + 1e-9);
    assert!(
        err.trace
            .get(Channel::BeltSpeed)
            .iter()
            .all(|v| v.is_finite())
    );
    assert!(err.to_string().contains("t = 0.5"), "{err}");
}
