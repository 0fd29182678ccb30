//! The hot path (`Bench::step` and `Bench::measure`) does not allocate.
//!
//! A counting global allocator counts allocations only on threads that switch counting on, so the
//! other tests of this binary, running in parallel, do not disturb the count.

use absbench_plant::{
    Bench, BenchConfig, BrakeModel, FrictionCurve, HydraulicParams, Integrator, Range, Road,
    Schedule, SegmentStart, StepOutcome, SurfaceSchedule, SurfaceSegment, TabulatedCurve,
};
use absbench_test_support::{
    allocations_during as allocations_in, largest_allocation_during as largest_allocation_in,
};

#[global_allocator]
static GLOBAL: absbench_test_support::CountingAlloc = absbench_test_support::CountingAlloc;

#[test]
fn the_counting_allocator_is_installed() {
    let n = allocations_in(|| {
        std::hint::black_box(Vec::<u8>::with_capacity(8));
    });
    assert_eq!(n, 1);
}
use std::sync::Arc;

fn busy_config(integrator: Integrator) -> BenchConfig {
    let table = TabulatedCurve::from_points(
        vec![0.0, 0.05, 0.15, 0.4, 1.0],
        vec![0.0, 0.7, 1.0, 0.9, 0.75],
    )
    .unwrap();
    let mut c = BenchConfig::default();
    c.params.integrator = integrator;
    c.surface = SurfaceSchedule::new(vec![
        SurfaceSegment::new(
            SegmentStart::Time(0.0),
            Road::DryAsphalt.burckhardt(),
            "dry",
        ),
        SurfaceSegment {
            ramp: 0.3,
            ..SurfaceSegment::new(
                SegmentStart::Time(0.3),
                Road::WetAsphalt.pacejka().unwrap(),
                "wet",
            )
        },
        SurfaceSegment::new(
            SegmentStart::Time(0.7),
            FrictionCurve::Table(Arc::new(table)),
            "table",
        ),
    ])
    .unwrap();
    c.pad_friction = Schedule::steps(vec![(0.0, 1.0), (0.5, 0.8)]).unwrap();
    c
}

#[test]
fn step_and_measure_do_not_allocate() {
    for integrator in [Integrator::SemiImplicitEuler, Integrator::Rk4] {
        let mut b = Bench::new(busy_config(integrator)).unwrap();
        // Warm-up.
        for _ in 0..100 {
            b.step(5.0e6);
        }
        let mut sink = 0.0;
        let n = allocations_in(|| {
            for k in 0..10_000u64 {
                let cmd = if (k / 500).is_multiple_of(2) {
                    9.0e6
                } else {
                    2.0e6
                };
                let load_n = if (k / 300).is_multiple_of(2) {
                    3200.0
                } else {
                    3600.0
                };
                b.set_setpoints(&absbench_plant::Setpoints {
                    slip_angle_rad: 0.05,
                    camber_rad: -0.02,
                    ..absbench_plant::Setpoints::straight(load_n)
                });
                if b.step(cmd) == StepOutcome::NonFinite {
                    sink = f64::NAN;
                }
                if b.non_finite().is_some() {
                    sink = f64::NAN;
                }
                if k.is_multiple_of(100) {
                    let m = b.measure(cmd);
                    sink += m.wheel_omega_rad_s + m.brake_pressure_pa + b.truth().peak_mu;
                }
            }
        });
        assert!(sink.is_finite());
        assert_eq!(n, 0, "{integrator:?}: {n} allocations in 10k steps");
        // The counter does count: an allocation on this thread is seen.
        let seen = allocations_in(|| {
            let v: Vec<u64> = Vec::with_capacity(std::hint::black_box(16));
            std::hint::black_box(v);
        });
        assert_eq!(seen, 1);
    }
}

#[test]
fn a_huge_dead_time_buffer_is_refused_without_allocating_it() {
    let mut c = BenchConfig::default();
    c.params.limits.dt_s = Range::new(1e-12, 1e-2);
    c.params.dt_s = 1e-12;
    c.brake = BrakeModel::Hydraulic(HydraulicParams {
        dead_time_s: 1.0,
        ..HydraulicParams::default()
    });
    let mut result = None;
    let largest = largest_allocation_in(|| result = Some(Bench::new(c).map(|_| ())));
    let e = result.unwrap().unwrap_err().to_string();
    assert!(e.contains("hydraulic.dead_time_s"), "{e}");
    assert!(largest < 1 << 16, "largest allocation {largest} bytes");
    // The tracker does see a large allocation: a valid 1e5-step buffer (800 kB).
    let mut ok = BenchConfig::default();
    ok.params.dt_s = 1e-6;
    ok.brake = BrakeModel::Hydraulic(HydraulicParams {
        dead_time_s: 0.1,
        ..HydraulicParams::default()
    });
    let largest = largest_allocation_in(|| drop(Bench::new(ok).unwrap()));
    assert!(largest >= 800_000, "{largest}");
}
