//! The bench itself: wheel on a flat belt (paper eq. 2–3), brake, surface, schedules and sensors.

use crate::amplifier::ValveAmplifier;
use crate::brake::{Actuator, BrakeModel};
use crate::error::PlantError;
use crate::friction::combined::Coeffs;
use crate::friction::{Road, TYRE};
use crate::limits::bounds;
use crate::movement::{MovementActuators, MovementParams, Setpoints};
use crate::params::{BenchParams, Integrator};
use crate::schedule::Schedule;
use crate::sensors::{SensorParams, Sensors};
use crate::surface::{SurfacePoint, SurfaceSchedule};
use absbench_core::conventions::{SLIP_SPEED_FLOOR_MPS, slip};
use absbench_core::nominal;
use absbench_core::{Measurement, Truth};

/// Below this belt speed a run is over whatever `stop_speed_mps` says, m/s: under the slip guard
/// the tire force vanishes with the speed, so the belt would only creep towards 0.
pub const STANDSTILL_MPS: f64 = 1e-3;

/// Largest RK4 stability step `λ·h` used when sizing sub-steps (RK4's real-axis limit is ≈ 2.785).
const RK4_STABLE_LAMBDA_H: f64 = 2.5;

/// Upper bound on RK4 sub-steps per plant step.
const RK4_MAX_SUBSTEPS: f64 = 256.0;

/// The combined-slip model at belt speed `v` and wheel speed `w`: the wheel-frame slip
/// κ = slip(v·cos α, ω, re) (today's guard with `Vx` for `v`), the lateral slip
/// sy = v·sin α / max(v·cos α, v_min), and the force coefficients.
#[allow(clippy::too_many_arguments)]
#[inline]
fn combined_at(
    surface: &SurfaceSchedule,
    at: SurfacePoint,
    v: f64,
    w: f64,
    re: f64,
    sin_alpha: f64,
    cos_alpha: f64,
    gamma: f64,
    lf: f64,
) -> (f64, Coeffs) {
    let vx = v * cos_alpha;
    let kappa = slip(vx, w, re);
    let sy = v * sin_alpha / vx.max(SLIP_SPEED_FLOOR_MPS);
    (kappa, surface.coeffs(at, kappa, sy, gamma, lf, &TYRE))
}

/// `max(x, 0)` that keeps a NaN a NaN (`f64::max` would turn it into 0 and hide it).
#[inline]
pub(crate) fn at_least_zero(x: f64) -> f64 {
    if x < 0.0 { 0.0 } else { x }
}

/// Everything needed to build a [`Bench`]: parameters, brake and its amplifier card, surface, the
/// pad-friction schedule, the movement actuators and where they start, sensors.
///
/// The vertical load, camber, slip angle and lateral position are the movement actuators'
/// ([`crate::movement`]): the test program sets their setpoints ([`Bench::set_setpoints`]); they
/// start at `initial_setpoints`.
///
/// `Default`: the nominal parameters ([`absbench_core::nominal`]), hydraulic brake, 0–10 V
/// amplifier, dry asphalt (Burckhardt), straight-line braking at 3200 N, pad factor 1, realistic
/// sensors, initial belt speed 27.2 m/s.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchConfig {
    /// Physical parameters.
    pub params: BenchParams,
    /// How the command reaches the caliper.
    pub brake: BrakeModel,
    /// The belt surface over the run.
    pub surface: SurfaceSchedule,
    /// The valve amplifier's voltage–pressure map.
    pub amplifier: ValveAmplifier,
    /// The movement actuators' lags.
    pub movement: MovementParams,
    /// Where the movement actuators start (positions and setpoints at t = 0).
    pub initial_setpoints: Setpoints,
    /// Brake-pad friction factor over time, multiplying KB (dimensionless, nominal 1; Table I's
    /// "variation in the adhesion of brake pads").
    pub pad_friction: Schedule,
    /// Sensors.
    pub sensors: SensorParams,
    /// Initial belt speed v0, m/s, in `[0, params.limits.max_belt_speed_mps]`; the wheel starts
    /// rolling freely at ω0 = v0/re. Default 27.2.
    pub initial_speed_mps: f64,
}

impl Default for BenchConfig {
    fn default() -> Self {
        let params = BenchParams::default();
        Self::new(
            params,
            SurfaceSchedule::constant(Road::DryAsphalt.burckhardt()),
        )
    }
}

