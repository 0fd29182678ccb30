//! Scenario files: a test of the paper's Table I (variables as functions of time) written in TOML.
//!
//! The minimal form:
//!
//! ```toml
//! name = "wet-to-ice"
//! initial_speed_mps = 27.2
//! duration_s = 10.0
//! [controller]
//! kind = "paper-fuzzy"     # or none, bang-bang, pi, bosch, oracle
//! [[surface]]
//! from_s = 0.0             # or from_m = belt distance
//! road = "wet-asphalt"
//! [[surface]]
//! from_s = 2.5
//! road = "ice"
//! ```
//!
//! Every key is documented in `crates/sim/README.md` and in the commented examples under
//! `scenarios/examples/`. Unknown keys and bad values are errors that name the file and the line; all
//! problems are reported at once. Pressures are in bar in the file (`*_bar` keys) and in Pa inside.
//! Paths (CSV curves, `.fis` files) are relative to the scenario file's folder.

mod controller;
mod error;
mod raw;

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use absbench_control::{ControllerConfig, ControllerKind};
use absbench_core::units::{BAR_TO_PA, G_MPS2, kph_to_mps};
use absbench_plant::{
    Bench, BenchConfig, BenchParams, BrakeModel, FrictionCurve, HydraulicParams, PlantError, Road,
    Schedule, SegmentStart, SensorParams, SurfaceSchedule, SurfaceSegment, TabulatedCurve,
};

use error::{LineIndex, Problems};
pub use error::{Problem, ScenarioError};
use raw::{Num, Points, RawScenario, Sp};

/// A rate limit high enough never to bind (1e12 Pa/s: 100 bar per microsecond), for the simplified
/// model.
const UNLIMITED_RATE_PA_PER_S: f64 = 1.0e12;

/// The scenario schema version this crate reads.
pub const SCHEMA_VERSION: i64 = 1;

/// A validated scenario, in SI units, ready to build a bench and a controller from.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Name (from the file, or the file stem).
    pub name: String,
    /// Free text.
    pub description: String,
    /// The file it was read from (for messages).
    pub path: PathBuf,
    /// Initial belt speed, m/s.
    pub initial_speed_mps: f64,
    /// Simulated duration, s.
    pub duration_s: f64,
    /// Seed of the sensors' noise.
    pub seed: u64,
    /// Trace record rate, Hz (default 1000).
    pub record_rate_hz: f64,
    /// The run stops when the belt speed falls below this, m/s (default 0.1).
    pub stop_speed_mps: f64,
    /// Controller sample time, s (default 0.01, the paper's tm).
    pub control_period_s: f64,
    /// Bench parameters.
    pub bench: BenchParams,
    /// Brake actuator model.
    pub brake: BrakeModel,
    /// Surface segments, in order.
    pub surfaces: Vec<SurfaceSegment>,
    /// The driver's pressure demand over time, Pa (default: maximum pressure from t = 0).
    pub demand: Schedule,
    /// Vertical load over time, N (default: `bench.normal_load_n`).
    pub load: Schedule,
    /// Pad-friction factor over time (default 1).
    pub pad_friction: Schedule,
    /// Sensor settings.
    pub sensors: SensorParams,
    /// The controller and its parameters.
    pub controller: ControllerConfig,
}

fn sp<T>(s: &Sp<T>) -> Option<Range<usize>> {
    Some(s.span())
}

