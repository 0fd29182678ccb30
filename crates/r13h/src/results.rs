//! The results: `r13h.json`'s structure, the verdicts and the curves behind the figures.
//!
//! Every figure is in the unit of its key's suffix (`_kph`, `_s`, `_mps2`, `_bar`); the schema is
//! documented field by field in the crate's README and in `docs/r13h.md`.

use serde::Serialize;

/// The schema version of `r13h.json`.
pub const SCHEMA_VERSION: u32 = 1;

/// A verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// The measured figure meets the limit.
    Pass,
    /// It does not.
    Fail,
    /// The test could not be run (the reason is in `detail`).
    NotRun,
}

impl Verdict {
    /// `pass`, `FAIL` or `not run`, as the reports print it.
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            Verdict::Pass => "pass",
            Verdict::Fail => "FAIL",
            Verdict::NotRun => "not run",
        }
    }
}

/// Adhesion class of a surface, by its measured k.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum AdhesionClass {
    /// k ≥ the suite's `high_min_k` (about 0.8 or more).
    High,
    /// k ≤ the suite's `low_max_k` (0.3 or less).
    Low,
    /// Neither: not a surface the annex asks for; its tests are reported but not required.
    Intermediate,
}

/// One pressure of the k series.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KPoint {
    /// The constant brake pressure, bar.
    pub pressure_bar: f64,
    /// The time from 40 to 20 km/h, s (`null` if the belt did not pass both speeds).
    pub t_s: Option<f64>,
    /// z = 0.566 / t.
    pub z: Option<f64>,
    /// The wheel locked (slip ≥ the lock slip) above 20 km/h: not a candidate for t_min.
    pub locked: bool,
}

/// The k procedure on one surface (Annex 6, Appendix 2).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SurfaceK {
    /// The surface (road preset).
    pub surface: String,
    /// Its class by k.
    pub class: AdhesionClass,
    /// k = 0.566 / t_m (here k_M = k: one wheel, no load transfer).
    pub k: f64,
    /// The fastest time from 40 to 20 km/h of the series without lock, s.
    pub t_min_s: f64,
    /// The mean of the times within [t_min, (1 + band)·t_min], s.
    pub t_m_s: f64,
    /// How many runs were averaged.
    pub runs_averaged: usize,
    /// The curve's true peak µ*.
    pub mu_peak: f64,
    /// (k − µ*) / µ*.
    pub k_error: f64,
    /// |k_error| ≤ the suite's tolerance.
    pub k_agrees: bool,
    /// Why k and µ* differ, when they do (else `null`).
    pub k_note: Option<String>,
    /// Every run of the series, in order of pressure.
    pub series: Vec<KPoint>,
}

/// The µ-jump pair's qualification (Annex 6 §5.2.2: k_H ≥ 0.5, k_H / k_L ≥ 2).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairCheck {
    /// The high-adhesion surface.
    pub high: String,
    /// The low-adhesion surface.
    pub low: String,
    /// Its k.
    pub k_high: f64,
    /// Its k.
    pub k_low: f64,
    /// k_H / k_L.
    pub ratio: f64,
    /// The limits.
    pub min_k_high: f64,
    /// The limits.
    pub min_ratio: f64,
}

/// The z_AL runs of one test (Appendix 2).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ZalData {
    /// Each run's time from 45 to 15 km/h, s.
    pub t_s: Vec<f64>,
    /// Their mean, s.
    pub t_m_s: f64,
    /// z_AL = 0.849 / t_m.
    pub z_al: f64,
    /// k_M of the surface.
    pub k_m: f64,
}

/// The placement and timing of a µ-jump.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JumpData {
    /// The first surface.
    pub from: String,
    /// The second.
    pub to: String,
    /// Initial belt speed, km/h.
    pub start_kph: f64,
    /// The belt speed the jump was placed at, km/h.
    pub jump_kph: f64,
    /// The belt distance of the jump, m.
    pub jump_at_m: f64,
    /// The time the wheel reached it, s.
    pub jump_at_s: Option<f64>,
    /// The controller modulated the pressure in the 0.5 s before the jump (ABS cycling).
    pub cycling_before_jump: bool,
    /// Low → high: the time from the jump until the deceleration reached the target, s.
    pub rise_time_s: Option<f64>,
    /// Low → high: the "reasonable time", s.
    pub reasonable_time_s: Option<f64>,
    /// Low → high: the target deceleration, m/s².
    pub target_decel_mps2: Option<f64>,
}