impl BenchConfig {
    /// A configuration with the given parameters and surface: hydraulic brake, the default
    /// amplifier for `params.max_pressure_pa`, straight-line braking at the load
    /// `params.normal_load_n`, pad factor 1, realistic sensors, v0 = 27.2 m/s.
    #[must_use]
    pub fn new(params: BenchParams, surface: SurfaceSchedule) -> Self {
        Self {
            params,
            brake: BrakeModel::default(),
            surface,
            amplifier: ValveAmplifier::for_max_pressure(params.max_pressure_pa),
            movement: MovementParams::default(),
            initial_setpoints: Setpoints::straight(params.normal_load_n),
            pad_friction: Schedule::constant(1.0),
            sensors: SensorParams::default(),
            initial_speed_mps: nominal::INITIAL_SPEED_MPS,
        }
    }

    /// Checks everything.
    ///
    /// # Errors
    ///
    /// [`PlantError::InvalidParam`] or [`PlantError::OutOfRange`] naming the field, the value and the
    /// range, from [`BenchParams::validate`], [`crate::HydraulicParams::validate_for_step`],
    /// [`SensorParams::validate`], [`SurfaceSchedule::validate`] (curve coefficients and µ ≤ 3),
    /// [`ValveAmplifier::validate`], [`MovementParams::validate`], the initial setpoints (within
    /// the ranges of `params.limits`: load default [0, 10 000] N, camber ±8°, slip angle ±15°,
    /// lateral ±0.1 m), the pad-friction schedule (in [0, 10]) and the initial speed (within the
    /// belt speed range `[0, params.limits.max_belt_speed_mps]`, default 200 km/h).
    pub fn validate(&self) -> Result<(), PlantError> {
        self.params.validate()?;
        if let BrakeModel::Hydraulic(h) = &self.brake {
            h.validate_for_step(self.params.dt_s)?;
        }
        self.sensors.validate()?;
        self.surface.validate()?;
        self.amplifier.validate()?;
        self.movement.validate()?;
        let limits = &self.params.limits;
        self.initial_setpoints
            .validate("initial_setpoints.", limits)?;
        self.pad_friction.validate_range(
            "pad_friction",
            bounds::PAD_FRICTION.min,
            bounds::PAD_FRICTION.max,
        )?;
        limits
            .check_belt_speed_mps(self.initial_speed_mps)
            .map_err(|e| PlantError::limit("initial_speed_mps", e))
    }
}

/// What a plant step reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepOutcome {
    /// The belt is still moving.
    Running,
    /// The belt speed is at or below `stop_speed_mps` (or [`STANDSTILL_MPS`]): the run is over.
    /// Stepping further is allowed; the bench stays at rest under braking.
    Stopped,
    /// A state quantity went non-finite (NaN or ±∞) in this step or an earlier one; see
    /// [`Bench::non_finite`] for which one and when. Sticky: every later step reports it too. The
    /// state keeps the non-finite values (they are never clipped to 0), and the run should end
    /// with an error.
    NonFinite,
}

/// The first state quantity that went non-finite during a run, and when ([`Bench::non_finite`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NonFinite {
    /// The quantity, named like the [`BenchState`] field: `belt_speed_mps`, `wheel_omega_rad_s`,
    /// `slip`, `mu`, `mu_slope` (dµ/ds, used by the integrator), `tire_force_n` or
    /// `lateral_force_n`.
    pub quantity: &'static str,
    /// Simulated time of the state that holds it, s.
    pub t_s: f64,
    /// The value (NaN, `inf` or `-inf`).
    pub value: f64,
}

impl std::fmt::Display for NonFinite {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "`{}` went non-finite ({}) at t = {} s",
            self.quantity,
            self.value,
            crate::fmt::fmt_num(self.t_s)
        )
    }
}

