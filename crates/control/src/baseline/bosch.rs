//! `bosch`: the classic ABS phase logic (wheel deceleration / acceleration thresholds and slip).

use absbench_core::{BrakeCommand, Controller, Measurement, Signals, fault, units::BAR_TO_PA};

use super::{SlipRateCap, modulating};
use crate::error::{ControlError, check_non_negative, check_positive, check_range};
use crate::estimate::{Observer, ObserverParams};
use crate::input::InputGuard;
use crate::model::BenchModel;

/// Parameters of [`Bosch`]. Thresholds are on the wheel's circumferential acceleration ω̇·re,
/// computed from the measured ω. Defaults are a design choice for this bench (documented here and
/// in the README), not Bosch's production numbers.
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoschParams {
    /// The controller's model of the bench.
    #[cfg_attr(feature = "serde", serde(skip))]
    pub model: BenchModel,
    /// Nominal sample time, s (fallback for an invalid `dt_s`). Default 0.01 s.
    #[cfg_attr(feature = "serde", serde(skip))]
    pub sample_time_s: f64,
    /// The speed estimator used for the slip threshold (the paper's chain).
    pub estimator: ObserverParams,
    /// Deceleration threshold `a` (the −a switch), m/s², > 0. Default 15 m/s² (above the largest
    /// belt deceleration µ*·g ≈ 11.5 m/s², so a wheel that merely follows the belt never trips it).
    pub decel_threshold_mps2: f64,
    /// Acceleration threshold `+a`, m/s². Default 5 m/s² (reached even on ice, where the wheel can
    /// re-accelerate at up to ≈ 10 m/s²).
    pub accel_threshold_mps2: f64,
    /// High acceleration threshold `+A`, m/s² (> `+a`). Default 40 m/s².
    pub high_accel_threshold_mps2: f64,
    /// Slip threshold λ1 that starts a dump once −a has been passed. Default 0.15.
    pub slip_threshold: f64,
    /// Pressure build rate (phase +A), Pa/s. Default 1500 bar/s.
    #[cfg_attr(
        feature = "serde",
        serde(rename = "build_rate_bar_per_s", with = "crate::serde_units::bar")
    )]
    pub build_rate_pa_per_s: f64,
    /// Pressure dump rate, Pa/s. Default 1500 bar/s.
    #[cfg_attr(
        feature = "serde",
        serde(rename = "dump_rate_bar_per_s", with = "crate::serde_units::bar")
    )]
    pub dump_rate_pa_per_s: f64,
    /// Stepped re-application: size of one pressure step, Pa. Default 5 bar.
    #[cfg_attr(
        feature = "serde",
        serde(rename = "step_bar", with = "crate::serde_units::bar")
    )]
    pub step_pa: f64,
    /// Stepped re-application: samples between steps (≥ 1; the pressure holds in between).
    /// Default 2 (5 bar every 20 ms).
    pub step_interval_samples: u32,
    /// Below this estimated belt speed the driver's demand passes straight through, m/s.
    /// Default 3 m/s.
    pub cutout_speed_mps: f64,
    /// Low-µ adaptation: a re-application step is at most this fraction of the lock pressure
    /// learned at the last dump (the pressure held when the wheel ran past λ1), so that on ice
    /// (lock ≈ 3 bar) a step is a fraction of a bar, not 5 bar. 1 = steps of `step_pa` only.
    /// Default 0.1.
    pub step_lock_fraction: f64,
    /// Above the learned lock pressure, stepped re-application slows down by this factor (more
    /// samples between steps): the wheel went unstable there last cycle. The steps go on (µ may
    /// have risen). Default 4.
    pub above_lock_slowdown: u32,
    /// The learned lock pressure is forgotten after this long without a dump, s (the surface may
    /// have changed: after a jump from ice to asphalt, steps of a tenth of the ice lock pressure
    /// would take seconds to reach the new level). Default 0.15 s.
    pub lock_memory_s: f64,
    /// Slip-rate cap ṡ_max, 1/s (0 = off): the command never exceeds
    /// `P̂_hold + ṡ_max·Iw·v̂/(re·KB)` (the paper controller's guard, see the module docs).
    /// Default 7 /s.
    pub slip_rate_limit_per_s: f64,
    /// Decay of the cap's µ̂ peak-hold, 1/s. Default 0.5 /s.
    pub cap_mu_decay_per_s: f64,
    /// The cap's µ̂ peak-hold is released to µ̂ while ŝ exceeds this (the wheel runs away: the
    /// surface may have changed). 1 = never. Default 0.2 (0.3 left 0.1–0.2 s more lock after
    /// jumps to ice at 15–28 m/s: the dump at `dump_rate_pa_per_s` is slower than the wheel).
    pub cap_release_slip: f64,
    /// The cap engages once ŝ has exceeded this (before, the first application in the linear
    /// zone is not capped: there µ̂ reads only the friction in use, and the cap would ramp the
    /// pressure up by its allowance per sample, slowly at low speed). 0 = from the start, the
    /// default: 0.08 raises the utilisation at 5–7 m/s by 0.1–0.3 but lets the first application
    /// lock the wheel on snow and ice below 25 m/s (0.05–0.47 s on the real bench).
    pub cap_engage_slip: f64,
}

