//! The paper's fuzzy ABS controller (Cabrera et al. 2005, Fig. 5).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use absbench_core::{BrakeCommand, Controller, Measurement, Signals, fault, units::BAR_TO_PA};
use absbench_fuzzy::Fis;

use crate::LoadedFis;
use crate::error::{ControlError, check_non_negative, check_positive, check_range};
use crate::estimate::{Observer, ObserverParams};
use crate::fis_role::Role;
use crate::front_end::FrontEnd;
use crate::fuzzy_block::FuzzyBlock;
use crate::model::BenchModel;
use crate::shipped;

/// The second input of the road-type block.
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase")
)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RoadInput {
    /// Slip ŝ (paper Fig. 8(a)); the paper's choice for the controller (Fig. 5).
    #[default]
    Slip,
    /// Slope of the µ–s curve, dµ/ds ≈ (µ̂(t) − µ̂(t−1)) / (ŝ(t) − ŝ(t−1)) (paper Fig. 8(b)).
    Slope,
}

impl RoadInput {
    /// The name used in files and on the command line: `slip` or `slope`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Slip => "slip",
            Self::Slope => "slope",
        }
    }

    /// Parses [`RoadInput::name`].
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "slip" => Some(Self::Slip),
            "slope" => Some(Self::Slope),
            _ => None,
        }
    }
}

/// Parameters of [`PaperFuzzy`]. `Default` is the paper's controller with the numbers of `docs/model.md`.
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[derive(Debug, Clone, PartialEq)]
pub struct PaperFuzzyParams {
    /// The controller's model of the bench (Table V).
    #[cfg_attr(feature = "serde", serde(skip))]
    pub model: BenchModel,
    /// Sample time tm, s; used when the runner's `dt_s` is invalid. Default 0.01 s (paper).
    #[cfg_attr(feature = "serde", serde(skip))]
    pub sample_time_s: f64,
    /// The estimator chain (RLS eq. 4–5, v̂ eq. 6, ŝ eq. 1) and its guards; `[controller.estimator]`
    /// in a scenario. Default [`ObserverParams::default`] (the paper's λ = 0.9, P(0) = 10, c = 1000).
    pub estimator: ObserverParams,
    /// Second input of the road-type block. Default [`RoadInput::Slip`].
    pub road_input: RoadInput,
    /// s_ref = `slip_ref_gain`·road type. Default 0.3 (paper).
    pub slip_ref_gain: f64,
    /// Below this estimated belt speed the driver's demand passes straight through, m/s.
    /// Default 3 m/s.
    pub cutout_speed_mps: f64,
    /// ABS engages (and stays engaged down to the cut-out speed) when ŝ exceeds this. Default 0.08.
    pub engage_slip: f64,
    /// … or, if > 0, when the wheel's circumferential deceleration `−ω̇·re` exceeds this, m/s²
    /// (e.g. 15 m/s², more than any belt deceleration µ*·g the bench can give). 0 = off, the
    /// default: a pressure step decelerates the wheel at many g for a sample or two even when the
    /// demand is well within what the wheel can take, so this criterion also engages ABS on a
    /// moderate stop (harmlessly, the command then equals the demand, but `abs_active` lies).
    pub engage_decel_mps2: f64,
    /// Slip-rate limit ṡ_max, 1/s (0 = off). Not in the paper. The engaged command is capped at
    /// `P̂ + ṡ_max·Iw·v̂/(re·KB)`, where P̂ = µ̂·Fz·re/KB is the pressure whose torque the
    /// estimated friction balances (what the wheel can take): a pressure excess ΔP drives the slip
    /// at ṡ = re·KB·ΔP/(Iw·v), so the cap bounds how fast the block can push the wheel towards
    /// lock. At 27 m/s it allows ≈ 54 bar above P̂ with the default (no effect on dry asphalt); at low
    /// speed it stops the block's absolute "H" (≈ 80 bar) from locking a wheel on a low-µ surface
    /// within one sample. Default 7 /s.
    pub slip_rate_limit_per_s: f64,
    /// The cap's P̂ uses a peak-hold of µ̂ that decays at this rate, 1/s (µ̂ dips each time the
    /// slip swings low in a cycle; that is not less friction to be had). Default 0.5 /s.
    pub cap_mu_decay_per_s: f64,
    /// While ŝ exceeds this the wheel is running away: the cap's peak-hold is released to µ̂ and
    /// the slip-rate allowance dropped, so the cap is µ̂·Fz·re/KB (after a jump to lower µ the
    /// hold would otherwise allow the old surface's pressure for seconds). 1 = never. Default 1.
    pub cap_release_slip: f64,
    /// The cap acts once ŝ has exceeded this; 0 = from the first sample, so that it also bounds
    /// the driver's first application (on ice the valve's 30 ms would otherwise let 40–60 bar
    /// through before ABS sees the slip). Default 0.
    pub cap_engage_slip: f64,
    /// Slope variant only: the slope is recomputed only when |ŝ(t) − ŝ(t−1)| is at least this
    /// (otherwise the last slope is held), and it is clamped to the block's input range.
    /// Default 1e-3.
    pub slope_min_slip_delta: f64,
    /// A user `.fis` for the road-type block; `None` = the shipped file for `road_input`
    /// ([`shipped::ROAD_TYPE_FIS`] or [`shipped::ROAD_TYPE_SLOPE_FIS`]). Inputs in this order:
    /// µ̂, then ŝ (or the slope); one output, the road type.
    pub road_fis: Option<PathBuf>,
    /// A user `.fis` for the pressure block; `None` = [`shipped::PRESSURE_FIS`]. Inputs e, de; one
    /// output, the pressure command in bar.
    pub pressure_fis: Option<PathBuf>,
}