/// The bench's true state after a step, for traces and metrics. Controllers never see it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BenchState {
    /// Time, s (`tick · dt_s`).
    pub t_s: f64,
    /// Belt surface speed v, m/s (≥ 0).
    pub belt_speed_mps: f64,
    /// Belt travel since the start, m.
    pub belt_distance_m: f64,
    /// Wheel angular speed ω, rad/s (≥ 0).
    pub wheel_omega_rad_s: f64,
    /// Wheel angle since the start, rad.
    pub wheel_angle_rad: f64,
    /// Slip s by eq. 1 with the low-speed guard (dimensionless); with a slip angle, the wheel-frame
    /// slip κ (eq. 1 with `v·cos α` for v).
    pub slip: f64,
    /// Friction coefficient in use, Fx/Fz (dimensionless): λ(Fz)·µ(s) on the straight path.
    pub mu: f64,
    /// Peak µ* of the surface under the wheel (during a ramp: of the blended curve), times the
    /// tyre's load factor λ(Fz) (1 at the nominal load).
    pub peak_mu: f64,
    /// Slip s* at that peak.
    pub peak_slip: f64,
    /// The last pressure command, Pa (before clipping).
    pub commanded_pressure_pa: f64,
    /// Caliper pressure PB, Pa, in [0, p_max].
    pub caliper_pressure_pa: f64,
    /// Brake torque TB = KB·pad·PB, N·m.
    pub brake_torque_nm: f64,
    /// Longitudinal tire force Fx = µ·Fz in the wheel frame, N.
    pub tire_force_n: f64,
    /// Belt deceleration F_belt·RT²/IB, m/s², with the tyre force along the belt
    /// `F_belt = Fx·cos α + Fy·sin α` (Fx when α = 0).
    pub belt_decel_mps2: f64,
    /// Vertical load Fz, N (the vertical actuator's position: `movement.normal_load_n`).
    pub normal_load_n: f64,
    /// Lateral tire force Fy, N, in the wheel's frame (ISO sign: positive to the wheel's left).
    pub lateral_force_n: f64,
    /// Self-aligning moment Mz, N·m (0 where the tire model gives none).
    pub aligning_moment_nm: f64,
    /// Side-force coefficient µy = Fy/Fz (dimensionless).
    pub mu_y: f64,
    /// The movement actuators' positions (camber, slip angle, load, lateral position).
    pub movement: Setpoints,
    /// The movement actuators' setpoints (as commanded, clamped to the bench's ranges).
    pub movement_setpoints: Setpoints,
    /// Pad friction factor (dimensionless).
    pub pad_friction: f64,
    /// Index of the surface segment under the wheel.
    pub segment: usize,
    /// Blend weight of that segment, in [0, 1] (below 1 during a ramp).
    pub surface_weight: f64,
    /// Whether the wheel is locked (ω = 0 held by the brake).
    pub wheel_locked: bool,
}

/// The IMMa tire test bench: a wheel braked on a flat steel belt driven by drums.
///
/// Step it at `dt_s` with [`Bench::step`]; between steps a sampled controller reads
/// [`Bench::measure`] and its command is held. [`Bench::state`] and [`Bench::truth`] give the true
/// state for traces, metrics and oracle controllers.
///
/// # Model
///
/// Paper eq. 2–3 with TM = 0 (see [`BenchParams`]). A locked wheel (ω = 0 and TB ≥ Fx·re) stays
/// locked: the brake's static friction holds it, and slip is 1. ω ≥ 0 always. Sign conventions:
/// [`absbench_core::conventions`].
///
/// The tyre: with the slip angle α and camber γ (the actuators' actual positions) both exactly 0
/// the bench takes the longitudinal path, `Fx = λ(Fz)·µ(s)·Fz` with no side force (λ, the load
/// factor, is exactly 1 at the nominal 3200 N, so that path is bit for bit the longitudinal-only
/// model there). Otherwise it evaluates the combined-slip model of [`crate::friction::combined`]:
/// the wheel-frame speed `Vx = v·cos α` gives the slip κ (today's guard with Vx for v), the lateral
/// slip is `v·sin α / max(Vx, 0.1 m/s)`, and the model gives Fx (wheel frame), Fy and Mz. The wheel
/// equation is unchanged with that Fx; **the belt is slowed by the tyre force along the belt's
/// direction**, `F_belt = Fx·cos α + Fy·sin α`, so a cornering tyre drags the belt even without
/// braking (induced drag). `BenchState::tire_force_n` stays Fx and `mu` stays Fx/Fz;
/// `lateral_force_n`, `aligning_moment_nm`, `mu_y` hold Fy, Mz, Fy/Fz; `belt_decel_mps2` comes from
/// F_belt. α, γ and Fz are held over a step. Semi-implicit Euler takes its stiffness from
/// ∂Fx/∂κ (exact for the resultant form, without the weighting function's own κ-dependence for
/// Pacejka); RK4 evaluates the combined model at every stage.
#[derive(Debug, Clone)]
pub struct Bench {
    cfg: BenchConfig,
    actuator: Actuator,
    movers: MovementActuators,
    sensors: Sensors,
    state: BenchState,
    mu_slope: f64,
    tick: u64,
    belt_gain_m_per_kg: f64,
    /// Whether pad friction or surface change over the run (otherwise their values are set once at
    /// construction and the step skips their look-ups).
    time_varying: bool,
    /// The tyre's load factor λ(Fz) on the friction level (exactly 1 at the nominal load).
    load_factor: f64,
    /// `sin α`, `cos α` of the slip angle's actual position.
    sin_alpha: f64,
    cos_alpha: f64,
    /// Whether α = γ = 0 exactly: the longitudinal path, bit for bit the longitudinal-only model.
    straight: bool,
    /// The peak µ* of the surface under the wheel before the load factor.
    surface_peak_mu: f64,
    /// The first quantity that went non-finite (sticky; `None` while everything is finite).
    non_finite: Option<NonFinite>,
}

