//! A tiny, self-contained wheel + belt model for closed-loop checks (test-only code).
//!
//! docs/model.md §1–2: Burckhardt friction, wheel `Iw·ω̇ = µ·Fz·re − KB·PB`, belt `v̇ = −µ·g` (IB =
//! (Fz/g)·RT²), hydraulics = one control sample (10 ms) of dead time then a first-order lag
//! τ = 20 ms, explicit Euler at 1e-4 s, controller every 100 steps. The sensors are exact.

use absbench_control::BenchModel;
use absbench_core::{Controller, Measurement, Signals, Truth, units::BAR_TO_PA};

/// Burckhardt coefficients.
#[derive(Debug, Clone, Copy)]
pub struct Surface {
    pub c1: f64,
    pub c2: f64,
    pub c3: f64,
}

pub const DRY: Surface = Surface {
    c1: 1.2801,
    c2: 23.99,
    c3: 0.52,
};
pub const WET: Surface = Surface {
    c1: 0.857,
    c2: 33.822,
    c3: 0.347,
};
pub const SNOW: Surface = Surface {
    c1: 0.1946,
    c2: 94.129,
    c3: 0.0646,
};
pub const ICE: Surface = Surface {
    c1: 0.05,
    c2: 306.39,
    c3: 0.0,
};

impl Surface {
    pub fn mu(&self, slip: f64) -> f64 {
        let s = slip.clamp(0.0, 1.0);
        self.c1 * (1.0 - (-self.c2 * s).exp()) - self.c3 * s
    }
    pub fn peak_slip(&self) -> f64 {
        if self.c3 <= 0.0 {
            1.0
        } else {
            ((self.c1 * self.c2 / self.c3).ln() / self.c2).clamp(0.0, 1.0)
        }
    }
    pub fn peak_mu(&self) -> f64 {
        self.mu(self.peak_slip())
    }
}

/// One control sample of a closed-loop run.
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    pub t_s: f64,
    pub belt_speed_mps: f64,
    pub slip: f64,
    pub mu: f64,
    pub peak_mu: f64,
    pub command_pa: f64,
    pub signals: Signals,
}

/// Runs `ctrl` from `v0_mps` with the driver demanding `demand_bar` from t = 0, on `surface(t)`,
/// until the belt is slower than 0.5 m/s or `t_end_s`. Exact wheel-speed sensor.
pub fn run(
    ctrl: &mut dyn Controller,
    surface: &dyn Fn(f64) -> Surface,
    v0_mps: f64,
    demand_bar: f64,
    t_end_s: f64,
) -> Vec<Sample> {
    run_with(ctrl, surface, v0_mps, demand_bar, t_end_s, None)
}

/// A notched-disc wheel-speed sensor with period timing (no jitter): the reading is the notch
/// pitch over the time between the last two notch passages, held until the next one, and 0 after
/// 0.1 s without a notch.
#[derive(Debug, Clone, Copy)]
pub struct NotchedDisc {
    pitch_rad: f64,
    next_rad: f64,
    last_notch_s: f64,
    reading_rad_s: f64,
}

impl NotchedDisc {
    /// A disc with `notches` notches on a wheel turning at `omega_rad_s` (a notch just passed).
    pub fn new(notches: u32, omega_rad_s: f64) -> Self {
        let pitch_rad = std::f64::consts::TAU / f64::from(notches);
        Self {
            pitch_rad,
            next_rad: pitch_rad,
            last_notch_s: -pitch_rad / omega_rad_s,
            reading_rad_s: omega_rad_s,
        }
    }

    /// Registers the wheel angle `angle_rad` reached at `t_s`.
    fn advance(&mut self, angle_rad: f64, t_s: f64) {
        while angle_rad >= self.next_rad {
            self.reading_rad_s = self.pitch_rad / (t_s - self.last_notch_s);
            self.last_notch_s = t_s;
            self.next_rad += self.pitch_rad;
        }
    }

    fn read(&self, t_s: f64) -> f64 {
        if t_s - self.last_notch_s > 0.1 {
            0.0
        } else {
            self.reading_rad_s
        }
    }
}

