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
//!
//! The flow goes one way: [`Scenario::parse`] reads and validates (it loads each data file, CSV
//! curves and `.fis` systems, once, but builds neither the bench nor the controller); a
//! [`crate::RunPlan`] fixes the run's sizes; the [`crate::Runner`] builds and runs.

mod bench;
mod bounds;
mod controller;
mod error;
mod movements;
mod raw;
mod schedule;
mod sections;
mod surfaces;

use std::ops::Range;
use std::path::{Path, PathBuf};

use absbench_control::road_class::RoadClasses;
use absbench_control::{BenchModel, ControllerConfig, ControllerKind, ControllerPlan};
use absbench_core::units::{BAR_TO_PA, kph_to_mps};
use absbench_plant::{
    BenchConfig, BenchParams, BrakeModel, HydraulicParams, MovementParams, MovementProgram,
    PlantError, Schedule, SegmentStart, SensorParams, SurfaceSchedule, SurfaceSegment,
    ValveAmplifier,
};

use bounds::{Bounds, check_num, num_or};
pub use controller::controller_keys;
use error::{LineIndex, Problems};
pub use error::{Problem, ScenarioError};
pub use movements::movement_keys;
use raw::{RawScenario, Sp};
pub use schedule::MAX_POINTS;

/// A rate limit high enough never to bind (1e12 Pa/s: 100 bar per microsecond), for the simplified
/// model.
const UNLIMITED_RATE_PA_PER_S: f64 = 1.0e12;

/// The newest scenario schema version (version 1 files still load; see [`Scenario::parse`]).
pub const SCHEMA_VERSION: i64 = 2;

/// The largest scenario file read, bytes (4 MiB): parsing TOML takes tens of bytes of memory per
/// byte of text, and no scenario needs more (a schedule of [`MAX_POINTS`] points is ≈ 2 MiB).
pub const MAX_SCENARIO_BYTES: usize = 4 << 20;

/// The most trace rows a run may record: `duration_s · record_rate_hz` (3600 s at 1 kHz). At
/// 41 channels that is at most ≈ 1.2 GB of trace in memory, reached only if the run lasts.
pub const MAX_TRACE_ROWS: f64 = 3.6e6;

/// The most plant steps a run may take: `duration_s / dt_s` (≈ 45 s of computing at 45 ns a step).
pub const MAX_PLANT_STEPS: f64 = 1.0e9;

/// Slowest record rate that does not get a warning, Hz (the paper's figures need ≥ 10 samples/s).
pub const MIN_QUIET_RECORD_RATE_HZ: f64 = 10.0;

/// A validated scenario, in SI units, ready to plan a run from.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Name (from the file, or the file stem).
    pub name: String,
    /// Free text.
    pub description: String,
    /// The file it was read from (for messages).
    pub path: PathBuf,
    /// The schema version the file was read as (1 or 2).
    pub schema_version: i64,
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
    /// The movement actuators' setpoints (paper Table I: vertical load, camber, slip angle,
    /// lateral position), each over time or belt distance, SI (default: the bench's
    /// `normal_load_n`, the rest 0).
    pub movements: MovementProgram,
    /// The movement actuators' lags (`[bench.movement]`).
    pub movement_params: MovementParams,
    /// Pad-friction factor over time (default 1).
    pub pad_friction: Schedule,
    /// Sensor settings.
    pub sensors: SensorParams,
    /// The controller: its validated configuration, with its `.fis` systems loaded.
    pub controller: ControllerPlan,
    /// The road classes (names and centres) of the controller's road-type system, for the
    /// metrics and the figures (the shipped system's for controllers without one).
    pub road_classes: RoadClasses,
    /// What looked implausible but is allowed (a speed above the bench's belt speed, a surface
    /// that starts after the run ends, …), with lines. `--strict` turns them into a failure.
    pub warnings: Vec<Problem>,
}

fn sp<T>(s: &Sp<T>) -> Option<Range<usize>> {
    Some(s.span())
}