impl Bench {
    /// Validates the configuration and builds the bench at t = 0: belt at `initial_speed_mps`,
    /// wheel rolling freely, no brake pressure.
    ///
    /// # Errors
    ///
    /// Everything [`BenchConfig::validate`] rejects.
    pub fn new(config: BenchConfig) -> Result<Bench, PlantError> {
        config.validate()?;
        Ok(Self::build(config))
    }

    /// Returns to t = 0 with the same configuration, sensor seed included: the same commands then
    /// give the same run, bit for bit. Allocates (it rebuilds the bench); not for the hot path.
    pub fn reset(&mut self) {
        *self = Self::build(self.cfg.clone());
    }

    /// Builds a bench from a validated configuration.
    fn build(config: BenchConfig) -> Bench {
        let p = config.params;
        let v0 = config.initial_speed_mps;
        let omega0 = v0 / p.rolling_radius_m;
        let actuator = Actuator::new(&config.brake, p.max_pressure_pa, p.dt_s);
        let sensors = Sensors::new(config.sensors, omega0);
        let movers = MovementActuators::new(
            &config.movement,
            &p.limits,
            config.initial_setpoints,
            p.dt_s,
        );
        let mut bench = Bench {
            actuator,
            movers,
            sensors,
            state: BenchState {
                belt_speed_mps: v0,
                wheel_omega_rad_s: omega0,
                ..BenchState::default()
            },
            mu_slope: 0.0,
            tick: 0,
            belt_gain_m_per_kg: p.drum_radius_m * p.drum_radius_m / p.belt_inertia_kg_m2,
            time_varying: !(config.pad_friction.is_constant()
                && config.surface.segments().len() == 1),
            non_finite: None,
            load_factor: 1.0,
            sin_alpha: 0.0,
            cos_alpha: 1.0,
            straight: true,
            surface_peak_mu: 0.0,
            cfg: config,
        };
        bench.update_inputs(0.0);
        bench.update_movement();
        bench.update_derived(0.0);
        bench.check_finite();
        bench
    }

    /// The configuration the bench was built from.
    #[must_use]
    pub fn config(&self) -> &BenchConfig {
        &self.cfg
    }

    /// The plant step, s.
    #[must_use]
    pub fn dt_s(&self) -> f64 {
        self.cfg.params.dt_s
    }

    /// Steps taken since the start.
    #[must_use]
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// Time since the start, s: `tick as f64 * dt_s` (never accumulated).
    #[must_use]
    pub fn t_s(&self) -> f64 {
        self.tick as f64 * self.cfg.params.dt_s
    }

    /// The valve amplifier's voltage–pressure map.
    #[must_use]
    pub fn amplifier(&self) -> &ValveAmplifier {
        &self.cfg.amplifier
    }

    /// Sets the movement actuators' setpoints (clamped to the bench's ranges; a non-finite one
    /// holds that actuator). They take effect from the next [`Bench::step`]. No allocation.
    pub fn set_setpoints(&mut self, setpoints: &Setpoints) {
        self.movers.set(setpoints);
        self.state.movement_setpoints = self.movers.setpoints();
    }

    /// Holds every movement actuator where it is.
    pub fn hold_movements(&mut self) {
        self.movers.hold();
        self.state.movement_setpoints = self.movers.setpoints();
    }

    /// The movement actuators' positions, as the bench's position sensors read them (exact).
    #[must_use]
    pub fn movement_positions(&self) -> Setpoints {
        self.movers.positions()
    }

    /// The lateral force the tire would give now with the wheel rolling freely (no longitudinal
    /// slip, κ = 0), at the same slip angle (lateral slip tan α), camber, load and surface, N: the
    /// reference of the side force kept while braking. 0 at α = γ = 0. No allocation.
    #[must_use]
    pub fn free_rolling_lateral_force_n(&self) -> f64 {
        let st = &self.state;
        let at = SurfacePoint {
            index: st.segment,
            weight: st.surface_weight,
        };
        let sy = self.sin_alpha / self.cos_alpha;
        let c =
            self.cfg
                .surface
                .coeffs(at, 0.0, sy, st.movement.camber_rad, self.load_factor, &TYRE);
        c.mu_y * st.normal_load_n
    }

    /// The true state (for traces and metrics).
    #[must_use]
    pub fn state(&self) -> &BenchState {
        &self.state
    }

    /// The first state quantity that went non-finite, with its time and value; `None` while every
    /// quantity is finite. Sticky: set by the [`Bench::step`] where it happens (then that step and
    /// every later one return [`StepOutcome::NonFinite`]), cleared only by [`Bench::reset`].
    /// Checked every step: belt and wheel speed, slip, µ, dµ/ds, the tire force and the lateral
    /// force.
    #[must_use]
    pub fn non_finite(&self) -> Option<NonFinite> {
        self.non_finite
    }