/// One downsampled run, for the figures (not written to `r13h.json`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RunCurve {
    /// What the run is.
    pub label: String,
    /// Time, s.
    pub t_s: Vec<f64>,
    /// Belt speed, km/h.
    pub belt_kph: Vec<f64>,
    /// Wheel circumferential speed, km/h.
    pub wheel_kph: Vec<f64>,
    /// Slip.
    pub slip: Vec<f64>,
    /// Caliper pressure, bar.
    pub pressure_bar: Vec<f64>,
}

/// One test of one controller.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TestResult {
    /// A stable id: `adhesion/SURFACE`, `lock/SURFACE/SPEEDkph`, `mu-jump/high-to-low/SPEEDkph`,
    /// `mu-jump/low-to-high/SPEEDkph`.
    pub id: String,
    /// What the test is, in words.
    pub test: String,
    /// The regulation's paragraph.
    pub paragraph: String,
    /// The surface (or `HIGH→LOW` for a jump).
    pub surface: String,
    /// The initial speed, km/h.
    pub initial_speed_kph: f64,
    /// The measured figure (`null` when not run).
    pub measured: Option<f64>,
    /// The limit.
    pub limit: f64,
    /// How they compare for a pass: `>=` or `<=`.
    pub pass_if: &'static str,
    /// The unit of `measured` and `limit` (`""` for a ratio).
    pub unit: &'static str,
    /// The verdict.
    pub verdict: Verdict,
    /// Whether the annex asks for this test (a high- or low-adhesion surface, a qualifying pair);
    /// tests on other surfaces are reported but do not count in the controller's verdict.
    pub required: bool,
    /// The measurement in words, or why the test was not run.
    pub detail: String,
    /// The z_AL runs (utilisation of adhesion).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zal: Option<ZalData>,
    /// The wheel lock found (lock and µ-jump tests).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lock: Option<crate::procedures::LockFinding>,
    /// The jump (µ-jump tests).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub jump: Option<JumpData>,
    /// The runs, for the figures.
    #[serde(skip)]
    pub curves: Vec<RunCurve>,
}

/// Every test of one controller.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ControllerResult {
    /// The controller's name.
    pub controller: String,
    /// Pass if every required test passes.
    pub verdict: Verdict,
    /// Required tests passed / failed / not run.
    pub passed: usize,
    /// See `passed`.
    pub failed: usize,
    /// See `passed`.
    pub not_run: usize,
    /// The tests, in the suite's order.
    pub tests: Vec<TestResult>,
}

/// The bench's side of the adaptation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchInfo {
    /// v_max: the bench's largest belt speed, km/h.
    pub max_belt_speed_kph: f64,
    /// The lock test's high initial speed, km/h.
    pub lock_high_speed_kph: f64,
    /// The rolling-resistance term of k's formula and where it comes from.
    pub rolling_resistance: String,
    /// How k_M is obtained from k.
    pub k_m: String,
}

/// `r13h.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct R13hReport {
    /// [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// The suite file.
    pub suite: String,
    /// The absbench version.
    pub absbench_version: &'static str,
    /// The bench.
    pub bench: BenchInfo,
    /// The k procedure, per surface.
    pub surfaces: Vec<SurfaceK>,
    /// The µ-jump pair.
    pub mu_jump_pair: PairCheck,
    /// Per controller.
    pub controllers: Vec<ControllerResult>,
    /// Split-µ (Annex 6 §5.3): why it is not run.
    pub split_mu: String,
    /// Wall-clock seconds of the whole suite.
    pub elapsed_s: f64,
}

impl R13hReport {
    /// Whether any required test of any controller failed or was not run.
    #[must_use]
    pub fn any_failed(&self) -> bool {
        self.controllers.iter().any(|c| c.verdict != Verdict::Pass)
    }
}