/// As [`run`], with an optional notched-disc sensor instead of the exact one.
pub fn run_with(
    ctrl: &mut dyn Controller,
    surface: &dyn Fn(f64) -> Surface,
    v0_mps: f64,
    demand_bar: f64,
    t_end_s: f64,
    mut disc: Option<NotchedDisc>,
) -> Vec<Sample> {
    let mut angle_rad = 0.0;
    let m = BenchModel::default();
    let g = m.normal_load_n * m.drum_radius_m * m.drum_radius_m / m.belt_inertia_kg_m2;
    let dt = 1e-4;
    let tau = 0.02;
    let (mut v, mut omega, mut p) = (v0_mps, v0_mps / m.rolling_radius_m, 0.0);
    let (mut valve_in, mut last_cmd) = (0.0, 0.0);
    let mut signals = Signals::default();
    let mut out = Vec::new();
    let mut tick: u64 = 0;
    loop {
        let t = tick as f64 * dt;
        if v < 0.5 || t > t_end_s {
            break;
        }
        let surf = surface(t);
        if tick.is_multiple_of(100) {
            valve_in = last_cmd;
            let meas = Measurement {
                t_s: t,
                wheel_omega_rad_s: disc.map_or(omega, |d| d.read(t)),
                brake_pressure_pa: p,
                driver_demand_pa: demand_bar * BAR_TO_PA,
                belt_speed_mps: f64::NAN,
                truth: ctrl.wants_truth().then(|| Truth {
                    belt_speed_mps: v,
                    wheel_omega_rad_s: omega,
                    peak_slip: surf.peak_slip(),
                    peak_mu: surf.peak_mu(),
                    caliper_pressure_pa: p,
                }),
            };
            let cmd = ctrl.step(&meas, 0.01, &mut signals);
            last_cmd = cmd.pressure_pa;
            let slip = (v - omega * m.rolling_radius_m) / v.max(0.1);
            out.push(Sample {
                t_s: t,
                belt_speed_mps: v,
                slip,
                mu: surf.mu(slip),
                peak_mu: surf.peak_mu(),
                command_pa: cmd.pressure_pa,
                signals,
            });
        }
        p += (valve_in - p) / tau * dt;
        let slip = (v - omega * m.rolling_radius_m) / v.max(0.1);
        let mu = surf.mu(slip);
        let fx = mu * m.normal_load_n;
        let tb = m.brake_gain_nm_per_pa * p;
        let domega = (fx * m.rolling_radius_m - tb) / m.wheel_inertia_kg_m2;
        omega = (omega + domega * dt).max(0.0);
        angle_rad += omega * dt;
        if let Some(d) = disc.as_mut() {
            d.advance(angle_rad, (tick + 1) as f64 * dt);
        }
        v = (v - mu * g * dt).max(0.0);
        tick += 1;
    }
    out
}

/// Seconds with a locked wheel (true slip > 0.5) while the belt is faster than `above_mps`.
pub fn lock_time_s(run: &[Sample], above_mps: f64) -> f64 {
    run.iter()
        .filter(|s| s.belt_speed_mps > above_mps && s.slip > 0.5)
        .count() as f64
        * 0.01
}

/// Median true slip while ABS is active and the belt is faster than `above_mps`, in `[t0, t1)`.
pub fn median_slip(run: &[Sample], above_mps: f64, t0: f64, t1: f64) -> f64 {
    let mut s: Vec<f64> = run
        .iter()
        .filter(|s| s.belt_speed_mps > above_mps && s.t_s >= t0 && s.t_s < t1)
        .map(|s| s.slip)
        .collect();
    s.sort_by(f64::total_cmp);
    if s.is_empty() {
        f64::NAN
    } else {
        s[s.len() / 2]
    }
}

/// Mean µ / µ* over `[t0, t1)` above `above_mps` (adhesion utilisation, roughly).
pub fn utilisation(run: &[Sample], above_mps: f64, t0: f64, t1: f64) -> f64 {
    let sel: Vec<&Sample> = run
        .iter()
        .filter(|s| s.belt_speed_mps > above_mps && s.t_s >= t0 && s.t_s < t1)
        .collect();
    sel.iter().map(|s| s.mu / s.peak_mu).sum::<f64>() / sel.len() as f64
}

/// RMS of v̂ − v over the run while the belt is faster than `above_mps`.
pub fn speed_rms_error(run: &[Sample], above_mps: f64) -> f64 {
    let sel: Vec<f64> = run
        .iter()
        .filter(|s| s.belt_speed_mps > above_mps)
        .map(|s| s.signals.belt_speed_est_mps - s.belt_speed_mps)
        .collect();
    (sel.iter().map(|e| e * e).sum::<f64>() / sel.len() as f64).sqrt()
}