impl Default for PaperFuzzyParams {
    fn default() -> Self {
        Self {
            model: BenchModel::default(),
            sample_time_s: 0.01,
            estimator: ObserverParams::default(),
            road_input: RoadInput::Slip,
            slip_ref_gain: 0.3,
            cutout_speed_mps: 3.0,
            engage_slip: 0.08,
            engage_decel_mps2: 0.0,
            slip_rate_limit_per_s: 7.0,
            cap_mu_decay_per_s: 0.5,
            cap_release_slip: 1.0,
            cap_engage_slip: 0.0,
            slope_min_slip_delta: 1e-3,
            road_fis: None,
            pressure_fis: None,
        }
    }
}

impl PaperFuzzyParams {
    /// The estimator settings contained in these parameters.
    #[must_use]
    pub fn observer_params(&self) -> ObserverParams {
        self.estimator
    }

    /// Checks every numeric field (not the `.fis` files: [`PaperFuzzy::new`] loads those).
    ///
    /// # Errors
    ///
    /// [`ControlError::InvalidParam`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ControlError> {
        const C: &str = "paper-fuzzy";
        self.model.validate()?;
        self.observer_params().validate()?;
        check_range(
            C,
            "sample_time_s",
            self.sample_time_s,
            1e-6,
            1.0,
            "must be in [1e-6, 1] s",
        )?;
        check_range(
            C,
            "slip_ref_gain",
            self.slip_ref_gain,
            0.0,
            1.0,
            "must be in [0, 1]",
        )?;
        crate::error::check_speed(C, "cutout_speed_mps", self.cutout_speed_mps)?;
        check_range(
            C,
            "engage_slip",
            self.engage_slip,
            0.0,
            1.0,
            "must be in [0, 1]",
        )?;
        check_non_negative(C, "engage_decel_mps2", self.engage_decel_mps2)?;
        self.cap_settings().validate(C)?;
        check_positive(C, "slope_min_slip_delta", self.slope_min_slip_delta)?;
        Ok(())
    }
}

