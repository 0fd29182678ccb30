//! The bench's sensors: the notched-disc wheel-speed pickup, the line-pressure sensor and the belt
//! ("real") speed sensor (paper Section II).

use crate::error::{PlantError, non_negative};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::TAU;

/// Sensor parameters. `Default` is a realistic bench: 100 notches, 2 µs timing jitter, 0.2 bar
/// pressure noise with a 0.05 bar offset, 0.02 m/s belt-speed noise, seed 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorParams {
    /// Exact readings: wheel speed, caliper pressure and belt speed as they are. Default `false`.
    pub ideal: bool,
    /// Notches on the wheel's disc (N ≥ 1). Default 100 (a design choice: the paper does not give
    /// the count; with 48 the period-timing reading lags by 7–40 ms between 3 and 6 m/s and the
    /// paper's controller cycles into lock there, see the top-level README's reconstruction notes).
    pub wheel_notches: u32,
    /// With no notch passage for this long, the wheel-speed reading drops to 0, s. Default 0.1.
    pub wheel_timeout_s: f64,
    /// Standard deviation of the timing jitter on each notch passage, s. Default 2e-6.
    pub notch_jitter_s: f64,
    /// Standard deviation of the pressure sensor's Gaussian noise, Pa. Default 2e4 (0.2 bar).
    pub pressure_noise_pa: f64,
    /// Offset of the pressure sensor, Pa (added to the reading). Default 5e3 (0.05 bar).
    pub pressure_offset_pa: f64,
    /// Standard deviation of the belt-speed sensor's Gaussian noise, m/s. Default 0.02.
    pub belt_speed_noise_mps: f64,
    /// Seed of the sensors' random stream (ChaCha8). Same seed, same readings, bit for bit.
    /// Default 0.
    pub seed: u64,
}

impl Default for SensorParams {
    fn default() -> Self {
        Self {
            ideal: false,
            wheel_notches: 100,
            wheel_timeout_s: 0.1,
            notch_jitter_s: 2e-6,
            pressure_noise_pa: 2e4,
            pressure_offset_pa: 5e3,
            belt_speed_noise_mps: 0.02,
            seed: 0,
        }
    }
}