/// The controller's model of the bench: the bench it runs on.
#[must_use]
pub fn bench_model(bench: &BenchParams) -> BenchModel {
    BenchModel {
        normal_load_n: bench.normal_load_n,
        rolling_radius_m: bench.rolling_radius_m,
        wheel_inertia_kg_m2: bench.wheel_inertia_kg_m2,
        brake_gain_nm_per_pa: bench.brake_gain_nm_per_pa,
        drum_radius_m: bench.drum_radius_m,
        belt_inertia_kg_m2: bench.belt_inertia_kg_m2,
        max_pressure_pa: bench.max_pressure_pa,
    }
}

impl Scenario {
    /// Reads and validates a scenario file.
    ///
    /// # Errors
    ///
    /// [`ScenarioError::Io`] if the file cannot be read, [`ScenarioError::Invalid`] with every problem
    /// (file, line, column, message) otherwise.
    pub fn from_path(path: &Path) -> Result<Scenario, ScenarioError> {
        let io = |source| ScenarioError::Io {
            path: path.to_path_buf(),
            source,
        };
        let bytes = absbench_core::io::read_bounded(path, MAX_SCENARIO_BYTES as u64).map_err(io)?;
        let text = String::from_utf8(bytes).map_err(|e| {
            Self::whole_file(
                path,
                format!(
                    "not valid utf-8 text (byte {})",
                    e.utf8_error().valid_up_to()
                ),
            )
        })?;
        Self::parse(&text, path)
    }

    fn whole_file(path: &Path, msg: String) -> ScenarioError {
        ScenarioError::Invalid {
            path: path.to_path_buf(),
            problems: vec![Problem {
                line: 0,
                col: 0,
                msg,
            }],
        }
    }