impl Scenario {
    /// Reads and validates a scenario file.
    ///
    /// # Errors
    ///
    /// [`ScenarioError::Io`] if the file cannot be read, [`ScenarioError::Invalid`] with every problem
    /// (file, line, column, message) otherwise.
    pub fn from_path(path: &Path) -> Result<Scenario, ScenarioError> {
        let bytes = std::fs::read(path).map_err(|source| ScenarioError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let text = String::from_utf8(bytes).map_err(|e| ScenarioError::Invalid {
            path: path.to_path_buf(),
            problems: vec![Problem {
                line: 0,
                col: 0,
                msg: format!(
                    "not valid utf-8 text (byte {})",
                    e.utf8_error().valid_up_to()
                ),
            }],
        })?;
        Self::parse(&text, path)
    }

    /// Parses and validates scenario text. `path` names the file in messages, and its folder is the base
    /// of relative paths in the scenario.
    ///
    /// # Errors
    ///
    /// [`ScenarioError::Invalid`] with every problem found.
    ///
    /// # Examples
    ///
    /// ```
    /// use absbench_sim::Scenario;
    /// let text = "name = \"dry\"\ninitial_speed_mps = 27.2\nduration_s = 5.0\n\
    ///             [[surface]]\nfrom_s = 0.0\nroad = \"dry-asphalt\"\n";
    /// let s = Scenario::parse(text, std::path::Path::new("dry.toml"))?;
    /// assert_eq!(s.initial_speed_mps, 27.2);
    /// let bad = Scenario::parse("initial_speed_mps = -1.0\n", std::path::Path::new("bad.toml"));
    /// assert!(bad.unwrap_err().to_string().starts_with("bad.toml:1:"));
    /// # Ok::<(), absbench_sim::ScenarioError>(())
    /// ```
    pub fn parse(text: &str, path: &Path) -> Result<Scenario, ScenarioError> {
        let index = LineIndex::new(text);
        let invalid = |problems| ScenarioError::Invalid {
            path: path.to_path_buf(),
            problems,
        };
        let raw: RawScenario = match toml::from_str(text) {
            Ok(r) => r,
            Err(e) => {
                let mut p = Problems::new(&index);
                let msg = e.message().trim().replace('\n', " ");
                p.at(e.span(), msg);
                return Err(invalid(p.into_sorted()));
            }
        };
        let mut p = Problems::new(&index);
        let base_dir = path.parent().unwrap_or(Path::new("")).to_path_buf();
        let controller_span = raw.controller.as_ref().map(|c| c.span());
        let scenario = validate(raw, path, &base_dir, &mut p);
        if p.is_empty() {
            if let Some(s) = scenario {
                // Build the bench and the controller once, so that every check of the plant and
                // control crates (cross-field ones included) is reported here, with the file.
                match s.bench_config().and_then(Bench::new) {
                    Ok(_) => {}
                    Err(e) => p.at(None, format!("bench: {e}")),
                }
                if let Err(e) = absbench_control::build(&s.controller) {
                    p.at(controller_span, format!("controller: {e}"));
                }
                if p.is_empty() {
                    return Ok(s);
                }
            } else {
                p.at(None, "invalid scenario");
            }
        }
        Err(invalid(p.into_sorted()))
    }

    /// The bench configuration of this scenario.
    ///
    /// # Errors
    ///
    /// A [`PlantError`] if the surfaces do not form a valid schedule (never for a scenario read by
    /// [`Scenario::parse`], which checks this).
    pub fn bench_config(&self) -> Result<BenchConfig, PlantError> {
        let mut params = self.bench;
        params.stop_speed_mps = self.stop_speed_mps;
        let mut sensors = self.sensors;
        sensors.seed = self.seed;
        Ok(BenchConfig {
            params,
            brake: self.brake,
            surface: SurfaceSchedule::new(self.surfaces.clone())?,
            normal_load: self.load.clone(),
            pad_friction: self.pad_friction.clone(),
            sensors,
            initial_speed_mps: self.initial_speed_mps,
        })
    }

    /// The same scenario with another controller kind, with that kind's default parameters (and the
    /// scenario's bench model and cut-out speed). Keeps the scenario's own parameters when the kind is
    /// the one the scenario already names.
    #[must_use]
    pub fn with_controller(&self, kind: ControllerKind) -> Scenario {
        let mut s = self.clone();
        if controller::kind_of(&s.controller) != kind {
            s.controller = controller::default_config(
                kind,
                &s.bench,
                s.control_period_s,
                s.sensors.wheel_notches,
            );
        }
        s
    }

    /// The "simulated" simplified bench of the paper's Fig. 13: the model a controller is designed
    /// on. Ideal sensors (no noise, no quantisation) and the valve as a plain first-order lag (the
    /// scenario's τ, without dead time or rate limits); an ideal brake stays ideal; everything else
    /// unchanged.
    ///
    /// Why keep the lag: with no lag at all the paper's pressure block, an absolute relay-like map
    /// of (e, de), flips the command between ~0 and ~80 bar every sample and that model no longer
    /// resembles the bench it stands for.
    #[must_use]
    pub fn simplified(&self) -> Scenario {
        let mut s = self.clone();
        if let BrakeModel::Hydraulic(h) = s.brake {
            s.brake = BrakeModel::Hydraulic(HydraulicParams {
                dead_time_s: 0.0,
                time_constant_s: h.time_constant_s,
                rise_rate_pa_per_s: UNLIMITED_RATE_PA_PER_S,
                fall_rate_pa_per_s: UNLIMITED_RATE_PA_PER_S,
            });
        }
        s.sensors.ideal = true;
        s
    }

    /// The controller kind.
    #[must_use]
    pub fn controller_kind(&self) -> ControllerKind {
        controller::kind_of(&self.controller)
    }

    /// The controller's cut-out speed, m/s (3 m/s for controllers that have none).
    #[must_use]
    pub fn cutout_speed_mps(&self) -> f64 {
        controller::cutout_speed_mps(&self.controller)
    }

    /// Labels of the surface segments, in order.
    #[must_use]
    pub fn segment_names(&self) -> Vec<String> {
        self.surfaces.iter().map(|s| s.name.clone()).collect()
    }

    /// Number of plant steps per control period.
    #[must_use]
    pub fn ticks_per_control(&self) -> u64 {
        ((self.control_period_s / self.bench.dt_s).round() as u64).max(1)
    }

    /// Number of plant steps per recorded sample.
    #[must_use]
    pub fn ticks_per_record(&self) -> u64 {
        ((1.0 / (self.record_rate_hz * self.bench.dt_s)).round() as u64).max(1)
    }

    /// Number of plant steps in the whole duration.
    #[must_use]
    pub fn total_ticks(&self) -> u64 {
        (self.duration_s / self.bench.dt_s).round() as u64
    }
}

/// A checked number: finite and inside `[min, max]` (open at `min` when `min_open`).
fn check_num(
    p: &mut Problems<'_>,
    v: &Sp<f64>,
    key: &str,
    min: f64,
    min_open: bool,
    max: f64,
) -> Option<f64> {
    let x = *v.get_ref();
    let ok = x.is_finite() && (if min_open { x > min } else { x >= min }) && x <= max;
    if ok {
        Some(x)
    } else {
        let lo = if min_open { "> " } else { ">= " };
        p.at(
            sp(v),
            format!("`{key}` = {x} is out of range: must be {lo}{min} and <= {max}"),
        );
        None
    }
}

fn num_or(
    p: &mut Problems<'_>,
    v: &Num,
    key: &str,
    default: f64,
    (min, min_open, max): (f64, bool, f64),
) -> f64 {
    match v {
        Some(v) => check_num(p, v, key, min, min_open, max).unwrap_or(default),
        None => default,
    }
}

const POS: (f64, bool, f64) = (0.0, true, 1e9);
const NONNEG: (f64, bool, f64) = (0.0, false, 1e9);

fn validate(
    raw: RawScenario,
    path: &Path,
    base_dir: &Path,
    p: &mut Problems<'_>,
) -> Option<Scenario> {
    if let Some(v) = &raw.schema_version
        && *v.get_ref() != SCHEMA_VERSION
    {
        p.at(
            sp(v),
            format!(
                "`schema_version` = {} is not supported (this version reads {SCHEMA_VERSION})",
                v.get_ref()
            ),
        );
    }
    let name = match &raw.name {
        Some(n) if n.get_ref().trim().is_empty() => {
            p.at(sp(n), "`name` must not be empty");
            String::new()
        }
        Some(n) => n.get_ref().clone(),
        None => path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scenario".to_owned()),
    };

    // Speeds and times.
    let initial_speed_mps = match (&raw.initial_speed_mps, &raw.initial_speed_kph) {
        (Some(a), Some(_)) => {
            p.at(
                sp(a),
                "give either `initial_speed_mps` or `initial_speed_kph`, not both",
            );
            None
        }
        (Some(v), None) => check_num(p, v, "initial_speed_mps", 0.0, true, 150.0),
        (None, Some(v)) => check_num(p, v, "initial_speed_kph", 0.0, true, 540.0).map(kph_to_mps),
        (None, None) => {
            p.at(None, "missing `initial_speed_mps` (or `initial_speed_kph`)");
            None
        }
    };
    let speed_span = raw
        .initial_speed_mps
        .as_ref()
        .or(raw.initial_speed_kph.as_ref())
        .map(|v| v.span());
    let duration_s = match &raw.duration_s {
        Some(v) => check_num(p, v, "duration_s", 0.0, true, 3600.0),
        None => {
            p.at(None, "missing `duration_s`");
            None
        }
    };
    let seed = match &raw.seed {
        Some(v) if *v.get_ref() < 0 => {
            p.at(sp(v), format!("`seed` = {} must be >= 0", v.get_ref()));
            0
        }
        Some(v) => *v.get_ref() as u64,
        None => 1,
    };
    let record_rate_hz = num_or(p, &raw.record_rate_hz, "record_rate_hz", 1000.0, POS);
    let stop_speed_mps = num_or(
        p,
        &raw.stop_speed_mps,
        "stop_speed_mps",
        0.1,
        (0.0, true, 50.0),
    );
    let control_period_s = num_or(
        p,
        &raw.control_period_s,
        "control_period_s",
        0.01,
        (0.0, true, 1.0),
    );

    // Bench.
    let mut bench = BenchParams::default();
    if let Some(b) = &raw.bench {
        let load_given = b.normal_load_n.is_some() || b.drum_radius_m.is_some();
        bench.normal_load_n = num_or(
            p,
            &b.normal_load_n,
            "bench.normal_load_n",
            bench.normal_load_n,
            POS,
        );
        bench.rolling_radius_m = num_or(
            p,
            &b.rolling_radius_m,
            "bench.rolling_radius_m",
            bench.rolling_radius_m,
            (0.0, true, 2.0),
        );
        bench.wheel_inertia_kg_m2 = num_or(
            p,
            &b.wheel_inertia_kg_m2,
            "bench.wheel_inertia_kg_m2",
            bench.wheel_inertia_kg_m2,
            POS,
        );
        bench.brake_gain_nm_per_pa = num_or(
            p,
            &b.brake_gain_nm_per_bar,
            "bench.brake_gain_nm_per_bar",
            bench.brake_gain_nm_per_pa * BAR_TO_PA,
            POS,
        ) / BAR_TO_PA;
        bench.max_pressure_pa = num_or(
            p,
            &b.max_pressure_bar,
            "bench.max_pressure_bar",
            bench.max_pressure_pa / BAR_TO_PA,
            (0.0, true, 1000.0),
        ) * BAR_TO_PA;
        bench.drum_radius_m = num_or(
            p,
            &b.drum_radius_m,
            "bench.drum_radius_m",
            bench.drum_radius_m,
            (0.0, true, 5.0),
        );
        // The belt emulates a quarter car: IB = (Fz/g)·RT² unless given.
        let quarter_car = bench.normal_load_n / G_MPS2 * bench.drum_radius_m * bench.drum_radius_m;
        let default_ib = if load_given {
            quarter_car
        } else {
            bench.belt_inertia_kg_m2
        };
        bench.belt_inertia_kg_m2 = num_or(
            p,
            &b.belt_inertia_kg_m2,
            "bench.belt_inertia_kg_m2",
            default_ib,
            POS,
        );
        if let Some(v) = &b.dt_s
            && let Some(dt) = check_num(p, v, "bench.dt_s", 0.0, true, 0.01)
        {
            bench.dt_s = dt;
        }
    }
    // The controller runs every whole number of plant steps.
    let steps = control_period_s / bench.dt_s;
    if (steps - steps.round()).abs() > 1e-6 * steps.max(1.0) || steps.round() < 1.0 {
        let dt_span = raw
            .bench
            .as_ref()
            .and_then(|b| b.dt_s.as_ref())
            .map(|v| v.span());
        let span = dt_span.or_else(|| raw.control_period_s.as_ref().map(|v| v.span()));
        p.at(
            span,
            format!(
                "the plant step `bench.dt_s` = {} s does not divide the control period \
                 `control_period_s` = {control_period_s} s into whole steps",
                bench.dt_s
            ),
        );
    }
    if 1.0 / record_rate_hz < bench.dt_s * 0.999
        && let Some(v) = &raw.record_rate_hz
    {
        p.at(
            sp(v),
            format!(
                "`record_rate_hz` = {record_rate_hz} is faster than the plant step ({} s)",
                bench.dt_s
            ),
        );
    }

    // Brake.
    let brake = brake_model(p, raw.brake.as_ref());

    // Surfaces.
    let surfaces = surfaces(p, &raw.surface, base_dir);

    // Schedules.
    let max_bar = bench.max_pressure_pa / BAR_TO_PA;
    let demand = match &raw.demand {
        None => Schedule::constant(bench.max_pressure_pa),
        Some(d) => schedule(
            p,
            "demand",
            d.span(),
            d.get_ref().interpolation.as_ref(),
            (&d.get_ref().points_bar, "points_bar"),
            (&d.get_ref().constant_bar, "constant_bar"),
            (0.0, false, max_bar),
            BAR_TO_PA,
        ),
    };
    let load = match &raw.load {
        None => Schedule::constant(bench.normal_load_n),
        Some(d) => schedule(
            p,
            "load",
            d.span(),
            d.get_ref().interpolation.as_ref(),
            (&d.get_ref().points_n, "points_n"),
            (&d.get_ref().constant_n, "constant_n"),
            (0.0, true, 1e6),
            1.0,
        ),
    };
    let pad_friction = match &raw.pad_friction {
        None => Schedule::constant(1.0),
        Some(d) => schedule(
            p,
            "pad_friction",
            d.span(),
            d.get_ref().interpolation.as_ref(),
            (&d.get_ref().points, "points"),
            (&d.get_ref().constant, "constant"),
            (0.0, true, 10.0),
            1.0,
        ),
    };

    let sensors = sensors(p, raw.sensors.as_ref());
    let controller = controller::config(
        p,
        raw.controller.as_ref(),
        &bench,
        control_period_s,
        sensors.wheel_notches,
        base_dir,
    );

    if let (Some(v0), Some(span)) = (initial_speed_mps, speed_span.clone())
        && v0 <= stop_speed_mps
    {
        p.at(
            Some(span),
            format!("the initial speed {v0} m/s must exceed the stop speed {stop_speed_mps} m/s"),
        );
    }
    if let Err(e) = bench.validate() {
        p.at(None, format!("bench: {e}"));
    }

    Some(Scenario {
        name,
        description: raw.description.unwrap_or_default(),
        path: path.to_path_buf(),
        initial_speed_mps: initial_speed_mps?,
        duration_s: duration_s?,
        seed,
        record_rate_hz,
        stop_speed_mps,
        control_period_s,
        bench,
        brake,
        surfaces,
        demand,
        load,
        pad_friction,
        sensors,
        controller: controller?,
    })
}

fn brake_model(p: &mut Problems<'_>, raw: Option<&raw::RawBrake>) -> BrakeModel {
    let Some(b) = raw else {
        return BrakeModel::Hydraulic(HydraulicParams::default());
    };
    let ideal = match &b.model {
        None => false,
        Some(m) => match m.get_ref().as_str() {
            "hydraulic" => false,
            "ideal" => true,
            other => {
                p.at(
                    sp(m),
                    format!("unknown brake model `{other}` (expected hydraulic or ideal)"),
                );
                false
            }
        },
    };
    let mut h = HydraulicParams::default();
    h.dead_time_s = num_or(
        p,
        &b.dead_time_s,
        "brake.dead_time_s",
        h.dead_time_s,
        (0.0, false, 1.0),
    );
    h.time_constant_s = num_or(
        p,
        &b.time_constant_s,
        "brake.time_constant_s",
        h.time_constant_s,
        (0.0, false, 10.0),
    );
    h.rise_rate_pa_per_s = num_or(
        p,
        &b.rise_rate_bar_per_s,
        "brake.rise_rate_bar_per_s",
        h.rise_rate_pa_per_s / BAR_TO_PA,
        POS,
    ) * BAR_TO_PA;
    h.fall_rate_pa_per_s = num_or(
        p,
        &b.fall_rate_bar_per_s,
        "brake.fall_rate_bar_per_s",
        h.fall_rate_pa_per_s / BAR_TO_PA,
        POS,
    ) * BAR_TO_PA;
    if ideal {
        for (v, key) in [
            (&b.dead_time_s, "dead_time_s"),
            (&b.time_constant_s, "time_constant_s"),
            (&b.rise_rate_bar_per_s, "rise_rate_bar_per_s"),
            (&b.fall_rate_bar_per_s, "fall_rate_bar_per_s"),
        ] {
            if let Some(v) = v {
                p.at(
                    sp(v),
                    format!("`brake.{key}` has no effect with model = \"ideal\""),
                );
            }
        }
        BrakeModel::Ideal
    } else {
        BrakeModel::Hydraulic(h)
    }
}

fn surfaces(
    p: &mut Problems<'_>,
    raw: &[Sp<raw::RawSurface>],
    base_dir: &Path,
) -> Vec<SurfaceSegment> {
    if raw.is_empty() {
        p.at(
            None,
            "no `[[surface]]` given: at least one surface is needed",
        );
        return Vec::new();
    }
    let mut out = Vec::with_capacity(raw.len());
    // (start, end of ramp, by distance, span) of the previous segment.
    let mut prev: Option<(f64, f64, bool)> = None;
    for (i, s_sp) in raw.iter().enumerate() {
        let s = s_sp.get_ref();
        let here = format!("surface {}", i + 1);
        let (start, by_distance, start_span) = match (&s.from_s, &s.from_m) {
            (Some(t), None) => (check_num(p, t, "from_s", 0.0, false, 1e6), false, t.span()),
            (None, Some(m)) => (check_num(p, m, "from_m", 0.0, false, 1e7), true, m.span()),
            (Some(t), Some(_)) => {
                p.at(
                    sp(t),
                    format!("{here}: give either `from_s` or `from_m`, not both"),
                );
                (None, false, t.span())
            }
            (None, None) => {
                p.at(sp(s_sp), format!("{here}: missing `from_s` (or `from_m`)"));
                (None, false, s_sp.span())
            }
        };
        let ramp = match (&s.ramp_s, &s.ramp_m) {
            (Some(r), None) => {
                if by_distance {
                    p.at(sp(r), format!("{here}: use `ramp_m` with `from_m`"));
                }
                check_num(p, r, "ramp_s", 0.0, false, 1e6).unwrap_or(0.0)
            }
            (None, Some(r)) => {
                if !by_distance {
                    p.at(sp(r), format!("{here}: use `ramp_s` with `from_s`"));
                }
                check_num(p, r, "ramp_m", 0.0, false, 1e7).unwrap_or(0.0)
            }
            (Some(r), Some(_)) => {
                p.at(
                    sp(r),
                    format!("{here}: give either `ramp_s` or `ramp_m`, not both"),
                );
                0.0
            }
            (None, None) => 0.0,
        };
        if let Some(start) = start {
            match prev {
                None => {
                    if start != 0.0 {
                        p.at(
                            Some(start_span.clone()),
                            format!("{here}: the first surface must start at 0, not {start}"),
                        );
                    }
                    if ramp > 0.0 {
                        p.at(
                            Some(start_span.clone()),
                            format!("{here}: the first surface cannot have a ramp"),
                        );
                    }
                }
                Some((prev_start, prev_end, prev_dist)) => {
                    if prev_dist != by_distance {
                        p.at(
                            Some(start_span.clone()),
                            format!(
                                "{here}: mixes time and distance starts (all surfaces use from_s, or all from_m)"
                            ),
                        );
                    } else if start <= prev_start {
                        p.at(
                            Some(start_span.clone()),
                            format!(
                                "{here}: surface segments overlap or are out of order: starts at {start}, \
                                 not after the previous start {prev_start}"
                            ),
                        );
                    } else if start < prev_end {
                        p.at(
                            Some(start_span.clone()),
                            format!(
                                "{here}: surface segments overlap: starts at {start}, before the previous \
                                 ramp ends at {prev_end}"
                            ),
                        );
                    }
                }
            }
            prev = Some((start, start + ramp, by_distance));
        }
        let curve = surface_curve(p, s, s_sp.span(), &here, base_dir);
        if let (Some(start), Some((curve, label))) = (start, curve) {
            let seg_start = if by_distance {
                SegmentStart::Distance(start)
            } else {
                SegmentStart::Time(start)
            };
            let mut seg = SurfaceSegment::new(seg_start, curve, s.name.clone().unwrap_or(label));
            seg.ramp = ramp;
            out.push(seg);
        }
    }
    out
}

fn surface_curve(
    p: &mut Problems<'_>,
    s: &raw::RawSurface,
    span: Range<usize>,
    here: &str,
    base_dir: &Path,
) -> Option<(FrictionCurve, String)> {
    let given = usize::from(s.road.is_some())
        + usize::from(s.burckhardt.is_some())
        + usize::from(s.pacejka.is_some())
        + usize::from(s.csv.is_some());
    if given != 1 {
        p.at(
            Some(span),
            format!(
                "{here}: give exactly one of `road`, `burckhardt`, `pacejka` or `csv` (found {given})"
            ),
        );
        return None;
    }
    if let Some(m) = &s.model
        && s.road.is_none()
    {
        p.at(
            sp(m),
            format!("{here}: `model` only applies to a `road` preset"),
        );
    }
    let checked = |p: &mut Problems<'_>,
                   curve: FrictionCurve,
                   span: Range<usize>,
                   label: String| match curve.validate("") {
        Ok(()) => Some((curve, label)),
        Err(e) => {
            p.at(Some(span), format!("{here}: {e}"));
            None
        }
    };
    if let Some(r) = &s.road {
        let Some(road) = Road::from_name(r.get_ref()) else {
            let names: Vec<&str> = Road::ALL.iter().map(Road::name).collect();
            p.at(
                sp(r),
                format!(
                    "{here}: unknown road `{}` (expected one of {})",
                    r.get_ref(),
                    names.join(", ")
                ),
            );
            return None;
        };
        let curve = match s.model.as_ref().map(|m| (m, m.get_ref().as_str())) {
            None | Some((_, "burckhardt")) => road.burckhardt(),
            Some((m, "pacejka")) => match road.pacejka() {
                Some(c) => c,
                None => {
                    p.at(
                        sp(m),
                        format!("{here}: road `{}` has no pacejka preset", road.name()),
                    );
                    return None;
                }
            },
            Some((m, other)) => {
                p.at(
                    sp(m),
                    format!("{here}: unknown model `{other}` (expected burckhardt or pacejka)"),
                );
                return None;
            }
        };
        return Some((curve, road.name().to_owned()));
    }
    if let Some(b) = &s.burckhardt {
        let r = b.get_ref();
        let curve = FrictionCurve::Burckhardt {
            c1: r.c1,
            c2: r.c2,
            c3: r.c3,
        };
        return checked(p, curve, b.span(), "burckhardt".to_owned());
    }
    if let Some(m) = &s.pacejka {
        let r = m.get_ref();
        let curve = FrictionCurve::Pacejka {
            b: r.b,
            c: r.c,
            d: r.d,
            e: r.e,
        };
        return checked(p, curve, m.span(), "pacejka".to_owned());
    }
    if let Some(c) = &s.csv {
        let file = base_dir.join(c.get_ref());
        return match TabulatedCurve::from_csv_path(&file) {
            Ok(t) => {
                let label = Path::new(c.get_ref())
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "csv".to_owned());
                Some((FrictionCurve::Table(Arc::new(t)), label))
            }
            Err(e) => {
                p.at(sp(c), format!("{here}: csv curve: {e}"));
                None
            }
        };
    }
    None
}