/// Loads the road-type and pressure systems `params` names (the user's files or the shipped ones),
/// each once, and checks that each fits its block.
///
/// `tuned`: the defaults are the tuned files (`fuzzy-tuned`) instead of the paper's; the slope
/// variant has no tuned road-type file and keeps the paper's.
pub(crate) fn load_systems(
    params: &PaperFuzzyParams,
    tuned: bool,
) -> Result<(LoadedFis, LoadedFis), ControlError> {
    let (road_text, road_name) = match params.road_input {
        RoadInput::Slip if tuned => (
            shipped::TUNED_ROAD_TYPE_FIS,
            shipped::TUNED_ROAD_TYPE_FIS_NAME,
        ),
        RoadInput::Slip => (shipped::ROAD_TYPE_FIS, shipped::ROAD_TYPE_FIS_NAME),
        RoadInput::Slope => (
            shipped::ROAD_TYPE_SLOPE_FIS,
            shipped::ROAD_TYPE_SLOPE_FIS_NAME,
        ),
    };
    let load = |path: Option<&Path>, text: &str, name: &str| -> Result<LoadedFis, ControlError> {
        match path {
            Some(p) => crate::read_fis(p),
            None => {
                let path = PathBuf::from(format!("<shipped {name}>"));
                let fis = Fis::parse(text).map_err(|source| ControlError::FisLoad {
                    path: path.clone(),
                    source,
                })?;
                Ok(LoadedFis {
                    path,
                    fis: Arc::new(fis),
                })
            }
        }
    };
    let road = load(params.road_fis.as_deref(), road_text, road_name)?;
    let (pressure_text, pressure_name) = if tuned {
        (
            shipped::TUNED_PRESSURE_FIS,
            shipped::TUNED_PRESSURE_FIS_NAME,
        )
    } else {
        (shipped::PRESSURE_FIS, shipped::PRESSURE_FIS_NAME)
    };
    let pressure = load(params.pressure_fis.as_deref(), pressure_text, pressure_name)?;
    // The shape (and role) checks, once, here.
    FuzzyBlock::new(
        (*road.fis).clone(),
        &road.path,
        Role::RoadType(params.road_input),
    )?;
    FuzzyBlock::new((*pressure.fis).clone(), &pressure.path, Role::Pressure)?;
    Ok((road, pressure))
}

/// The paper's fuzzy ABS controller (Fig. 5), per sample in this order (docs/model.md §3):
///
/// 1. RLS friction estimate µ̂ (eq. 4–5), frozen while the wheel is (nearly) locked;
/// 2. belt-speed estimate v̂ (eq. 6), initialised at ω·re of the first sample;
/// 3. slip ŝ (eq. 1);
/// 4. road-type fuzzy block (Fig. 7–8) on (µ̂, ŝ) or (µ̂, dµ/ds);
/// 5. slip reference s_ref = 0.3·road type;
/// 6. pressure fuzzy block on e = s_ref − ŝ and de = e(t) − e(t−tm) (eq. 7), an absolute pressure
///    command in bar, clipped to [0, min(driver demand, max pressure)].
///
/// **Engagement.** Until ABS engages the driver's demand passes, bounded only by the slip-rate cap
/// (from the first sample by default, [`PaperFuzzyParams::cap_engage_slip`]). It engages when
/// ŝ > [`PaperFuzzyParams::engage_slip`] (the demand exceeds what the wheel can take: the slip
/// leaves the linear zone; optionally also on a wheel deceleration threshold),
/// and stays engaged until v̂ falls below [`PaperFuzzyParams::cutout_speed_mps`], where the demand
/// is handed back, as production ABS does.
///
/// **Guards not in the paper** (defaults on, see [`PaperFuzzyParams`] and the crate README): the
/// RLS freezes on lock and at very low wheel speed, uses the mean pressure over the interval,
/// skips held (stale) wheel readings; the slip uses a held-reading bound on ω for a notched-disc
/// sensor; v̂ never falls below ω·re; and the engaged command is capped by a slip-rate limit.
///
/// **Faults.** An invalid wheel speed (see [`crate::input`]) holds the last valid command (or the
/// demand if there is none); an invalid pressure only skips the RLS update; an invalid demand
/// keeps the last valid one as ceiling (0 if none). The fault flags go into [`Signals::fault`].
///
/// # Examples
///
/// ```
/// use absbench_control::{PaperFuzzy, PaperFuzzyParams};
/// use absbench_core::{Controller, Measurement, Signals};
/// let mut c = PaperFuzzy::new(&PaperFuzzyParams::default())?;
/// let mut sig = Signals::default();
/// // A moderate demand at speed: not engaged, and below the slip-rate cap (≈ 54 bar at 27.2 m/s
/// // before µ̂ exists), so the demand passes.
/// let meas = Measurement { wheel_omega_rad_s: 27.2 / 0.28, driver_demand_pa: 4.0e6,
///                          ..Measurement::default() };
/// let cmd = c.step(&meas, 0.01, &mut sig);
/// assert_eq!(cmd.pressure_pa, 4.0e6);
/// assert_eq!(sig.abs_active, 0.0);
/// # Ok::<(), absbench_control::ControlError>(())
/// ```
#[derive(Debug)]
pub struct PaperFuzzy {
    params: PaperFuzzyParams,
    front: FrontEnd,
    road: FuzzyBlock,
    pressure: FuzzyBlock,
    state: State,
}

