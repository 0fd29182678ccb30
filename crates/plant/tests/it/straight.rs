//! Regression: at zero slip angle and camber (and the nominal load) the bench is bit for bit the
//! longitudinal-only model. The fingerprints below were recorded with the longitudinal-only plant
//! (before the combined-slip tyre model existed) from this same code; every field of every
//! `BenchState` of the run enters them. They were recorded on x86_64 Linux: the platform's `exp`,
//! `atan` and `sin` enter them, so another libm may need them recorded anew (with the
//! longitudinal-only plant, not this one).

use absbench_plant::{
    Bench, BenchConfig, BenchState, FrictionCurve, Integrator, Road, StepOutcome, SurfaceSchedule,
    TabulatedCurve,
};
use std::sync::Arc;

/// FNV-1a over the bits of every field of the state.
fn mix(h: &mut u64, x: u64) {
    for b in x.to_le_bytes() {
        *h ^= u64::from(b);
        *h = h.wrapping_mul(0x0100_0000_01b3);
    }
}

fn state_bits(h: &mut u64, s: &BenchState) {
    let m = &s.movement;
    let sp = &s.movement_setpoints;
    for x in [
        s.t_s,
        s.belt_speed_mps,
        s.belt_distance_m,
        s.wheel_omega_rad_s,
        s.wheel_angle_rad,
        s.slip,
        s.mu,
        s.peak_mu,
        s.peak_slip,
        s.commanded_pressure_pa,
        s.caliper_pressure_pa,
        s.brake_torque_nm,
        s.tire_force_n,
        s.belt_decel_mps2,
        s.normal_load_n,
        s.lateral_force_n,
        s.aligning_moment_nm,
        s.mu_y,
        m.camber_rad,
        m.slip_angle_rad,
        m.normal_load_n,
        m.lateral_position_m,
        sp.camber_rad,
        sp.slip_angle_rad,
        sp.normal_load_n,
        sp.lateral_position_m,
        s.pad_friction,
        s.surface_weight,
    ] {
        mix(h, x.to_bits());
    }
    mix(h, s.segment as u64);
    mix(h, u64::from(s.wheel_locked));
}

pub(crate) fn table() -> FrictionCurve {
    FrictionCurve::Table(Arc::new(
        TabulatedCurve::from_points(
            vec![0.0, 0.05, 0.15, 0.4, 1.0],
            vec![0.0, 0.7, 1.0, 0.9, 0.75],
        )
        .unwrap(),
    ))
}

/// A 1.5-s ABS-like run (80 ↔ 20 bar every 50 ms) on the default bench (hydraulic brake, realistic
/// sensors), fingerprinting every state and every measurement's wheel speed and pressure.
fn fingerprint(curve: FrictionCurve, integrator: Integrator) -> u64 {
    let mut c = BenchConfig {
        surface: SurfaceSchedule::constant(curve),
        ..BenchConfig::default()
    };
    c.params.integrator = integrator;
    let mut b = Bench::new(c).unwrap();
    let mut h = 0xcbf2_9ce4_8422_2325_u64;
    state_bits(&mut h, b.state());
    for k in 0..15_000u64 {
        let cmd = if (k / 500).is_multiple_of(2) {
            8.0e6
        } else {
            2.0e6
        };
        let out = b.step(cmd);
        state_bits(&mut h, b.state());
        if k.is_multiple_of(100) {
            let m = b.measure(cmd);
            mix(&mut h, m.wheel_omega_rad_s.to_bits());
            mix(&mut h, m.brake_pressure_pa.to_bits());
        }
        if out != StepOutcome::Running {
            break;
        }
    }
    h
}

/// Recorded with the longitudinal-only plant.
const RECORDED: [(&str, Integrator, u64); 6] = [
    (
        "burckhardt",
        Integrator::SemiImplicitEuler,
        0x9985_a556_22e0_b50e,
    ),
    (
        "pacejka",
        Integrator::SemiImplicitEuler,
        0x4eb0_c186_7fd6_9896,
    ),
    (
        "table",
        Integrator::SemiImplicitEuler,
        0x5c4c_bfa7_4fba_6413,
    ),
    ("burckhardt", Integrator::Rk4, 0xd21f_fed2_8957_3eb3),
    ("pacejka", Integrator::Rk4, 0x7fb2_706d_790b_3ae0),
    ("table", Integrator::Rk4, 0xa6c5_c7f7_b66b_9bf2),
];

fn curve(name: &str) -> FrictionCurve {
    match name {
        "burckhardt" => Road::DryAsphalt.burckhardt(),
        "pacejka" => Road::WetAsphalt.pacejka().unwrap(),
        _ => table(),
    }
}

#[test]
fn straight_runs_are_bit_identical_to_the_longitudinal_only_model() {
    for (name, integrator, recorded) in RECORDED {
        let got = fingerprint(curve(name), integrator);
        assert_eq!(got, recorded, "{name} {integrator:?}: {got:#018x}");
    }
}

#[test]
fn the_fingerprint_sees_a_one_ulp_change() {
    // The check can fail: a state that differs in the last bit of one field changes it.
    let b = Bench::new(BenchConfig::default()).unwrap();
    let mut s = *b.state();
    let (mut h1, mut h2) = (0_u64, 0_u64);
    state_bits(&mut h1, &s);
    s.mu_y = f64::from_bits(s.mu_y.to_bits() + 1);
    state_bits(&mut h2, &s);
    assert_ne!(h1, h2);
}