#[allow(clippy::too_many_arguments)]
fn schedule(
    p: &mut Problems<'_>,
    section: &str,
    span: Range<usize>,
    interpolation: Option<&Sp<String>>,
    (points, points_key): (&Points, &str),
    (constant, constant_key): (&Num, &str),
    (min, min_open, max): (f64, bool, f64),
    to_si: f64,
) -> Schedule {
    let fallback = Schedule::constant(max.min(1.0) * to_si);
    let linear = match interpolation.map(|i| (i, i.get_ref().as_str())) {
        None | Some((_, "step")) => false,
        Some((_, "linear")) => true,
        Some((i, other)) => {
            p.at(
                sp(i),
                format!(
                    "`{section}.interpolation` = \"{other}\" is unknown (expected step or linear)"
                ),
            );
            false
        }
    };
    match (points, constant) {
        (Some(_), Some(c)) => {
            p.at(
                sp(c),
                format!("[{section}]: give either `{points_key}` or `{constant_key}`, not both"),
            );
            fallback
        }
        (None, None) => {
            p.at(
                Some(span),
                format!("[{section}]: missing `{points_key}` (or `{constant_key}`)"),
            );
            fallback
        }
        (None, Some(c)) => match check_num(
            p,
            c,
            &format!("{section}.{constant_key}"),
            min,
            min_open,
            max,
        ) {
            Some(v) => Schedule::constant(v * to_si),
            None => fallback,
        },
        (Some(pts), None) => {
            if pts.get_ref().is_empty() {
                p.at(sp(pts), format!("`{section}.{points_key}` is empty"));
                return fallback;
            }
            let mut out = Vec::with_capacity(pts.get_ref().len());
            let mut ok = true;
            let mut prev_t = f64::NEG_INFINITY;
            for pt in pts.get_ref() {
                let [t, v] = *pt.get_ref();
                if !t.is_finite() || t < 0.0 {
                    p.at(
                        sp(pt),
                        format!("`{section}.{points_key}`: time {t} must be finite and >= 0"),
                    );
                    ok = false;
                } else if t <= prev_t {
                    p.at(
                        sp(pt),
                        format!(
                            "`{section}.{points_key}`: times must increase strictly ({t} after {prev_t})"
                        ),
                    );
                    ok = false;
                }
                let in_range =
                    v.is_finite() && (if min_open { v > min } else { v >= min }) && v <= max;
                if !in_range {
                    let lo = if min_open { "> " } else { ">= " };
                    p.at(
                        sp(pt),
                        format!(
                            "`{section}.{points_key}`: value {v} is out of range: must be {lo}{min} and <= {max}"
                        ),
                    );
                    ok = false;
                }
                prev_t = t;
                out.push((t, v * to_si));
            }
            if !ok {
                return fallback;
            }
            let built = if linear {
                Schedule::linear(out)
            } else {
                Schedule::steps(out)
            };
            built.unwrap_or_else(|e| {
                p.at(sp(pts), format!("`{section}.{points_key}`: {e}"));
                fallback
            })
        }
    }
}