/// The mutable part of the controller, reset by [`Controller::reset`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct State {
    prev_error: Option<f64>,
    engaged: bool,
    last_command_pa: Option<f64>,
    prev_mu: f64,
    prev_slip: f64,
    slope: f64,
    have_prev: bool,
}

impl PaperFuzzy {
    /// Validates `params` and loads both fuzzy blocks (the user's files or the shipped ones).
    ///
    /// # Errors
    ///
    /// [`ControlError::InvalidParam`] for a bad parameter, [`ControlError::FisLoad`] for a file
    /// that cannot be read or parsed (the message names the file and the line),
    /// [`ControlError::FisShape`] for a file that does not fit its block's role (two inputs, one
    /// output, ranges: see the crate README).
    pub fn new(params: &PaperFuzzyParams) -> Result<Self, ControlError> {
        params.validate()?;
        let (road_text, road_name) = match params.road_input {
            RoadInput::Slip => (shipped::ROAD_TYPE_FIS, shipped::ROAD_TYPE_FIS_NAME),
            RoadInput::Slope => (
                shipped::ROAD_TYPE_SLOPE_FIS,
                shipped::ROAD_TYPE_SLOPE_FIS_NAME,
            ),
        };
        let road = FuzzyBlock::load(
            params.road_fis.as_deref(),
            road_text,
            road_name,
            Role::RoadType(params.road_input),
        )?;
        let pressure = FuzzyBlock::load(
            params.pressure_fis.as_deref(),
            shipped::PRESSURE_FIS,
            shipped::PRESSURE_FIS_NAME,
            Role::Pressure,
        )?;
        Ok(Self::assemble(params, road, pressure))
    }

    /// Builds the controller from fuzzy systems already in memory (the `road_fis` and
    /// `pressure_fis` fields of `params` are ignored).
    ///
    /// # Errors
    ///
    /// As [`PaperFuzzy::new`], without the file errors.
    pub fn from_fis(
        params: &PaperFuzzyParams,
        road_fis: Fis,
        pressure_fis: Fis,
    ) -> Result<Self, ControlError> {
        params.validate()?;
        let road_role = Role::RoadType(params.road_input);
        let road = FuzzyBlock::new(road_fis, Path::new("<road-type fis>"), road_role)?;
        let pressure = FuzzyBlock::new(pressure_fis, Path::new("<pressure fis>"), Role::Pressure)?;
        Ok(Self::assemble(params, road, pressure))
    }

    /// Builds the controller from the systems a [`crate::ControllerPlan`] loaded (no file is read).
    ///
    /// # Errors
    ///
    /// As [`PaperFuzzy::new`], without the file errors.
    pub fn from_loaded(
        params: &PaperFuzzyParams,
        road: &LoadedFis,
        pressure: &LoadedFis,
    ) -> Result<Self, ControlError> {
        params.validate()?;
        let road = FuzzyBlock::new(
            (*road.fis).clone(),
            &road.path,
            Role::RoadType(params.road_input),
        )?;
        let pressure = FuzzyBlock::new((*pressure.fis).clone(), &pressure.path, Role::Pressure)?;
        Ok(Self::assemble(params, road, pressure))
    }

    fn assemble(params: &PaperFuzzyParams, road: FuzzyBlock, pressure: FuzzyBlock) -> Self {
        Self {
            front: FrontEnd::new(
                &params.model,
                params.sample_time_s,
                &params.estimator,
                params.cap_settings(),
            ),
            params: params.clone(),
            road,
            pressure,
            state: State::default(),
        }
    }

    /// The parameters in use.
    #[must_use]
    pub fn params(&self) -> &PaperFuzzyParams {
        &self.params
    }

    /// The estimator chain (for inspection).
    #[must_use]
    pub fn observer(&self) -> &Observer {
        self.front.observer()
    }

    /// Evaluates the road-type block alone at (µ̂, x), x = ŝ or the slope. No allocation.
    pub fn road_type(&mut self, mu: f64, x: f64) -> f64 {
        self.road.eval(mu, x).0
    }