    /// Parses and validates scenario text. `path` names the file in messages, and its folder is the base
    /// of relative paths in the scenario.
    ///
    /// Files of schema version 1 (no `schema_version`, or 1) still load: the paper controller's
    /// estimator keys, which version 1 wrote flat in `[controller]`, are read as
    /// `[controller.estimator]` keys, with a warning each. In a version-2 file a flat estimator
    /// key is an error that says where it moved.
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
        let invalid = |problems| ScenarioError::Invalid {
            path: path.to_path_buf(),
            problems,
        };
        if text.len() > MAX_SCENARIO_BYTES {
            return Err(Self::whole_file(
                path,
                format!(
                    "the text has {} bytes: scenario files are limited to {MAX_SCENARIO_BYTES}",
                    text.len()
                ),
            ));
        }
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let index = LineIndex::new(text);
        let raw: RawScenario = match toml::from_str(text) {
            Ok(r) => r,
            Err(e) => {
                let mut p = Problems::new(&index);
                p.at(e.span(), toml_message(&e, text));
                return Err(invalid(p.into_sorted()));
            }
        };
        let mut p = Problems::new(&index);
        let mut w = Problems::new(&index);
        let base_dir = path.parent().unwrap_or(Path::new("")).to_path_buf();
        let scenario = validate(raw, text, path, &base_dir, &mut p, &mut w);
        match scenario {
            Some(mut s) if p.is_empty() => {
                // The plant's own cross-field checks, without building the bench.
                if let Err(e) = s.bench_config().and_then(|c| c.validate().map(|()| c)) {
                    p.at(None, format!("bench: {e}"));
                    return Err(invalid(p.into_sorted()));
                }
                s.warnings = w.into_sorted();
                Ok(s)
            }
            _ => {
                if p.is_empty() {
                    p.at(None, "invalid scenario");
                }
                Err(invalid(p.into_sorted()))
            }
        }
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
            pad_friction: self.pad_friction.clone(),
            sensors,
            initial_speed_mps: self.initial_speed_mps,
            amplifier: ValveAmplifier::for_max_pressure(params.max_pressure_pa),
            movement: self.movement_params,
            initial_setpoints: self.movements.initial(),
        })
    }

    /// The test program's movements: `[load]` as the vertical actuator's setpoint, `[camber]`,
    /// `[slip_angle]` and `[lateral]` (each 0 when not given).
    #[must_use]
    pub fn movement_program(&self) -> MovementProgram {
        self.movements.clone()
    }

    /// The same scenario with another controller kind, with that kind's default parameters (and the
    /// scenario's bench model, control period and wheel disc). Keeps the scenario's own parameters
    /// when the kind is the one the scenario already names.
    #[must_use]
    pub fn with_controller(&self, kind: ControllerKind) -> Scenario {
        let mut s = self.clone();
        if s.controller_kind() != kind {
            let c = controller::default_config(
                kind,
                bench_model(&s.bench),
                s.control_period_s,
                s.sensors.wheel_notches,
            );
            // The shipped `.fis` files parse and every default validates (a unit test checks it).
            if let Ok(plan) = ControllerPlan::new(c) {
                s.road_classes = crate::metrics::road_classes_for(&plan)
                    .unwrap_or_else(|_| RoadClasses::shipped());
                s.controller = plan;
            }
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
        self.controller.config().kind()
    }

    /// The controller's cut-out speed, m/s; for `none`, which never modulates, the production
    /// 3 m/s, so that its metrics use the same ABS window as the baselines.
    #[must_use]
    pub fn cutout_speed_mps(&self) -> f64 {
        match self.controller.config() {
            ControllerConfig::None(_) => 3.0,
            c => c.cutout_speed_mps(),
        }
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

    /// The warnings, one line each: `file:line:col: warning: …`.
    #[must_use]
    pub fn warning_lines(&self) -> Vec<String> {
        self.warnings
            .iter()
            .map(|w| format!("{}:{}:{}: {}", self.path.display(), w.line, w.col, w.msg))
            .collect()
    }

    /// The metrics settings that fit this scenario (stop speed, cut-out speed, bench, segments).
    #[must_use]
    pub fn metrics_config(&self) -> crate::metrics::MetricsConfig {
        crate::metrics::MetricsConfig {
            stop_speed_mps: self.stop_speed_mps,
            cutout_speed_mps: self.cutout_speed_mps(),
            // "No locked wheel above the cut-out speed": never below the production 3 m/s.
            lock_min_speed_mps: self.cutout_speed_mps().max(3.0),
            drum_radius_m: self.bench.drum_radius_m,
            belt_inertia_kg_m2: self.bench.belt_inertia_kg_m2,
            segments: self.segment_names(),
            road_classes: self.road_classes.clone(),
            ..crate::metrics::MetricsConfig::default()
        }
    }
}

/// toml's message, with a hint for the common slip of `[surface]` for `[[surface]]`.
fn toml_message(e: &toml::de::Error, text: &str) -> String {
    let msg = e.message().trim().replace('\n', " ");
    let single_surface = text.lines().any(|l| l.trim() == "[surface]");
    if single_surface
        && (msg.contains("sequence") || msg.contains("array") || msg.contains("surface"))
    {
        format!(
            "{msg}: `[surface]` is a single table, but surfaces are a list: write `[[surface]]` \
             (two brackets) for each segment"
        )
    } else {
        msg
    }
}

/// The scenario's top-level numbers: speeds, duration, seed, rates.
pub(crate) struct Times {
    initial_speed_mps: Option<f64>,
    speed_span: Option<Range<usize>>,
    duration_s: Option<f64>,
    seed: u64,
    record_rate_hz: f64,
    stop_speed_mps: f64,
    control_period_s: f64,
}

fn times(raw: &RawScenario, p: &mut Problems<'_>) -> Times {
    let initial_speed_mps = match (&raw.initial_speed_mps, &raw.initial_speed_kph) {
        (Some(a), Some(_)) => {
            p.at(
                sp(a),
                "give either `initial_speed_mps` or `initial_speed_kph`, not both",
            );
            None
        }
        (Some(v), None) => check_num(p, v, "initial_speed_mps", Bounds::above(0.0, 150.0)),
        (None, Some(v)) => {
            check_num(p, v, "initial_speed_kph", Bounds::above(0.0, 540.0)).map(kph_to_mps)
        }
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
        Some(v) => check_num(p, v, "duration_s", Bounds::above(0.0, 3600.0)),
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
    Times {
        initial_speed_mps,
        speed_span,
        duration_s,
        seed,
        record_rate_hz: num_or(
            p,
            &raw.record_rate_hz,
            "record_rate_hz",
            1000.0,
            Bounds::above(0.0, 1e6),
        ),
        stop_speed_mps: num_or(
            p,
            &raw.stop_speed_mps,
            "stop_speed_mps",
            0.1,
            Bounds::above(0.0, 50.0),
        ),
        control_period_s: num_or(
            p,
            &raw.control_period_s,
            "control_period_s",
            0.01,
            Bounds::within(1e-6, 1.0),
        ),
    }
}

fn validate(
    raw: RawScenario,
    text: &str,
    path: &Path,
    base_dir: &Path,
    p: &mut Problems<'_>,
    w: &mut Problems<'_>,
) -> Option<Scenario> {
    let schema_version = match &raw.schema_version {
        None => 1,
        Some(v) if (1..=SCHEMA_VERSION).contains(v.get_ref()) => *v.get_ref(),
        Some(v) => {
            p.at(
                sp(v),
                format!(
                    "`schema_version` = {} is not supported (this version reads 1 to {SCHEMA_VERSION})",
                    v.get_ref()
                ),
            );
            SCHEMA_VERSION
        }
    };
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
    let t = times(&raw, p);
    let bench = bench::bench(&raw, p);
    let max_speed_ok = raw
        .bench
        .as_ref()
        .and_then(|b| b.max_belt_speed_kph.as_ref())
        .is_none_or(|v| (0.0..=1000.0).contains(v.get_ref()) && *v.get_ref() > 0.0);
    if let Some(v0) = t.initial_speed_mps
        && max_speed_ok
        && bench.limits.check_belt_speed_mps(v0).is_err()
    {
        p.at(
            t.speed_span.clone(),
            format!(
                "the initial speed {} m/s ({} km/h) is above the bench's maximum belt speed of {} km/h \
                 (a km/h value in `initial_speed_mps`? use `initial_speed_kph`; or raise \
                 `bench.max_belt_speed_kph`)",
                crate::fmt_num(v0),
                crate::fmt_num((v0 * 36.0).round() / 10.0),
                crate::fmt_num(bench.limits.max_belt_speed_kph())
            ),
        );
    }
    bench::sizes(&raw, &t, &bench, p);
    let brake = sections::brake_model(p, raw.brake.as_ref());
    if let BrakeModel::Hydraulic(h) = &brake
        && let Err(e) = h.validate_for_step(bench.dt_s)
    {
        let span = raw
            .brake
            .as_ref()
            .and_then(|b| b.dead_time_s.as_ref())
            .map(|v| v.span());
        p.at(span, format!("`brake.dead_time_s`: {e}"));
    }
    let surfaces = surfaces::surfaces(p, &raw.surface, base_dir);
    let (demand, pad_friction) = schedules(&raw, &bench, p);
    let movements = movements::program(&raw, &bench, t.initial_speed_mps, p);
    let movement_params = movements::params(&raw, p);
    let sensors = sections::sensors(p, raw.sensors.as_ref());
    let ctx = controller::BenchContext {
        model: bench_model(&bench),
        control_period_s: t.control_period_s,
        wheel_notches: sensors.wheel_notches,
        base_dir,
        schema_version,
        text,
    };
    let controller = controller::config(p, w, raw.controller.as_ref(), &ctx);
    let road_classes = match controller.as_ref().map(crate::metrics::road_classes_for) {
        Some(Ok(c)) => c,
        Some(Err(e)) => {
            let span = raw.controller.as_ref().and_then(|t| {
                t.get_ref()
                    .iter()
                    .find(|(k, _)| k.get_ref() == "road_fis")
                    .map(|(_, v)| v.span())
            });
            p.at(span, format!("`controller.road_fis`: {e}"));
            RoadClasses::shipped()
        }
        None => RoadClasses::shipped(),
    };
    warnings(&raw, &t, &surfaces, w);

    if let (Some(v0), Some(span)) = (t.initial_speed_mps, t.speed_span.clone())
        && v0 <= t.stop_speed_mps
    {
        p.at(
            Some(span),
            format!(
                "the initial speed {} m/s must exceed the stop speed {} m/s",
                crate::fmt_num(v0),
                crate::fmt_num(t.stop_speed_mps)
            ),
        );
    }

    Some(Scenario {
        name,
        description: raw.description.unwrap_or_default(),
        path: path.to_path_buf(),
        schema_version,
        initial_speed_mps: t.initial_speed_mps?,
        duration_s: t.duration_s?,
        seed: t.seed,
        record_rate_hz: t.record_rate_hz,
        stop_speed_mps: t.stop_speed_mps,
        control_period_s: t.control_period_s,
        bench,
        brake,
        surfaces,
        demand,
        movements,
        movement_params,
        pad_friction,
        sensors,
        controller: controller?,
        road_classes,
        warnings: Vec::new(),
    })
}

/// `[demand]` and `[pad_friction]`.
fn schedules(raw: &RawScenario, bench: &BenchParams, p: &mut Problems<'_>) -> (Schedule, Schedule) {
    let max_bar = bench.max_pressure_pa / BAR_TO_PA;
    let demand = match &raw.demand {
        None => Schedule::constant(bench.max_pressure_pa),
        Some(d) => schedule::schedule(
            p,
            "demand",
            d.span(),
            d.get_ref().interpolation.as_ref(),
            (&d.get_ref().points_bar, "points_bar"),
            (&d.get_ref().constant_bar, "constant_bar"),
            Bounds::within(0.0, max_bar),
            BAR_TO_PA,
        ),
    };
    let pad_friction = match &raw.pad_friction {
        None => Schedule::constant(1.0),
        Some(d) => schedule::schedule(
            p,
            "pad_friction",
            d.span(),
            d.get_ref().interpolation.as_ref(),
            (&d.get_ref().points, "points"),
            (&d.get_ref().constant, "constant"),
            Bounds::above(0.0, 10.0),
            1.0,
        ),
    };
    (demand, pad_friction)
}

/// What is allowed but looks like a mistake.
fn warnings(raw: &RawScenario, t: &Times, surfaces: &[SurfaceSegment], w: &mut Problems<'_>) {
    if t.record_rate_hz < MIN_QUIET_RECORD_RATE_HZ {
        w.at(
            raw.record_rate_hz.as_ref().map(|v| v.span()),
            format!(
                "`record_rate_hz` = {} records fewer than {MIN_QUIET_RECORD_RATE_HZ} samples per \
                 second: the metrics and figures will be coarse",
                crate::fmt_num(t.record_rate_hz)
            ),
        );
    }
    if let Some(duration_s) = t.duration_s {
        for (i, (seg, raw_seg)) in surfaces.iter().zip(&raw.surface).enumerate() {
            if let SegmentStart::Time(from_s) = seg.start
                && from_s >= duration_s
            {
                w.at(
                    raw_seg.get_ref().from_s.as_ref().map(|v| v.span()),
                    format!(
                        "surface {}: starts at {} s, after the run ends ({} s)",
                        i + 1,
                        crate::fmt_num(from_s),
                        crate::fmt_num(duration_s)
                    ),
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_default_controller_plans() {
        for k in ControllerKind::ALL {
            let mut c = ControllerConfig::default_for(k);
            c.set_bench(BenchModel::default(), 0.01);
            ControllerPlan::new(c).unwrap();
        }
    }
}