impl Default for BoschParams {
    fn default() -> Self {
        Self {
            model: BenchModel::default(),
            sample_time_s: 0.01,
            estimator: ObserverParams::default(),
            decel_threshold_mps2: 15.0,
            accel_threshold_mps2: 5.0,
            high_accel_threshold_mps2: 40.0,
            slip_threshold: 0.15,
            build_rate_pa_per_s: 1500.0 * BAR_TO_PA,
            dump_rate_pa_per_s: 1500.0 * BAR_TO_PA,
            step_pa: 5.0 * BAR_TO_PA,
            step_interval_samples: 2,
            cutout_speed_mps: 3.0,
            step_lock_fraction: 0.1,
            above_lock_slowdown: 4,
            lock_memory_s: 0.15,
            slip_rate_limit_per_s: 7.0,
            cap_mu_decay_per_s: 0.5,
            cap_release_slip: 0.2,
            cap_engage_slip: 0.0,
        }
    }
}

impl BoschParams {
    /// Checks every field.
    ///
    /// # Errors
    ///
    /// [`ControlError::InvalidParam`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ControlError> {
        const C: &str = "bosch";
        self.model.validate()?;
        self.estimator.validate()?;
        check_range(
            C,
            "sample_time_s",
            self.sample_time_s,
            1e-6,
            1.0,
            "must be in [1e-6, 1] s",
        )?;
        check_positive(C, "decel_threshold_mps2", self.decel_threshold_mps2)?;
        check_positive(C, "accel_threshold_mps2", self.accel_threshold_mps2)?;
        check_range(
            C,
            "high_accel_threshold_mps2",
            self.high_accel_threshold_mps2,
            self.accel_threshold_mps2,
            f64::MAX,
            "must be finite and >= accel_threshold_mps2",
        )?;
        check_range(
            C,
            "slip_threshold",
            self.slip_threshold,
            0.0,
            1.0,
            "must be in [0, 1]",
        )?;
        check_positive(C, "build_rate_pa_per_s", self.build_rate_pa_per_s)?;
        check_positive(C, "dump_rate_pa_per_s", self.dump_rate_pa_per_s)?;
        check_positive(C, "step_pa", self.step_pa)?;
        if self.step_interval_samples == 0 {
            return Err(ControlError::InvalidParam {
                controller: C,
                field: "step_interval_samples",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        check_non_negative(C, "cutout_speed_mps", self.cutout_speed_mps)?;
        check_range(
            C,
            "step_lock_fraction",
            self.step_lock_fraction,
            1e-6,
            1.0,
            "must be in [1e-6, 1]",
        )?;
        if self.above_lock_slowdown == 0 {
            return Err(ControlError::InvalidParam {
                controller: C,
                field: "above_lock_slowdown",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        check_positive(C, "lock_memory_s", self.lock_memory_s)?;
        crate::baseline::validate_cap(
            C,
            self.slip_rate_limit_per_s,
            self.cap_mu_decay_per_s,
            self.cap_release_slip,
            self.cap_engage_slip,
        )?;
        Ok(())
    }
}

/// The phases of the classic cycle (numbered as in the usual description of the Bosch ABS).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BoschPhase {
    /// 1: the driver's demand passes (initial build).
    #[default]
    Build,
    /// 2: −a passed; pressure held until the slip threshold is crossed (or the wheel recovers).
    HoldDecel,
    /// 3: dump while the wheel still decelerates beyond −a.
    Dump,
    /// 4: hold while the wheel re-accelerates.
    HoldAccel,
    /// 5: +A exceeded: build fast while the acceleration stays above +A.
    BuildHigh,
    /// 6: stepped re-application (small steps with holds) until −a is passed again.
    Stepped,
}

impl BoschPhase {
    /// The phase number 1–6.
    #[must_use]
    pub fn number(self) -> u8 {
        match self {
            Self::Build => 1,
            Self::HoldDecel => 2,
            Self::Dump => 3,
            Self::HoldAccel => 4,
            Self::BuildHigh => 5,
            Self::Stepped => 6,
        }
    }
}

/// Classic phase-logic ABS (Bosch-style), on the wheel's circumferential acceleration
/// `a_w = ω̇·re` (from the measured ω) and the estimated slip:
///
/// | phase | pressure | leaves when |
/// |---|---|---|
/// | 1 build | driver's demand | a_w < −a → 2 |
/// | 2 hold | held | ŝ > λ1 → 3; a_w > −a → 6 |
/// | 3 dump | −dump rate | a_w > −a and (ŝ < λ1 or a_w > +a) → 4 |
/// | 4 hold | held | a_w > +A → 5; a_w < +a → 3 if ŝ > λ1, else 6 |
/// | 5 build | +build rate | a_w < +A → 4 |
/// | 6 stepped | +step every n samples | ŝ > λ1 → 3; a_w < −a → 2; reaches the demand → 1 |
///
/// Two departures from the textbook cycle, both needed on this bench and both documented in the
/// README: the dump continues while a wheel that is not re-accelerating is still beyond λ1 (a
/// locked wheel has a_w = 0, which would otherwise end the dump at once, e.g. on ice), and −a
/// during stepped re-application leads to a hold (phase 2), not straight to a dump: here the
/// wheel decelerates beyond −a at every pressure step, long before the peak of the curve.
///
/// Low-µ and high → low µ handling: leaving phase 1 holds the *measured* caliper pressure (the
/// inlet valve closes; the demand it was rising to is not what the caliper has); phase 5 (+A)
/// builds only below λ1; the pressure held when the wheel last ran past λ1 is learned as the lock
/// level, which bounds the re-application steps ([`BoschParams::step_lock_fraction`]) and slows
/// them above it ([`BoschParams::above_lock_slowdown`]) until it is forgotten
/// ([`BoschParams::lock_memory_s`]); every phase is bounded by the slip-rate cap
/// ([`BoschParams::slip_rate_limit_per_s`]).
///
/// Below the cut-out speed the demand passes through. An invalid wheel speed holds the command.
/// The current phase is available from [`Bosch::phase`]; the signals carry µ̂, v̂, ŝ and the slip
/// threshold λ1 as `slip_ref`.
///
/// # Examples
///
/// ```
/// use absbench_control::baseline::{Bosch, BoschParams, BoschPhase};
/// use absbench_core::{Controller, Measurement, Signals};
/// let mut c = Bosch::new(&BoschParams::default())?;
/// let meas = Measurement { wheel_omega_rad_s: 90.0, driver_demand_pa: 1.0e7, ..Measurement::default() };
/// assert_eq!(c.step(&meas, 0.01, &mut Signals::default()).pressure_pa, 1.0e7);
/// assert_eq!(c.phase(), BoschPhase::Build);
/// # Ok::<(), absbench_control::ControlError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Bosch {
    params: BoschParams,
    guard: InputGuard,
    observer: Observer,
    phase: BoschPhase,
    command_pa: Option<f64>,
    samples_since_step: u32,
    /// Pressure held when the wheel last ran past λ1 (learned lock level), Pa; ∞ until learned.
    lock_pa: f64,
    /// Time since the lock level was learned, s.
    lock_age_s: f64,
    cap: SlipRateCap,
}

impl Bosch {
    /// Validates `params` and builds the controller.
    ///
    /// # Errors
    ///
    /// [`ControlError::InvalidParam`] for a bad parameter.
    pub fn new(params: &BoschParams) -> Result<Self, ControlError> {
        params.validate()?;
        Ok(Self {
            params: *params,
            guard: InputGuard::new(&params.model, params.sample_time_s),
            observer: Observer::new(&params.model, &params.estimator),
            phase: BoschPhase::Build,
            command_pa: None,
            samples_since_step: 0,
            lock_pa: f64::INFINITY,
            lock_age_s: 0.0,
            cap: SlipRateCap::default(),
        })
    }

    /// The current phase.
    #[must_use]
    pub fn phase(&self) -> BoschPhase {
        self.phase
    }

    /// One transition of the phase machine and the command it gives.
    fn advance(
        &mut self,
        accel_mps2: f64,
        slip: f64,
        mut held_pa: f64,
        measured_pa: Option<f64>,
        ceiling: f64,
        dt_s: f64,
    ) -> f64 {
        let p = &self.params;
        let below_minus_a = accel_mps2 < -p.decel_threshold_mps2;
        use BoschPhase as B;
        let beyond_slip = slip > p.slip_threshold;
        let previous = self.phase;
        self.phase = match self.phase {
            B::Build if below_minus_a => B::HoldDecel,
            B::HoldDecel if beyond_slip => B::Dump,
            B::HoldDecel if !below_minus_a => B::Stepped,
            B::Dump if !below_minus_a && (!beyond_slip || accel_mps2 > p.accel_threshold_mps2) => {
                B::HoldAccel
            }
            B::HoldAccel if accel_mps2 > p.high_accel_threshold_mps2 && !beyond_slip => {
                B::BuildHigh
            }
            B::HoldAccel if accel_mps2 < p.accel_threshold_mps2 && beyond_slip => B::Dump,
            B::HoldAccel if accel_mps2 < p.accel_threshold_mps2 => B::Stepped,
            B::BuildHigh if accel_mps2 < p.high_accel_threshold_mps2 => B::HoldAccel,
            B::Stepped if beyond_slip => B::Dump,
            B::Stepped if below_minus_a => B::HoldDecel,
            B::Stepped if held_pa >= ceiling => B::Build,
            other => other,
        };
        if previous == B::Build
            && self.phase != B::Build
            && let Some(measured_pa) = measured_pa
        {
            // Holding means closing the inlet valve: the caliper keeps what it has reached, not
            // the demand it was still rising towards.
            held_pa = held_pa.min(measured_pa.max(0.0));
        }
        self.lock_age_s += dt_s;
        if self.phase == B::Dump && previous != B::Dump {
            // The wheel ran past λ1 at this pressure: the lock level for the next re-application.
            self.lock_pa = held_pa;
            self.lock_age_s = 0.0;
        } else if self.lock_age_s > p.lock_memory_s {
            self.lock_pa = f64::INFINITY;
        }
        if self.phase != B::Stepped {
            self.samples_since_step = 0;
        }
        match self.phase {
            B::Build => ceiling,
            B::HoldDecel | B::HoldAccel => held_pa,
            B::Dump => held_pa - p.dump_rate_pa_per_s * dt_s,
            B::BuildHigh => held_pa + p.build_rate_pa_per_s * dt_s,
            B::Stepped => {
                self.samples_since_step += 1;
                let interval = if held_pa >= self.lock_pa {
                    p.step_interval_samples
                        .saturating_mul(p.above_lock_slowdown)
                } else {
                    p.step_interval_samples
                };
                if self.samples_since_step >= interval {
                    self.samples_since_step = 0;
                    // Never below step_lock_fraction·step_pa, so that a lock level learned near
                    // 0 cannot stall the re-application.
                    let step = (p.step_lock_fraction * self.lock_pa)
                        .clamp(p.step_lock_fraction * p.step_pa, p.step_pa);
                    held_pa + step
                } else {
                    held_pa
                }
            }
        }
        .clamp(0.0, ceiling)
    }
}

impl Controller for Bosch {
    fn name(&self) -> &'static str {
        "bosch"
    }

    fn reset(&mut self) {
        self.guard.reset();
        self.observer.reset();
        self.phase = BoschPhase::Build;
        self.command_pa = None;
        self.samples_since_step = 0;
        self.lock_pa = f64::INFINITY;
        self.lock_age_s = 0.0;
        self.cap.reset();
    }

    fn step(&mut self, meas: &Measurement, dt_s: f64, signals: &mut Signals) -> BrakeCommand {
        let input = self.guard.check(meas, dt_s);
        let mut fault_flags = input.fault;
        let obs = self
            .observer
            .update(input.omega_rad_s, input.pressure_pa, input.dt_s);
        if obs.reset {
            fault_flags |= fault::ESTIMATE_RESET;
        }
        let ceiling = input.ceiling_pa;
        let held = self.command_pa.map_or(ceiling, |c| c.min(ceiling));
        let p = &self.params;
        let cap = self.cap.update(
            &p.model,
            obs.mu,
            obs.slip,
            obs.belt_speed_mps,
            p.slip_rate_limit_per_s,
            p.cap_mu_decay_per_s,
            p.cap_release_slip,
            p.cap_engage_slip,
            input.dt_s,
        );
        let accel_mps2 = obs.wheel_accel_rad_s2 * self.params.model.rolling_radius_m;
        let command = if input.omega_rad_s.is_none() || !obs.initialised {
            held
        } else if obs.belt_speed_mps < self.params.cutout_speed_mps {
            self.phase = BoschPhase::Build;
            ceiling
        } else if accel_mps2.is_finite() {
            self.advance(
                accel_mps2,
                obs.slip,
                held,
                input.pressure_pa,
                ceiling.min(cap),
                input.dt_s,
            )
        } else {
            // First valid sample after a gap: no acceleration yet.
            held
        };
        if input.omega_rad_s.is_some() && obs.initialised {
            self.command_pa = Some(command);
        }
        self.observer.note_command(command);
        *signals = Signals {
            mu_est: obs.mu,
            belt_speed_est_mps: obs.belt_speed_mps,
            slip_est: obs.slip,
            slip_ref: self.params.slip_threshold,
            abs_active: modulating(command, ceiling),
            fault: fault_flags,
            ..Signals::default()
        };
        BrakeCommand {
            pressure_pa: command,
        }
    }
}

#[cfg(test)]
mod tests {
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
        let bad: [(&str, BoschParams); 8] = [
            (
                "accel_filter_samples",
                BoschParams {
                    accel_filter_samples: 0,
                    ..BoschParams::default()
                },
            ),
            (
                "accel_filter_samples",
                BoschParams {
                    accel_filter_samples: 9,
                    ..BoschParams::default()
                },
            ),
            (
                "accel_filter_speed_mps",
                BoschParams {
                    accel_filter_speed_mps: -1.0,
                    ..BoschParams::default()
                },
            ),
            (
                "dump_step_fraction",
                BoschParams {
                    dump_step_fraction: 0.0,
                    ..BoschParams::default()
                },
            ),
            (
                "dump_interval_samples",
                BoschParams {
                    dump_interval_samples: 0,
                    ..BoschParams::default()
                },
            ),
            (
                "runaway_slip",
                BoschParams {
                    runaway_slip: f64::NAN,
                    ..BoschParams::default()
                },
            ),
            (
                "hold_timeout_s",
                BoschParams {
                    hold_timeout_s: 0.0,
                    ..BoschParams::default()
                },
            ),
            (
                "reapply_fraction",
                BoschParams {
                    reapply_fraction: 1.5,
                    ..BoschParams::default()
                },
            ),
        ];
        assert!(BoschParams::default().validate().is_ok());
        for (field, p) in bad {
            match p.validate() {
                Err(ControlError::InvalidParam { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{field}: {other:?}"),
            }
        }
    }
}