    /// Evaluates the pressure block alone at (e, de); the raw output in bar. No allocation.
    pub fn pressure_block_bar(&mut self, error: f64, derror: f64) -> f64 {
        self.pressure.eval(error, derror).0
    }

    /// The slope variant's dµ/ds, held when the slip barely moved, clamped to the block's range.
    fn slope(&mut self, mu: f64, slip: f64) -> f64 {
        let s = &mut self.state;
        if s.have_prev {
            let ds = slip - s.prev_slip;
            if ds.abs() >= self.params.slope_min_slip_delta {
                let [lo, hi] = self.road.second_range();
                let slope = (mu - s.prev_mu) / ds;
                if slope.is_finite() {
                    s.slope = slope.clamp(lo.min(hi), hi.max(lo));
                }
            }
        } else {
            // No history: assume the linear zone A (the wheel rolls freely before braking).
            s.slope = self.road.second_range()[1];
        }
        s.prev_mu = mu;
        s.prev_slip = slip;
        s.have_prev = true;
        s.slope
    }
}

impl Controller for PaperFuzzy {
    fn name(&self) -> &'static str {
        "paper-fuzzy"
    }

    fn reset(&mut self) {
        self.front.reset();
        self.state = State::default();
    }

    fn step(&mut self, meas: &Measurement, dt_s: f64, signals: &mut Signals) -> BrakeCommand {
        let front = self.front.step(meas, dt_s);
        let (input, obs, cap) = (front.input, front.obs, front.cap_pa);
        let mut fault_flags = front.fault;
        let ceiling = input.ceiling_pa;

        // 4–6: road type, reference, errors, pressure block.
        let x = match self.params.road_input {
            // Clamped to the block's range, like the slope: below 0 no slip term fires.
            RoadInput::Slip => obs
                .slip
                .clamp(self.road.second_range()[0], self.road.second_range()[1]),
            RoadInput::Slope => self.slope(obs.mu, obs.slip),
        };
        let (road, road_status) = self.road.eval(obs.mu, x);
        let slip_ref = self.params.slip_ref_gain * road;
        let error = slip_ref - obs.slip;
        let derror = self.state.prev_error.map_or(0.0, |prev| error - prev);
        self.state.prev_error = Some(error);
        let (block_bar, pressure_status) = self.pressure.eval(error, derror);
        let block_pa = block_bar * BAR_TO_PA;
        fault_flags |= road_status.fault() | pressure_status.fault();

        // Engagement and cut-out.
        let decel_mps2 = -obs.wheel_accel_rad_s2 * self.params.model.rolling_radius_m;
        let fast_enough = obs.belt_speed_mps >= self.params.cutout_speed_mps;
        if obs.initialised
            && !self.state.engaged
            && fast_enough
            && (obs.slip > self.params.engage_slip
                || (self.params.engage_decel_mps2 > 0.0
                    && decel_mps2 > self.params.engage_decel_mps2))
        {
            self.state.engaged = true;
        }
        let active = self.state.engaged && fast_enough;

        let command_pa = if input.omega_rad_s.is_none() || !obs.initialised {
            self.state
                .last_command_pa
                .map_or(ceiling, |c| c.min(ceiling))
        } else if !fast_enough {
            // Below the cut-out the driver's demand acts directly.
            ceiling
        } else if !active {
            // Before ABS engages the demand passes, bounded only by the cap.
            ceiling.min(cap)
        } else if block_pa.is_finite() {
            block_pa.clamp(0.0, ceiling.min(cap))
        } else {
            fault_flags |= fault::ESTIMATE_RESET;
            self.state
                .last_command_pa
                .map_or(ceiling, |c| c.min(ceiling))
        };
        if input.omega_rad_s.is_some() && obs.initialised {
            self.state.last_command_pa = Some(command_pa);
        }
        self.front.note_command(command_pa);

        *signals = Signals {
            mu_est: obs.mu,
            belt_speed_est_mps: obs.belt_speed_mps,
            slip_est: obs.slip,
            road_type: road,
            slip_ref,
            slip_error: error,
            slip_error_delta: derror,
            pressure_block_pa: block_pa,
            abs_active: if active { 1.0 } else { 0.0 },
            fault: fault_flags,
        };
        BrakeCommand {
            pressure_pa: command_pa,
        }
    }
}