    /// Whether the run is over: belt speed at or below `stop_speed_mps` or [`STANDSTILL_MPS`].
    #[must_use]
    pub fn is_stopped(&self) -> bool {
        let v = self.state.belt_speed_mps;
        v <= self.cfg.params.stop_speed_mps || v <= STANDSTILL_MPS
    }

    /// What a controller may see now: the sensors' readings, with `truth: None`. The pressure and
    /// belt-speed noise is a function of the seed and the plant tick (counter-based), so reading
    /// the sensors once per control period or at 1 kHz gives the same value at the same tick. No
    /// allocation.
    pub fn measure(&self, driver_demand_pa: f64) -> Measurement {
        let t_s = self.t_s();
        let s = &self.state;
        let wheel = self.sensors.wheel_speed(t_s, s.wheel_omega_rad_s);
        let (caliper, belt) = (s.caliper_pressure_pa, s.belt_speed_mps);
        let brake_pressure_pa = self.sensors.pressure(caliper, self.tick);
        let belt_speed_mps = self.sensors.belt_speed(belt, self.tick);
        Measurement {
            t_s,
            wheel_omega_rad_s: wheel,
            brake_pressure_pa,
            driver_demand_pa,
            belt_speed_mps,
            truth: None,
        }
    }

    /// The ground truth an oracle controller may know.
    #[must_use]
    pub fn truth(&self) -> Truth {
        let s = &self.state;
        Truth {
            belt_speed_mps: s.belt_speed_mps,
            wheel_omega_rad_s: s.wheel_omega_rad_s,
            peak_slip: s.peak_slip,
            peak_mu: s.peak_mu,
            caliper_pressure_pa: s.caliper_pressure_pa,
        }
    }

    /// Advances one plant step `dt_s` with the pressure command held over it. No allocation, no
    /// panic; a NaN command counts as 0, the actuator clips the rest to [0, p_max] (the command is
    /// the controller's output: the runner checks it).
    ///
    /// Returns [`StepOutcome::NonFinite`] once a state quantity has gone non-finite (see
    /// [`Bench::non_finite`]), else [`StepOutcome::Stopped`] once the belt is at the stop speed,
    /// else [`StepOutcome::Running`].
    pub fn step(&mut self, pressure_command_pa: f64) -> StepOutcome {
        let dt = self.cfg.params.dt_s;
        let pb = self.actuator.step(pressure_command_pa);
        let st = &self.state;
        let (v0, w0, angle0) = (st.belt_speed_mps, st.wheel_omega_rad_s, st.wheel_angle_rad);
        let tb = self.cfg.params.brake_gain_nm_per_pa * st.pad_friction * pb;
        let fz = st.normal_load_n;
        let (v1, w1) = match self.cfg.params.integrator {
            Integrator::SemiImplicitEuler => self.semi_implicit_euler(v0, w0, fz, tb),
            Integrator::Rk4 => {
                let at = SurfacePoint {
                    index: st.segment,
                    weight: st.surface_weight,
                };
                self.rk4(v0, w0, at, fz, tb)
            }
        };
        let angle1 = angle0 + 0.5 * dt * (w0 + w1);
        let t0 = self.tick as f64 * dt;
        self.sensors.on_step(t0, dt, angle0, angle1);
        self.tick += 1;
        if !self.movers.settled() {
            self.movers.step();
            self.update_movement();
        }
        let st = &mut self.state;
        st.belt_distance_m += 0.5 * dt * (v0 + v1);
        st.belt_speed_mps = v1;
        st.wheel_omega_rad_s = w1;
        st.wheel_angle_rad = angle1;
        st.commanded_pressure_pa = pressure_command_pa;
        st.caliper_pressure_pa = pb;
        st.wheel_locked = w1 == 0.0 && v0 > 0.0;
        let t1 = self.tick as f64 * dt;
        self.update_derived(t1);
        self.check_finite();
        if self.non_finite.is_some() {
            StepOutcome::NonFinite
        } else if self.is_stopped() {
            StepOutcome::Stopped
        } else {
            StepOutcome::Running
        }
    }

    /// Sets the sticky non-finite flag if a state quantity is NaN or infinite and the flag is not
    /// set yet. One test on the finite path, no allocation.
    #[inline]
    fn check_finite(&mut self) {
        let st = &self.state;
        // x·0 is 0 for every finite x and NaN for NaN and ±∞, and the sum cannot overflow. These
        // four cover the rest: with finite speeds the slip is finite (re ≤ 1 m, v ≥ 0 and the
        // denominator ≥ 0.1 m/s), a NaN slip gives a NaN µ, and a non-finite µ a non-finite force.
        let all_finite = (st.belt_speed_mps * 0.0
            + st.wheel_omega_rad_s * 0.0
            + self.mu_slope * 0.0
            + st.tire_force_n * 0.0
            + st.lateral_force_n * 0.0)
            == 0.0;
        if !all_finite && self.non_finite.is_none() {
            self.non_finite = Some(self.first_non_finite());
        }
    }

