//! The supervisor during the test: its own thread and period, watching the frame age, the
//! readings' plausibility, the controller's fault flags and the control steps' overruns; it raises
//! a fault through the [`FaultCell`](crate::fault::FaultCell) and the control thread goes fail-safe at its next step.

use std::sync::atomic::Ordering;

use absbench_link::BenchDescription;

use crate::fault::{Fault, FaultKind};
use crate::shared::{Shared, reading};

/// Supervisor period, s (a design choice: 5 checks per control period of 10 ms).
pub const SUPERVISOR_PERIOD_S: f64 = 2e-3;

/// Silence that makes the bench count as gone: this many control periods without a sensor frame.
pub const SILENT_PERIODS: f64 = 3.0;

/// A wheel faster than the belt by more than this share is implausible.
pub const WHEEL_OVERSPEED: f64 = 0.2;

/// Absolute margin on the wheel's circumferential speed, m/s, so that the sensor's quantisation
/// near standstill does not trip the check (a design choice).
pub const WHEEL_MARGIN_MPS: f64 = 0.5;

/// Share of the pressure range the reading may go beyond either end (sensor noise; a design
/// choice).
pub const PRESSURE_MARGIN: f64 = 0.05;

/// The plausibility of one set of readings at bench time `t_s`: finite values, a wheel no faster
/// than the belt allows (+20 %), a pressure within the sensor's range.
#[must_use]
pub fn check_reading(
    desc: &BenchDescription,
    t_s: f64,
    wheel_omega_rad_s: f64,
    brake_pressure_pa: f64,
    belt_speed_mps: f64,
) -> Option<Fault> {
    let fault = |kind, value| {
        Some(Fault {
            kind,
            value,
            at_s: t_s,
        })
    };
    for v in [wheel_omega_rad_s, brake_pressure_pa, belt_speed_mps] {
        if !v.is_finite() {
            return fault(FaultKind::NonFiniteReading, v);
        }
    }
    let re = desc.rolling_radius_m;
    if wheel_omega_rad_s * re > (1.0 + WHEEL_OVERSPEED) * belt_speed_mps.abs() + WHEEL_MARGIN_MPS {
        return fault(FaultKind::WheelTooFast, wheel_omega_rad_s);
    }
    let r = desc.limits.pressure_pa;
    let margin = PRESSURE_MARGIN * (r.max - r.min);
    if brake_pressure_pa < r.min - margin || brake_pressure_pa > r.max + margin {
        return fault(FaultKind::PressureOutOfRange, brake_pressure_pa);
    }
    None
}

/// The supervisor thread's loop, until the test is done.
pub(crate) fn run(
    shared: &Shared,
    desc: &BenchDescription,
    control_period_s: f64,
    max_overruns: u32,
) {
    let clock = shared.clock;
    let period_ns = (SUPERVISOR_PERIOD_S * 1e9) as u64;
    let silent_ns = (SILENT_PERIODS * control_period_s * 1e9) as u64;
    let mut next = clock.now_ns();
    let mut seen_version = 0;
    while !shared.done.load(Ordering::Acquire) {
        let now = clock.now_ns();
        // A supervisor that woke late was stalled itself (the machine, not the bench): it judges
        // the frame age only on a timely wake-up, after the control thread had its turn.
        let on_time = now.saturating_sub(next) <= period_ns;
        if shared.watching.load(Ordering::Acquire) {
            let r = shared.readings.read();
            let last = shared.last_frame_ns.load(Ordering::Acquire);
            let age = now.saturating_sub(last);
            if on_time && age > silent_ns {
                let age_s = age as f64 * 1e-9;
                shared.fault.raise(Fault {
                    kind: FaultKind::SilentBench,
                    value: age_s,
                    at_s: r[reading::T] + age_s,
                });
            }
            let version = shared.readings.version();
            if version != seen_version {
                seen_version = version;
                if let Some(f) = check_reading(
                    desc,
                    r[reading::T],
                    r[reading::WHEEL],
                    r[reading::PRESSURE],
                    r[reading::BELT],
                ) {
                    shared.fault.raise(f);
                }
                let flags = r[reading::CONTROLLER_FAULT];
                if flags != 0.0 {
                    shared.fault.raise(Fault {
                        kind: FaultKind::ControllerFault,
                        value: flags,
                        at_s: r[reading::T],
                    });
                }
                let overruns = r[reading::OVERRUNS];
                if overruns >= f64::from(max_overruns) {
                    shared.fault.raise(Fault {
                        kind: FaultKind::Overruns,
                        value: overruns,
                        at_s: r[reading::T],
                    });
                }
            }
        }
        next += period_ns;
        let now = clock.now_ns();
        if next < now {
            next = now;
        }
        clock.sleep_until_ns(next);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use absbench_link::BenchEngine;
    use absbench_plant::BenchConfig;

    #[test]
    fn implausible_readings_are_named() {
        let e = BenchEngine::new(BenchConfig::default()).unwrap();
        let d = e.description();
        let re = d.rolling_radius_m;
        assert!(check_reading(d, 0.0, 20.0 / re, 1e5, 20.0).is_none());
        let f = check_reading(d, 1.0, 1.3 * 20.0 / re, 1e5, 20.0).unwrap();
        assert_eq!(f.kind, FaultKind::WheelTooFast);
        assert_eq!(f.at_s, 1.0);
        let f = check_reading(d, 1.0, f64::NAN, 1e5, 20.0).unwrap();
        assert_eq!(f.kind, FaultKind::NonFiniteReading);
        let p = d.limits.pressure_pa.max * 1.2;
        let f = check_reading(d, 1.0, 10.0, p, 20.0).unwrap();
        assert_eq!(f.kind, FaultKind::PressureOutOfRange);
    }
}
