//! The IMMa tire test bench as a simulation model (paper Section II, eq. 2–3): a wheel braked on a
//! flat steel belt driven by drums, a hydraulic brake behind a proportional valve, µ–s friction curves
//! (Fig. 1), Table I test variables as functions of time, and the bench's sensors.
//!
//! Where it sits: `absbench-core ← absbench-plant ← absbench-sim`. The plant never depends on the
//! controllers: a controller only ever sees the [`absbench_core::Measurement`] that
//! [`Bench::measure`] produces, while [`Bench::state`] (the true state) feeds traces and metrics.
//!
//! Defaults are the bench's nominal numbers ([`absbench_core::nominal`]), a reconstruction: the
//! paper's parameter tables were lost. Everything a user gives is checked against a physical range
//! ([`BenchLimits`], [`limits::bounds`], [`MAX_MU`], [`MAX_SCHEDULE_POINTS`]), and a value that
//! still goes non-finite during a run is caught where it arises ([`Bench::non_finite`]).
//!
//! ```
//! use absbench_core::units::G_MPS2;
//! use absbench_plant::{Bench, BenchConfig, BrakeModel, Road, SensorParams, StepOutcome,
//!                      SurfaceSchedule};
//!
//! // A locked-wheel stop on wet asphalt from 20 m/s, ideal brake and sensors.
//! let curve = Road::WetAsphalt.burckhardt();
//! let mu_locked = curve.mu(1.0);
//! let mut config = BenchConfig::default();
//! config.surface = SurfaceSchedule::constant(curve);
//! config.brake = BrakeModel::Ideal;
//! config.sensors = SensorParams::ideal();
//! config.initial_speed_mps = 20.0;
//! let max_pa = config.params.max_pressure_pa;
//! let mut bench = Bench::new(config)?;
//! while bench.step(max_pa) == StepOutcome::Running {}
//! let expected_m = 20.0_f64.powi(2) / (2.0 * mu_locked * G_MPS2);
//! let d = bench.state().belt_distance_m;
//! assert!((d - expected_m).abs() < 0.03 * expected_m, "{d} vs {expected_m}");
//! assert!(bench.state().wheel_locked);
//! let meas = bench.measure(max_pa);
//! assert_eq!(meas.wheel_omega_rad_s, 0.0);
//! # Ok::<(), absbench_plant::PlantError>(())
//! ```

pub mod amplifier;
pub mod bench;
pub mod brake;
pub mod error;
pub mod fmt;
pub mod friction;
pub mod limits;
pub mod movement;
pub mod params;
pub mod schedule;
pub mod sensors;
pub mod surface;

pub use amplifier::ValveAmplifier;
pub use bench::{Bench, BenchConfig, BenchState, NonFinite, STANDSTILL_MPS, StepOutcome};
pub use brake::{BrakeModel, HydraulicParams};
pub use error::PlantError;
pub use fmt::{FmtNum, fmt_num};
pub use friction::{
    FrictionCurve, MAX_MU, Road, TYRE, TabulatedCurve, TyreError, TyreForces, TyreInputs,
    TyreParams,
};
pub use limits::{BenchLimits, LimitError, Range};
pub use movement::{
    MovementActuators, MovementAxis, MovementParams, MovementProgram, MovementSchedule, Setpoints,
};
pub use params::{BenchParams, Integrator};
pub use schedule::{Interpolation, MAX_SCHEDULE_POINTS, Schedule};
pub use sensors::SensorParams;
pub use surface::{SegmentStart, SurfacePoint, SurfaceSchedule, SurfaceSegment};