    /// Which quantity is non-finite: the first in the order of computation (speeds, slip, µ,
    /// slope, force).
    #[cold]
    #[inline(never)]
    fn first_non_finite(&self) -> NonFinite {
        let st = &self.state;
        let candidates = [
            ("belt_speed_mps", st.belt_speed_mps),
            ("wheel_omega_rad_s", st.wheel_omega_rad_s),
            ("slip", st.slip),
            ("mu", st.mu),
            ("mu_slope", self.mu_slope),
            ("tire_force_n", st.tire_force_n),
            ("lateral_force_n", st.lateral_force_n),
        ];
        let (quantity, value) = candidates
            .into_iter()
            .find(|(_, v)| !v.is_finite())
            .unwrap_or(("unknown", f64::NAN));
        NonFinite {
            quantity,
            t_s: st.t_s,
            value,
        }
    }

    /// Recomputes the quantities that follow from (t, v, ω, d, PB): schedules, surface, slip, µ.
    fn update_derived(&mut self, t_s: f64) {
        if self.time_varying {
            self.update_inputs(t_s);
        }
        let p = &self.cfg.params;
        let st = &mut self.state;
        st.t_s = t_s;
        let at = SurfacePoint {
            index: st.segment,
            weight: st.surface_weight,
        };
        let lf = self.load_factor;
        if self.straight {
            // The longitudinal path (α = γ = 0): Fx = λ·µ(s)·Fz, no side force.
            st.slip = slip(st.belt_speed_mps, st.wheel_omega_rad_s, p.rolling_radius_m);
            let (mu, slope) = self.cfg.surface.mu_and_slope(at, st.slip);
            st.mu = mu * lf;
            self.mu_slope = slope * lf;
            st.tire_force_n = st.mu * st.normal_load_n;
            st.belt_decel_mps2 = st.tire_force_n * self.belt_gain_m_per_kg;
            // Fy, Mz and µy are 0 here: set so when the path was entered (`update_movement`).
        } else {
            let (kappa, c) = combined_at(
                &self.cfg.surface,
                at,
                st.belt_speed_mps,
                st.wheel_omega_rad_s,
                p.rolling_radius_m,
                self.sin_alpha,
                self.cos_alpha,
                st.movement.camber_rad,
                lf,
            );
            let fz = st.normal_load_n;
            st.slip = kappa;
            st.mu = c.mu_x;
            self.mu_slope = c.dmu_x;
            st.tire_force_n = c.mu_x * fz;
            st.lateral_force_n = c.mu_y * fz;
            st.aligning_moment_nm = c.mz_m * fz;
            st.mu_y = c.mu_y;
            // The belt is slowed by the tyre force along its direction.
            let belt_force_n =
                st.tire_force_n * self.cos_alpha + st.lateral_force_n * self.sin_alpha;
            st.belt_decel_mps2 = belt_force_n * self.belt_gain_m_per_kg;
        }
        st.brake_torque_nm = p.brake_gain_nm_per_pa * st.pad_friction * st.caliper_pressure_pa;
    }

    /// Copies the movement actuators' positions and setpoints into the state.
    fn update_movement(&mut self) {
        let st = &mut self.state;
        st.movement = self.movers.positions();
        st.movement_setpoints = self.movers.setpoints();
        st.normal_load_n = st.movement.normal_load_n;
        self.load_factor = TYRE.load_factor(st.normal_load_n);
        st.peak_mu = self.surface_peak_mu * self.load_factor;
        let alpha = st.movement.slip_angle_rad;
        (self.sin_alpha, self.cos_alpha) = alpha.sin_cos();
        self.straight = alpha == 0.0 && st.movement.camber_rad == 0.0;
        if self.straight {
            st.lateral_force_n = 0.0;
            st.aligning_moment_nm = 0.0;
            st.mu_y = 0.0;
        }
    }

    /// Looks up the Table I inputs at `t_s`: pad friction, surface segment and its peak.
    fn update_inputs(&mut self, t_s: f64) {
        let st = &mut self.state;
        st.pad_friction = self.cfg.pad_friction.at(t_s);
        let at = self.cfg.surface.locate(t_s, st.belt_distance_m);
        st.segment = at.index;
        st.surface_weight = at.weight;
        (st.peak_slip, self.surface_peak_mu) = self.cfg.surface.peak(at);
        st.peak_mu = self.surface_peak_mu * self.load_factor;
    }