impl SensorParams {
    /// Ideal sensors: exact readings, no noise.
    #[must_use]
    pub fn ideal() -> Self {
        Self {
            ideal: true,
            ..Self::default()
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    ///
    /// [`PlantError::InvalidParam`] (`sensors.<field>`): zero notches, a non-positive timeout,
    /// negative or non-finite noise levels, a non-finite offset.
    pub fn validate(&self) -> Result<(), PlantError> {
        if self.wheel_notches == 0 {
            return Err(PlantError::param(
                "sensors.wheel_notches",
                0.0,
                "must be at least 1",
            ));
        }
        crate::error::positive("sensors.wheel_timeout_s", self.wheel_timeout_s)?;
        non_negative("sensors.notch_jitter_s", self.notch_jitter_s)?;
        non_negative("sensors.pressure_noise_pa", self.pressure_noise_pa)?;
        non_negative("sensors.belt_speed_noise_mps", self.belt_speed_noise_mps)?;
        if !self.pressure_offset_pa.is_finite() {
            return Err(PlantError::param(
                "sensors.pressure_offset_pa",
                self.pressure_offset_pa,
                "must be finite",
            ));
        }
        Ok(())
    }
}

/// Notch passages handled one by one within a plant step; beyond this the sensor skips ahead.
const MAX_NOTCHES_PER_STEP: f64 = 16.0;

/// Gaussian samples by Box–Muller on a seeded ChaCha8 stream.
#[derive(Debug, Clone)]
pub(crate) struct Noise {
    rng: ChaCha8Rng,
    spare: Option<f64>,
}

impl Noise {
    pub(crate) fn new(seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            spare: None,
        }
    }

    /// A standard normal sample.
    pub(crate) fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        // u1 in (0, 1] so that ln(u1) is finite.
        let u1 = 1.0 - self.rng.random::<f64>();
        let u2 = self.rng.random::<f64>();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (TAU * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

/// The noisy channels read at a plant tick.
#[derive(Debug, Clone, Copy)]
enum Channel {
    Pressure = 1,
    BeltSpeed = 2,
}

/// SplitMix64's finaliser: a bijective mix of 64 bits (Steele, Lea & Flood, "Fast splittable
/// pseudorandom number generators", OOPSLA 2014).
#[inline]
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A uniform sample in [0, 1) from 64 random bits (the top 53).
#[inline]
fn unit(bits: u64) -> f64 {
    (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A standard normal sample that is a pure function of (seed, tick, channel): counter-based noise,
/// so a sensor read at the same plant tick gives the same value however often it is read (once per
/// control period offline, at 1 kHz by a bench that streams its sensors). Box–Muller on two
/// uniforms from SplitMix64 of the counter.
#[inline]
fn tick_normal(seed: u64, tick: u64, channel: Channel) -> f64 {
    let key =
        mix64(seed ^ 0x9e37_79b9_7f4a_7c15) ^ tick.wrapping_mul(4).wrapping_add(channel as u64);
    let h1 = mix64(key);
    let h2 = mix64(h1 ^ 0x6a09_e667_f3bc_c909);
    // u1 in (0, 1] so that ln(u1) is finite.
    let u1 = 1.0 - unit(h1);
    let u2 = unit(h2);
    (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
}

/// The sensors' state.
#[derive(Debug, Clone)]
pub(crate) struct Sensors {
    p: SensorParams,
    notch_pitch_rad: f64,
    next_notch_rad: f64,
    last_notch_t_s: f64,
    reading_rad_s: f64,
    noise: Noise,
}

impl Sensors {
    /// Sensors at t = 0 for a wheel at angle 0 turning at `omega0_rad_s`. The disc is taken to have
    /// been turning steadily before the start, with a notch passing at t = 0, so the first reading is
    /// `omega0_rad_s` rather than a spurious 0.
    pub(crate) fn new(p: SensorParams, omega0_rad_s: f64) -> Self {
        let pitch = TAU / f64::from(p.wheel_notches);
        let (last, reading) = if omega0_rad_s > 0.0 {
            (0.0, omega0_rad_s)
        } else {
            (f64::NEG_INFINITY, 0.0)
        };
        Self {
            p,
            notch_pitch_rad: pitch,
            next_notch_rad: pitch,
            last_notch_t_s: last,
            reading_rad_s: reading,
            noise: Noise::new(p.seed),
        }
    }

    /// Registers the notch passages while the wheel turned from `angle0_rad` at `t0_s` to
    /// `angle1_rad` at `t0_s + dt_s` (the crossing time is interpolated linearly within the step).
    /// No allocation.
    pub(crate) fn on_step(&mut self, t0_s: f64, dt_s: f64, angle0_rad: f64, angle1_rad: f64) {
        if self.p.ideal {
            return;
        }
        let turned = angle1_rad - angle0_rad;
        if !(turned.is_finite() && turned > 0.0) {
            return;
        }
        // More than a few notches in one plant step means a wheel spinning absurdly fast: only the
        // last two passages matter for the reading, so skip ahead (and keep the loop bounded).
        let behind = (angle1_rad - self.next_notch_rad) / self.notch_pitch_rad;
        if behind > MAX_NOTCHES_PER_STEP {
            self.next_notch_rad += (behind - 2.0).floor() * self.notch_pitch_rad;
        }
        while angle1_rad >= self.next_notch_rad {
            let frac = ((self.next_notch_rad - angle0_rad) / turned).clamp(0.0, 1.0);
            let mut t = t0_s + frac * dt_s;
            if self.p.notch_jitter_s > 0.0 {
                t += self.p.notch_jitter_s * self.noise.normal();
            }
            let interval = t - self.last_notch_t_s;
            if interval > 0.0 {
                if interval.is_finite() {
                    self.reading_rad_s = self.notch_pitch_rad / interval;
                }
                self.last_notch_t_s = t;
            }
            self.next_notch_rad += self.notch_pitch_rad;
        }
    }

    /// The wheel-speed reading at `t_s`: the notch pitch over the time between the last two notch
    /// passages, 0 after the timeout; exact in ideal mode.
    pub(crate) fn wheel_speed(&self, t_s: f64, true_omega_rad_s: f64) -> f64 {
        if self.p.ideal {
            true_omega_rad_s
        } else if t_s - self.last_notch_t_s > self.p.wheel_timeout_s {
            0.0
        } else {
            self.reading_rad_s
        }
    }

    /// The line-pressure reading at plant tick `tick`: true pressure + offset + Gaussian noise,
    /// clipped at 0 (the sensor's output saturates there; a NaN stays NaN); exact in ideal mode.
    pub(crate) fn pressure(&self, true_pa: f64, tick: u64) -> f64 {
        if self.p.ideal {
            return true_pa;
        }
        let z = if self.p.pressure_noise_pa > 0.0 {
            tick_normal(self.p.seed, tick, Channel::Pressure)
        } else {
            0.0
        };
        crate::bench::at_least_zero(
            true_pa + self.p.pressure_offset_pa + self.p.pressure_noise_pa * z,
        )
    }

    /// The belt-speed ("real" speed) reading at plant tick `tick`: true speed + Gaussian noise,
    /// clipped at 0 (a NaN stays NaN); exact in ideal mode.
    pub(crate) fn belt_speed(&self, true_mps: f64, tick: u64) -> f64 {
        if self.p.ideal {
            return true_mps;
        }
        let z = if self.p.belt_speed_noise_mps > 0.0 {
            tick_normal(self.p.seed, tick, Channel::BeltSpeed)
        } else {
            0.0
        };
        crate::bench::at_least_zero(true_mps + self.p.belt_speed_noise_mps * z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn normal_samples_have_unit_moments() {
        let mut n = Noise::new(7);
        let k = 200_000;
        let xs: Vec<f64> = (0..k).map(|_| n.normal()).collect();
        let mean = xs.iter().sum::<f64>() / k as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / k as f64;
        assert!(mean.abs() < 0.01, "{mean}");
        assert!((var - 1.0).abs() < 0.02, "{var}");
    }

    #[test]
    fn period_timing_without_jitter_is_exact_at_constant_speed() {
        let p = SensorParams {
            notch_jitter_s: 0.0,
            ..SensorParams::default()
        };
        let omega = 50.0;
        let mut s = Sensors::new(p, omega);
        let dt = 1e-4;
        for k in 0..1000 {
            let t0 = k as f64 * dt;
            s.on_step(t0, dt, omega * t0, omega * (t0 + dt));
        }
        assert_relative_eq!(s.wheel_speed(0.1, omega), omega, max_relative = 1e-9);
    }

    #[test]
    fn reading_holds_between_notches_and_times_out() {
        let p = SensorParams {
            notch_jitter_s: 0.0,
            wheel_notches: 4,
            ..SensorParams::default()
        };
        let mut s = Sensors::new(p, 10.0);
        // The wheel stops dead: no notch passes, the reading holds, then drops to 0.
        assert_eq!(s.wheel_speed(0.05, 0.0), 10.0);
        assert_eq!(s.wheel_speed(0.1001, 0.0), 0.0);
        // A slow turn: one notch (pitch π/2) after 1 s reads π/2 rad/s.
        s.on_step(0.9, 0.2, 0.0, 2.0);
        let expected = (TAU / 4.0) / (0.9 + 0.2 * (TAU / 4.0) / 2.0);
        assert_relative_eq!(s.wheel_speed(1.0, 0.0), expected, max_relative = 1e-12);
    }

    #[test]
    fn absurd_wheel_speeds_keep_the_notch_loop_bounded() {
        let p = SensorParams {
            notch_jitter_s: 0.0,
            ..SensorParams::default()
        };
        let mut s = Sensors::new(p, 10.0);
        s.on_step(0.0, 1e-4, 0.0, 1e9);
        assert!(s.wheel_speed(1e-4, 0.0).is_finite());
        s.on_step(1e-4, 1e-4, 1e9, f64::INFINITY);
        s.on_step(2e-4, 1e-4, 1e9, f64::NAN);
        assert!(s.wheel_speed(2e-4, 0.0).is_finite());
    }

    #[test]
    fn tick_noise_has_unit_moments_and_depends_on_seed_and_channel() {
        let n = 200_000u64;
        let (mut sum, mut sq) = (0.0, 0.0);
        for k in 0..n {
            let z = tick_normal(7, k, Channel::BeltSpeed);
            sum += z;
            sq += z * z;
        }
        let mean = sum / n as f64;
        let var = sq / n as f64 - mean * mean;
        assert!(mean.abs() < 0.01, "{mean}");
        assert!((var - 1.0).abs() < 0.02, "{var}");
        assert_ne!(
            tick_normal(7, 5, Channel::Pressure),
            tick_normal(7, 5, Channel::BeltSpeed)
        );
        assert_ne!(
            tick_normal(7, 5, Channel::Pressure),
            tick_normal(8, 5, Channel::Pressure)
        );
    }

    #[test]
    fn pressure_sensor_offset_and_noise() {
        let p = SensorParams {
            pressure_noise_pa: 0.0,
            ..SensorParams::default()
        };
        let s = Sensors::new(p, 0.0);
        assert_eq!(s.pressure(1e6, 0), 1e6 + 5e3);
        let s = Sensors::new(SensorParams::default(), 0.0);
        let k = 20_000;
        let mean = (0..k).map(|i| s.pressure(5e6, i)).sum::<f64>() / k as f64;
        assert!((mean - 5.005e6).abs() < 1e3, "{mean}");
        // Counter-based: the same tick reads the same noise, every time.
        assert_eq!(s.pressure(5e6, 77).to_bits(), s.pressure(5e6, 77).to_bits());
        assert_ne!(s.pressure(5e6, 77), s.pressure(5e6, 78));
        let ideal = Sensors::new(SensorParams::ideal(), 0.0);
        assert_eq!(ideal.pressure(1.25e6, 3), 1.25e6);
        assert_eq!(ideal.belt_speed(3.5, 3), 3.5);
        assert_eq!(ideal.wheel_speed(9.0, 42.0), 42.0);
    }

    #[test]
    fn validation_names_fields() {
        let p = SensorParams {
            wheel_notches: 0,
            ..SensorParams::default()
        };
        assert!(
            p.validate()
                .unwrap_err()
                .to_string()
                .contains("sensors.wheel_notches")
        );
        let p = SensorParams {
            pressure_noise_pa: -1.0,
            ..SensorParams::default()
        };
        assert!(p.validate().unwrap_err().to_string().contains("-1"));
    }
}