fn sensors(p: &mut Problems<'_>, raw: Option<&raw::RawSensors>) -> SensorParams {
    let mut s = SensorParams::default();
    let Some(r) = raw else {
        return s;
    };
    if let Some(ideal) = r.ideal {
        s.ideal = ideal;
    }
    if let Some(n) = &r.wheel_notches {
        let v = *n.get_ref();
        if !(1..=10_000).contains(&v) {
            p.at(
                sp(n),
                format!("`sensors.wheel_notches` = {v} must be in 1..=10000"),
            );
        } else {
            s.wheel_notches = v as u32;
        }
    }
    s.notch_jitter_s = num_or(
        p,
        &r.notch_jitter_s,
        "sensors.notch_jitter_s",
        s.notch_jitter_s,
        (0.0, false, 0.01),
    );
    s.wheel_timeout_s = num_or(
        p,
        &r.wheel_timeout_s,
        "sensors.wheel_timeout_s",
        s.wheel_timeout_s,
        (0.0, true, 10.0),
    );
    s.pressure_noise_pa = num_or(
        p,
        &r.pressure_noise_bar,
        "sensors.pressure_noise_bar",
        s.pressure_noise_pa / BAR_TO_PA,
        (0.0, false, 100.0),
    ) * BAR_TO_PA;
    s.pressure_offset_pa = num_or(
        p,
        &r.pressure_offset_bar,
        "sensors.pressure_offset_bar",
        s.pressure_offset_pa / BAR_TO_PA,
        (-100.0, false, 100.0),
    ) * BAR_TO_PA;
    s.belt_speed_noise_mps = num_or(
        p,
        &r.belt_speed_noise_mps,
        "sensors.belt_speed_noise_mps",
        s.belt_speed_noise_mps,
        (0.0, false, 10.0),
    );
    let _ = NONNEG;
    s
}

impl Scenario {
    /// The metrics settings that fit this scenario (stop speed, cut-out speed, bench, segments).
    #[must_use]
    pub fn metrics_config(&self) -> crate::metrics::MetricsConfig {
        crate::metrics::MetricsConfig {
            stop_speed_mps: self.stop_speed_mps,
            cutout_speed_mps: self.cutout_speed_mps(),
            // "No locked wheel above the cut-out speed": never below MODEL.md's 3 m/s.
            lock_min_speed_mps: self.cutout_speed_mps().max(3.0),
            drum_radius_m: self.bench.drum_radius_m,
            belt_inertia_kg_m2: self.bench.belt_inertia_kg_m2,
            segments: self.segment_names(),
            ..crate::metrics::MetricsConfig::default()
        }
    }
}