    /// Linearly implicit Euler on ω (through dFx/dω = −Fz·re·µ'(s)/v), explicit Euler on v.
    fn semi_implicit_euler(&self, v0: f64, w0: f64, fz: f64, tb: f64) -> (f64, f64) {
        let p = &self.cfg.params;
        let dt = p.dt_s;
        let re = p.rolling_radius_m;
        let fx = self.state.mu * fz;
        let tire_torque = fx * re;
        // The slip's denominator: v on the longitudinal path, max(v·cos α, v_min) otherwise.
        let vx = if self.straight {
            v0
        } else {
            v0 * self.cos_alpha
        };
        let w1 = if w0 <= 0.0 && tire_torque <= tb {
            // Static friction of the brake holds the locked wheel.
            0.0
        } else {
            let f = (tire_torque - tb) / p.wheel_inertia_kg_m2;
            let k = fz * re * re * self.mu_slope
                / (p.wheel_inertia_kg_m2 * vx.max(SLIP_SPEED_FLOOR_MPS));
            at_least_zero(w0 + dt * f / (1.0 + dt * at_least_zero(k)))
        };
        let v1 = if self.straight {
            at_least_zero(v0 - dt * self.belt_gain_m_per_kg * fx)
        } else {
            at_least_zero(v0 - dt * self.state.belt_decel_mps2)
        };
        (v1, w1)
    }

    /// Classic RK4 on (v, ω) with the surface, load, pad factor and pressure frozen over the step;
    /// sub-stepped at low speed to stay inside RK4's stability region.
    fn rk4(&self, v0: f64, w0: f64, at: SurfacePoint, fz: f64, tb: f64) -> (f64, f64) {
        let p = &self.cfg.params;
        let re = p.rolling_radius_m;
        let iw = p.wheel_inertia_kg_m2;
        let surface = &self.cfg.surface;
        let lf = self.load_factor;
        let (sa, ca) = (self.sin_alpha, self.cos_alpha);
        // The wheel's angular acceleration under the tyre force `fx` (the locked wheel held).
        let wheel = move |w: f64, fx: f64| {
            if w <= 0.0 && fx * re <= tb {
                0.0
            } else {
                (fx * re - tb) / iw
            }
        };
        let lambda =
            fz * re * re * surface.max_slope() * lf / (iw * (v0 * ca).max(SLIP_SPEED_FLOOR_MPS));
        let n = (p.dt_s * lambda / RK4_STABLE_LAMBDA_H)
            .ceil()
            .clamp(1.0, RK4_MAX_SUBSTEPS);
        let h = p.dt_s / n;
        let gain = self.belt_gain_m_per_kg;
        // Two monomorphic loops: the straight one is the longitudinal-only model's, unchanged.
        if self.straight {
            rk4_steps(v0, w0, h, n as u32, |v: f64, w: f64| {
                let v = at_least_zero(v);
                let w = at_least_zero(w);
                let (mu, _) = surface.mu_and_slope(at, slip(v, w, re));
                let fx = mu * lf * fz;
                (-gain * fx, wheel(w, fx))
            })
        } else {
            let gamma = self.state.movement.camber_rad;
            rk4_steps(v0, w0, h, n as u32, |v: f64, w: f64| {
                let v = at_least_zero(v);
                let w = at_least_zero(w);
                let (_, c) = combined_at(surface, at, v, w, re, sa, ca, gamma, lf);
                let (fx, fy) = (c.mu_x * fz, c.mu_y * fz);
                (-gain * (fx * ca + fy * sa), wheel(w, fx))
            })
        }
    }
}

/// `n` classic RK4 steps of size `h` on (v, ω) with the derivative `deriv`, floored at 0.
#[inline(always)]
fn rk4_steps(
    v0: f64,
    w0: f64,
    h: f64,
    n: u32,
    deriv: impl Fn(f64, f64) -> (f64, f64),
) -> (f64, f64) {
    let (mut v, mut w) = (v0, w0);
    for _ in 0..n {
        let (a1, b1) = deriv(v, w);
        let (a2, b2) = deriv(v + 0.5 * h * a1, w + 0.5 * h * b1);
        let (a3, b3) = deriv(v + 0.5 * h * a2, w + 0.5 * h * b2);
        let (a4, b4) = deriv(v + h * a3, w + h * b3);
        v = at_least_zero(v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4));
        w = at_least_zero(w + h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4));
    }
    (v, w)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::friction::FrictionCurve;
    use crate::surface::{SegmentStart, SurfaceSegment};

    /// A bench on a surface whose second segment (from t = 0.05 s) has a NaN coefficient, built
    /// without validation (which would refuse it): the way a curve that overflows behaves.
    fn poisoned(integrator: Integrator) -> Bench {
        let good = Road::DryAsphalt.burckhardt();
        let bad = FrictionCurve::Burckhardt {
            c1: 1.0,
            c2: f64::NAN,
            c3: 0.5,
        };
        let surface = SurfaceSchedule::prepare(vec![
            SurfaceSegment::new(SegmentStart::Time(0.0), good, "dry"),
            SurfaceSegment::new(SegmentStart::Time(0.05), bad, "bad"),
        ]);
        let mut config = BenchConfig::new(BenchParams::default(), surface);
        config.params.integrator = integrator;
        config.brake = BrakeModel::Ideal;
        config.sensors = SensorParams::ideal();
        assert!(config.validate().is_err());
        Bench::build(config)
    }

    #[test]
    fn a_nan_is_flagged_where_it_arises_not_reported_as_a_stop() {
        for integrator in [Integrator::SemiImplicitEuler, Integrator::Rk4] {
            let mut b = poisoned(integrator);
            let mut outcome = StepOutcome::Running;
            for _ in 0..1000 {
                outcome = b.step(2.0e6);
                if outcome != StepOutcome::Running {
                    break;
                }
            }
            assert_eq!(outcome, StepOutcome::NonFinite, "{integrator:?}");
            let nf = b.non_finite().expect("flagged");
            assert_eq!(nf.quantity, "mu");
            assert!(nf.value.is_nan());
            assert!((nf.t_s - 0.05).abs() < 1e-12, "{}", nf.t_s);
            assert_eq!(b.tick(), 500);
            assert_eq!(nf.to_string(), "`mu` went non-finite (NaN) at t = 0.05 s");
            // Sticky, and the NaN is not laundered into a stopped belt.
            assert_eq!(b.step(0.0), StepOutcome::NonFinite);
            assert!(b.state().belt_speed_mps.is_nan(), "{integrator:?}");
            assert!(!b.is_stopped());
            assert_eq!(b.non_finite().unwrap().t_s, nf.t_s);
            assert!(b.measure(0.0).belt_speed_mps.is_nan());
            // Reset clears it.
            b.reset();
            assert_eq!(b.non_finite(), None);
        }
    }

    #[test]
    fn a_nan_on_the_combined_path_is_flagged_too() {
        for integrator in [Integrator::SemiImplicitEuler, Integrator::Rk4] {
            let mut b = poisoned(integrator);
            b.set_setpoints(&Setpoints {
                slip_angle_rad: 0.05,
                camber_rad: 0.01,
                ..Setpoints::straight(3200.0)
            });
            let mut outcome = StepOutcome::Running;
            for _ in 0..1000 {
                outcome = b.step(2.0e6);
                if outcome != StepOutcome::Running {
                    break;
                }
            }
            assert!(!b.straight, "{integrator:?}");
            assert_eq!(outcome, StepOutcome::NonFinite, "{integrator:?}");
            let nf = b.non_finite().expect("flagged");
            assert_eq!(nf.quantity, "mu", "{integrator:?}");
            assert!((nf.t_s - 0.05).abs() < 1e-12, "{}", nf.t_s);
            assert!(b.state().lateral_force_n.is_nan());
        }
    }

    #[test]
    fn back_on_the_straight_path_the_side_force_is_zero() {
        let mut config = BenchConfig::default();
        config.initial_setpoints.slip_angle_rad = 0.05;
        let mut b = Bench::new(config).unwrap();
        b.step(0.0);
        assert!(!b.straight && b.state().lateral_force_n > 0.0);
        // The actuators back at α = 0 exactly (as after they settle there).
        let p = b.cfg.params;
        let straight = Setpoints::straight(p.normal_load_n);
        b.movers = MovementActuators::new(&b.cfg.movement, &p.limits, straight, p.dt_s);
        b.update_movement();
        b.update_derived(b.t_s());
        let st = b.state();
        assert!(b.straight);
        assert_eq!(
            (st.lateral_force_n, st.aligning_moment_nm, st.mu_y),
            (0.0, 0.0, 0.0)
        );
    }

    #[test]
    fn a_nan_at_construction_is_flagged_at_t_0() {
        let config = BenchConfig {
            surface: SurfaceSchedule::constant(FrictionCurve::Burckhardt {
                c1: 1.0,
                c2: f64::NAN,
                c3: 0.5,
            }),
            ..BenchConfig::default()
        };
        let mut b = Bench::build(config);
        let nf = b.non_finite().expect("flagged at construction");
        assert_eq!((nf.quantity, nf.t_s), ("mu", 0.0));
        assert!(nf.value.is_nan());
        assert_eq!(b.step(1e7), StepOutcome::NonFinite);
    }

    #[test]
    fn at_least_zero_keeps_nan() {
        assert_eq!(at_least_zero(-1.0), 0.0);
        assert_eq!(at_least_zero(2.5), 2.5);
        assert!(at_least_zero(f64::NAN).is_nan());
        assert_eq!(at_least_zero(f64::NEG_INFINITY), 0.0);
        assert_eq!(at_least_zero(f64::INFINITY), f64::INFINITY);
    }
}
