//! The suite file: the regulation's speeds, surfaces and limits, and a base scenario for the bench
//! and the controllers' parameters, in TOML (km/h and bar at the keys, SI inside).
//!
//! Every key has the regulation's default (see `scenarios/r13h/r13h.toml`, which writes them all
//! out); a file names only what it changes. Unknown keys and bad values are errors that name the
//! file and the line; every problem is reported at once.

use std::ops::Range;
use std::path::{Path, PathBuf};

use absbench_control::ControllerKind;
use absbench_core::units::kph_to_mps;
use absbench_plant::Road;
use absbench_sim::Scenario;
use serde::Deserialize;
use toml::Spanned;

/// The g of the regulation's constants 0.566 and 0.849, m/s².
pub const REGULATION_G_MPS2: f64 = 9.81;

/// The largest suite file read, bytes.
pub const MAX_SUITE_BYTES: u64 = 1 << 20;

/// One problem in a suite file, with its line (1-based; 0 for the whole file).
#[derive(Debug, Clone, PartialEq)]
pub struct SuiteProblem {
    /// Line, 1-based (0: the whole file).
    pub line: usize,
    /// What is wrong.
    pub msg: String,
}

/// Errors reading a suite.
#[derive(Debug, thiserror::Error)]
pub enum SuiteError {
    /// The file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not a valid suite: every problem, `file:line: message`.
    #[error("{}", lines(path, problems))]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Every problem found.
        problems: Vec<SuiteProblem>,
    },
    /// The base scenario is not valid.
    #[error("{}: base scenario: {source}", path.display())]
    Base {
        /// The suite file.
        path: PathBuf,
        /// The scenario's own error (file:line: …).
        #[source]
        source: absbench_sim::ScenarioError,
    },
}

fn lines(path: &Path, problems: &[SuiteProblem]) -> String {
    problems
        .iter()
        .map(|p| format!("{}:{}: {}", path.display(), p.line, p.msg))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Utilisation of adhesion (Annex 6, Appendix 2): the k series and the z_AL runs.
#[derive(Debug, Clone, PartialEq)]
pub struct AdhesionSpec {
    /// Initial speed of the k series (Appendix 2: 50 km/h), m/s.
    pub k_initial_speed_mps: f64,
    /// The speed window of t in the k series (40 → 20 km/h), m/s.
    pub k_window_mps: (f64, f64),
    /// `z = k_constant / t` (0.566 for 40 → 20 km/h).
    pub k_constant: f64,
    /// The band of times averaged: [t_min, (1 + band)·t_min] (0.05).
    pub k_band: f64,
    /// Pressures per level of the series (each level spans the previous level's best bracket).
    pub k_steps_per_level: usize,
    /// Levels of the series (1: one even series from 0 to the bench's maximum pressure).
    pub k_levels: usize,
    /// Initial speed of the z_AL runs (55 km/h), m/s.
    pub zal_initial_speed_mps: f64,
    /// The speed window of t in the z_AL runs (45 → 15 km/h), m/s.
    pub zal_window_mps: (f64, f64),
    /// `z_AL = zal_constant / t_m` (0.849 for 45 → 15 km/h).
    pub zal_constant: f64,
    /// Runs averaged for t_m (3).
    pub zal_runs: usize,
    /// Pass limit of ε = z_AL / k_M (0.75).
    pub min_epsilon: f64,
    /// Largest |k − µ*| / µ* before the report says why the procedure disagrees (0.03).
    pub k_check_tolerance: f64,
    /// A surface is "high adhesion" at k ≥ this (0.8: "about 0.8").
    pub high_min_k: f64,
    /// A surface is "low adhesion" at k ≤ this (0.3).
    pub low_max_k: f64,
}

/// Wheel lock under sudden full application (Annex 6 §5.2.1).
#[derive(Debug, Clone, PartialEq)]
pub struct LockSpec {
    /// The low initial speed (40 km/h), m/s.
    pub low_speed_mps: f64,
    /// The high initial speed as a fraction of the bench's v_max (0.8).
    pub high_speed_fraction: f64,
    /// The cap of the high initial speed (120 km/h), m/s.
    pub high_speed_cap_mps: f64,
    /// Slip at or above which the wheel counts as locked (0.9).
    pub lock_slip: f64,
    /// A lock lasts longer than this to count, s (0.1; a design choice, see the README).
    pub lock_duration_s: f64,
    /// Lock below this belt speed is allowed (15 km/h), m/s.
    pub lock_min_speed_mps: f64,
}

/// One µ-jump: where the run starts and the belt speed at which the surface changes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JumpSpec {
    /// Initial belt speed, m/s.
    pub start_speed_mps: f64,
    /// Belt speed at the jump, m/s (the jump is placed at the belt distance where the run on the
    /// first surface alone passes this speed).
    pub jump_speed_mps: f64,
}

/// µ-jumps (Annex 6 §5.2.2, §5.2.3).
#[derive(Debug, Clone, PartialEq)]
pub struct MuJumpSpec {
    /// The high-adhesion surface (a road preset name).
    pub high: Road,
    /// The low-adhesion surface.
    pub low: Road,
    /// Qualifying pair: k_H ≥ this (0.5).
    pub min_k_high: f64,
    /// Qualifying pair: k_H / k_L ≥ this (2).
    pub min_ratio: f64,
    /// High → low jumps: at a high and at a low speed.
    pub high_to_low: Vec<JumpSpec>,
    /// Low → high jump (at about 50 km/h).
    pub low_to_high: JumpSpec,
    /// Low → high passes when the deceleration reaches this fraction of k_H·g (0.75).
    pub rise_fraction: f64,
    /// The "reasonable time" is this many valve rise times (10; a design choice).
    pub valve_time_factor: f64,
    /// The deceleration is the belt speed's slope over this window, s (0.05).
    pub decel_window_s: f64,
}

/// A whole suite: what to run and the limits to hold it against.
#[derive(Debug, Clone)]
pub struct Suite {
    /// The file it was read from (or `<defaults>`).
    pub path: PathBuf,
    /// The base scenario: bench, brake, sensors and controller parameters (its speeds, surfaces
    /// and demand are replaced by each test's).
    pub base: Scenario,
    /// Controllers, in order.
    pub controllers: Vec<ControllerKind>,
    /// Surfaces for the utilisation of adhesion and the lock tests, in order.
    pub surfaces: Vec<Road>,
    /// The first sensor seed (run i of a test uses seed + i).
    pub seed: u64,
    /// Utilisation of adhesion.
    pub adhesion: AdhesionSpec,
    /// Wheel lock.
    pub lock: LockSpec,
    /// µ-jumps.
    pub mu_jump: MuJumpSpec,
}

/// The default suite file's text (shipped as `scenarios/r13h/r13h.toml`).
pub const DEFAULT_SUITE: &str = include_str!("../../../scenarios/r13h/r13h.toml");
/// The default base scenario's text (shipped as `scenarios/r13h/base.toml`).
pub const DEFAULT_BASE: &str = include_str!("../../../scenarios/r13h/base.toml");

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSuite {
    schema_version: Option<Spanned<i64>>,
    base_scenario: Option<Spanned<String>>,
    controllers: Option<Spanned<Vec<Spanned<String>>>>,
    surfaces: Option<Spanned<Vec<Spanned<String>>>>,
    seed: Option<Spanned<i64>>,
    #[serde(default)]
    adhesion: RawAdhesion,
    #[serde(default)]
    lock: RawLock,
    #[serde(default)]
    mu_jump: RawMuJump,
}

type Num = Option<Spanned<f64>>;
type Int = Option<Spanned<i64>>;

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAdhesion {
    k_initial_speed_kph: Num,
    k_from_kph: Num,
    k_to_kph: Num,
    k_band: Num,
    k_steps_per_level: Int,
    k_levels: Int,
    zal_initial_speed_kph: Num,
    zal_from_kph: Num,
    zal_to_kph: Num,
    zal_runs: Int,
    min_epsilon: Num,
    k_check_tolerance: Num,
    high_min_k: Num,
    low_max_k: Num,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLock {
    low_speed_kph: Num,
    high_speed_fraction: Num,
    high_speed_cap_kph: Num,
    lock_slip: Num,
    lock_duration_s: Num,
    lock_min_speed_kph: Num,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawJump {
    start_kph: Spanned<f64>,
    jump_kph: Spanned<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMuJump {
    high: Option<Spanned<String>>,
    low: Option<Spanned<String>>,
    min_k_high: Num,
    min_ratio: Num,
    high_to_low: Option<Spanned<Vec<RawJump>>>,
    low_to_high: Option<Spanned<RawJump>>,
    rise_fraction: Num,
    valve_time_factor: Num,
    decel_window_s: Num,
}

/// Byte offset → 1-based line.
struct LineIndex(Vec<usize>);

impl LineIndex {
    fn new(text: &str) -> Self {
        let mut starts = vec![0];
        starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        Self(starts)
    }
    fn line(&self, offset: usize) -> usize {
        match self.0.binary_search(&offset) {
            Ok(i) => i + 1,
            Err(i) => i,
        }
    }
}

struct Checker<'a> {
    index: &'a LineIndex,
    problems: Vec<SuiteProblem>,
}

impl Checker<'_> {
    fn at(&mut self, span: Option<Range<usize>>, msg: impl Into<String>) {
        let line = span.map_or(0, |s| self.index.line(s.start));
        self.problems.push(SuiteProblem {
            line,
            msg: msg.into(),
        });
    }

    /// A number in `[lo, hi]` (or its default).
    fn num(&mut self, v: &Num, key: &str, default: f64, lo: f64, hi: f64, unit: &str) -> f64 {
        match v {
            None => default,
            Some(s) => {
                let x = *s.get_ref();
                if x.is_finite() && x >= lo && x <= hi {
                    x
                } else {
                    self.at(
                        Some(s.span()),
                        format!(
                            "`{key}` = {}: expected a number in [{}, {}]{unit}",
                            absbench_sim::fmt_num(x),
                            absbench_sim::fmt_num(lo),
                            absbench_sim::fmt_num(hi)
                        ),
                    );
                    default
                }
            }
        }
    }

    fn int(&mut self, v: &Int, key: &str, default: usize, lo: i64, hi: i64) -> usize {
        match v {
            None => default,
            Some(s) => {
                let x = *s.get_ref();
                if (lo..=hi).contains(&x) {
                    x as usize
                } else {
                    self.at(
                        Some(s.span()),
                        format!("`{key}` = {x}: expected a whole number in [{lo}, {hi}]"),
                    );
                    default
                }
            }
        }
    }

    fn road(&mut self, v: &Spanned<String>, key: &str) -> Option<Road> {
        let r = Road::from_name(v.get_ref());
        if r.is_none() {
            let names: Vec<&str> = Road::ALL.iter().map(Road::name).collect();
            self.at(
                Some(v.span()),
                format!(
                    "`{key}`: unknown surface `{}` (expected one of {})",
                    v.get_ref(),
                    names.join(", ")
                ),
            );
        }
        r
    }
}

/// The speed-window order check: `from` above `to`.
fn window(c: &mut Checker<'_>, from: &Num, to: &Num, key: &str, d: (f64, f64)) -> (f64, f64) {
    let a = c.num(from, &format!("{key}_from_kph"), d.0, 1.0, 400.0, " km/h");
    let b = c.num(to, &format!("{key}_to_kph"), d.1, 0.0, 400.0, " km/h");
    if a <= b {
        c.at(
            from.as_ref().or(to.as_ref()).map(Spanned::span),
            format!("`{key}_from_kph` ({a}) must be above `{key}_to_kph` ({b})"),
        );
    }
    (kph_to_mps(a), kph_to_mps(b))
}

/// One jump's speeds: the jump below the start.
fn jump(c: &mut Checker<'_>, r: &RawJump, key: &str) -> JumpSpec {
    let s = c.num(
        &Some(r.start_kph.clone()),
        &format!("{key}.start_kph"),
        0.0,
        1.0,
        400.0,
        " km/h",
    );
    let j = c.num(
        &Some(r.jump_kph.clone()),
        &format!("{key}.jump_kph"),
        0.0,
        1.0,
        400.0,
        " km/h",
    );
    if s <= j {
        c.at(
            Some(r.jump_kph.span()),
            format!("`{key}`: the jump ({j} km/h) must come below the start speed ({s} km/h)"),
        );
    }
    JumpSpec {
        start_speed_mps: kph_to_mps(s),
        jump_speed_mps: kph_to_mps(j),
    }
}

impl Suite {
    /// The shipped defaults (the regulation's figures, the shipped base scenario).
    ///
    /// # Errors
    ///
    /// Never for the shipped files (a unit test checks it).
    pub fn defaults() -> Result<Suite, SuiteError> {
        Self::parse_inner(DEFAULT_SUITE, Path::new("scenarios/r13h/r13h.toml"), true)
    }

    /// Reads a suite file; its base scenario is read relative to the file's folder.
    ///
    /// # Errors
    ///
    /// [`SuiteError::Io`], [`SuiteError::Invalid`] (every problem with its line) or
    /// [`SuiteError::Base`].
    pub fn from_path(path: &Path) -> Result<Suite, SuiteError> {
        let io = |source| SuiteError::Io {
            path: path.to_path_buf(),
            source,
        };
        let bytes = absbench_core::io::read_bounded(path, MAX_SUITE_BYTES).map_err(io)?;
        let text = String::from_utf8(bytes).map_err(|e| SuiteError::Invalid {
            path: path.to_path_buf(),
            problems: vec![SuiteProblem {
                line: 0,
                msg: format!(
                    "not valid utf-8 text (byte {})",
                    e.utf8_error().valid_up_to()
                ),
            }],
        })?;
        Self::parse(&text, path)
    }

    /// Parses suite text; `path` names the file in messages and its folder is the base of
    /// `base_scenario`. Without `base_scenario` the shipped base scenario is used.
    ///
    /// # Errors
    ///
    /// As [`Suite::from_path`].
    pub fn parse(text: &str, path: &Path) -> Result<Suite, SuiteError> {
        Self::parse_inner(text, path, false)
    }

    /// `embedded`: the shipped suite, whose base scenario is the shipped one (compiled in).
    fn parse_inner(text: &str, path: &Path, embedded: bool) -> Result<Suite, SuiteError> {
        let index = LineIndex::new(text);
        let invalid = |problems| SuiteError::Invalid {
            path: path.to_path_buf(),
            problems,
        };
        let raw: RawSuite = match toml::from_str(text) {
            Ok(r) => r,
            Err(e) => {
                let line = e.span().map_or(0, |s| index.line(s.start));
                return Err(invalid(vec![SuiteProblem {
                    line,
                    msg: e.message().trim().replace('\n', " "),
                }]));
            }
        };
        let mut c = Checker {
            index: &index,
            problems: Vec::new(),
        };
        if let Some(v) = &raw.schema_version
            && *v.get_ref() != 1
        {
            c.at(
                Some(v.span()),
                format!(
                    "`schema_version` = {}: this absbench reads suite version 1",
                    v.get_ref()
                ),
            );
        }
        let controllers = match &raw.controllers {
            None => vec![
                ControllerKind::PaperFuzzy,
                ControllerKind::Pi,
                ControllerKind::Bosch,
                ControllerKind::Oracle,
                ControllerKind::None,
            ],
            Some(list) => {
                let mut out = Vec::new();
                for n in list.get_ref() {
                    match ControllerKind::from_name(n.get_ref()) {
                        Some(k) if !out.contains(&k) => out.push(k),
                        Some(_) => c.at(
                            Some(n.span()),
                            format!("`controllers`: `{}` is listed twice", n.get_ref()),
                        ),
                        None => {
                            let names: Vec<&str> =
                                ControllerKind::ALL.iter().map(|k| k.name()).collect();
                            c.at(
                                Some(n.span()),
                                format!(
                                    "`controllers`: unknown controller `{}` (expected one of {})",
                                    n.get_ref(),
                                    names.join(", ")
                                ),
                            );
                        }
                    }
                }
                if out.is_empty() && list.get_ref().is_empty() {
                    c.at(Some(list.span()), "`controllers`: give at least one");
                }
                out
            }
        };
        let surfaces = match &raw.surfaces {
            None => vec![Road::DryAsphalt, Road::WetAsphalt, Road::Snow, Road::Ice],
            Some(list) => {
                let mut out = Vec::new();
                for n in list.get_ref() {
                    if let Some(r) = c.road(n, "surfaces") {
                        if out.contains(&r) {
                            c.at(
                                Some(n.span()),
                                format!("`surfaces`: `{}` is listed twice", n.get_ref()),
                            );
                        } else {
                            out.push(r);
                        }
                    }
                }
                if list.get_ref().is_empty() {
                    c.at(Some(list.span()), "`surfaces`: give at least one");
                }
                out
            }
        };
        let seed = match &raw.seed {
            None => 13,
            Some(s) if *s.get_ref() >= 0 => *s.get_ref() as u64,
            Some(s) => {
                c.at(
                    Some(s.span()),
                    format!("`seed` = {}: expected a whole number ≥ 0", s.get_ref()),
                );
                0
            }
        };
        let a = &raw.adhesion;
        let k_window = window(&mut c, &a.k_from_kph, &a.k_to_kph, "k", (40.0, 20.0));
        let zal_window = window(&mut c, &a.zal_from_kph, &a.zal_to_kph, "zal", (45.0, 15.0));
        // The regulation's 0.566 and 0.849 are Δv / g for its windows with g rounded to 9.81 m/s²
        // (20 km/h / 9.81 = 0.566, 30 km/h / 9.81 = 0.849); any other window gets its own Δv / g,
        // with the same g. Against the bench's 9.806 65 that puts z 0.04 % low.
        let g = REGULATION_G_MPS2;
        let adhesion = AdhesionSpec {
            k_initial_speed_mps: kph_to_mps(c.num(
                &a.k_initial_speed_kph,
                "k_initial_speed_kph",
                50.0,
                1.0,
                400.0,
                " km/h",
            )),
            k_window_mps: k_window,
            k_constant: (k_window.0 - k_window.1) / g,
            k_band: c.num(&a.k_band, "k_band", 0.05, 0.0, 0.5, ""),
            k_steps_per_level: c.int(&a.k_steps_per_level, "k_steps_per_level", 20, 4, 200),
            k_levels: c.int(&a.k_levels, "k_levels", 4, 1, 8),
            zal_initial_speed_mps: kph_to_mps(c.num(
                &a.zal_initial_speed_kph,
                "zal_initial_speed_kph",
                55.0,
                1.0,
                400.0,
                " km/h",
            )),
            zal_window_mps: zal_window,
            zal_constant: (zal_window.0 - zal_window.1) / g,
            zal_runs: c.int(&a.zal_runs, "zal_runs", 3, 1, 20),
            min_epsilon: c.num(&a.min_epsilon, "min_epsilon", 0.75, 0.0, 1.0, ""),
            k_check_tolerance: c.num(
                &a.k_check_tolerance,
                "k_check_tolerance",
                0.03,
                0.0,
                1.0,
                "",
            ),
            high_min_k: c.num(&a.high_min_k, "high_min_k", 0.8, 0.0, 2.0, ""),
            low_max_k: c.num(&a.low_max_k, "low_max_k", 0.3, 0.0, 2.0, ""),
        };
        if adhesion.k_initial_speed_mps <= adhesion.k_window_mps.0 {
            c.at(
                a.k_initial_speed_kph.as_ref().map(Spanned::span),
                "`k_initial_speed_kph` must be above `k_from_kph`",
            );
        }
        if adhesion.zal_initial_speed_mps <= adhesion.zal_window_mps.0 {
            c.at(
                a.zal_initial_speed_kph.as_ref().map(Spanned::span),
                "`zal_initial_speed_kph` must be above `zal_from_kph`",
            );
        }
        let l = &raw.lock;
        let lock = LockSpec {
            low_speed_mps: kph_to_mps(c.num(
                &l.low_speed_kph,
                "low_speed_kph",
                40.0,
                1.0,
                400.0,
                " km/h",
            )),
            high_speed_fraction: c.num(
                &l.high_speed_fraction,
                "high_speed_fraction",
                0.8,
                0.0,
                1.0,
                "",
            ),
            high_speed_cap_mps: kph_to_mps(c.num(
                &l.high_speed_cap_kph,
                "high_speed_cap_kph",
                120.0,
                1.0,
                400.0,
                " km/h",
            )),
            lock_slip: c.num(&l.lock_slip, "lock_slip", 0.9, 0.1, 1.0, ""),
            lock_duration_s: c.num(&l.lock_duration_s, "lock_duration_s", 0.1, 0.0, 10.0, " s"),
            lock_min_speed_mps: kph_to_mps(c.num(
                &l.lock_min_speed_kph,
                "lock_min_speed_kph",
                15.0,
                0.0,
                400.0,
                " km/h",
            )),
        };
        let m = &raw.mu_jump;
        let high = m
            .high
            .as_ref()
            .map_or(Some(Road::DryAsphalt), |v| c.road(v, "mu_jump.high"))
            .unwrap_or(Road::DryAsphalt);
        let low = m
            .low
            .as_ref()
            .map_or(Some(Road::Snow), |v| c.road(v, "mu_jump.low"))
            .unwrap_or(Road::Snow);
        let high_to_low = match &m.high_to_low {
            None => vec![
                JumpSpec {
                    start_speed_mps: kph_to_mps(110.0),
                    jump_speed_mps: kph_to_mps(80.0),
                },
                JumpSpec {
                    start_speed_mps: kph_to_mps(60.0),
                    jump_speed_mps: kph_to_mps(30.0),
                },
            ],
            Some(v) => {
                let out: Vec<JumpSpec> = v
                    .get_ref()
                    .iter()
                    .map(|r| jump(&mut c, r, "mu_jump.high_to_low"))
                    .collect();
                if out.is_empty() {
                    c.at(
                        Some(v.span()),
                        "`mu_jump.high_to_low`: give at least one jump",
                    );
                }
                out
            }
        };
        let low_to_high = match &m.low_to_high {
            None => JumpSpec {
                start_speed_mps: kph_to_mps(65.0),
                jump_speed_mps: kph_to_mps(50.0),
            },
            Some(v) => jump(&mut c, v.get_ref(), "mu_jump.low_to_high"),
        };
        let mu_jump = MuJumpSpec {
            high,
            low,
            min_k_high: c.num(&m.min_k_high, "min_k_high", 0.5, 0.0, 2.0, ""),
            min_ratio: c.num(&m.min_ratio, "min_ratio", 2.0, 1.0, 100.0, ""),
            high_to_low,
            low_to_high,
            rise_fraction: c.num(&m.rise_fraction, "rise_fraction", 0.75, 0.0, 1.0, ""),
            valve_time_factor: c.num(
                &m.valve_time_factor,
                "valve_time_factor",
                10.0,
                1.0,
                1000.0,
                "",
            ),
            decel_window_s: c.num(&m.decel_window_s, "decel_window_s", 0.05, 0.001, 1.0, " s"),
        };
        if high == low {
            c.at(
                m.low.as_ref().or(m.high.as_ref()).map(Spanned::span),
                "`mu_jump`: `high` and `low` are the same surface",
            );
        }
        if !c.problems.is_empty() {
            let mut p = c.problems;
            p.sort_by_key(|p| p.line);
            return Err(invalid(p));
        }
        let base = match &raw.base_scenario {
            _ if embedded => Scenario::parse(DEFAULT_BASE, Path::new("scenarios/r13h/base.toml")),
            None => Scenario::parse(DEFAULT_BASE, Path::new("scenarios/r13h/base.toml")),
            Some(rel) => {
                let dir = path.parent().unwrap_or(Path::new(""));
                let file = dir.join(rel.get_ref());
                if !file.is_file() {
                    return Err(invalid(vec![SuiteProblem {
                        line: index.line(rel.span().start),
                        msg: format!("`base_scenario`: no file {}", file.display()),
                    }]));
                }
                Scenario::from_path(&file)
            }
        }
        .map_err(|source| SuiteError::Base {
            path: path.to_path_buf(),
            source,
        })?;
        let suite = Suite {
            path: path.to_path_buf(),
            base,
            controllers,
            surfaces,
            seed,
            adhesion,
            lock,
            mu_jump,
        };
        let vmax = suite.base.bench.limits.max_belt_speed_mps;
        let mut speeds = vec![
            (
                "adhesion.k_initial_speed_kph",
                suite.adhesion.k_initial_speed_mps,
            ),
            (
                "adhesion.zal_initial_speed_kph",
                suite.adhesion.zal_initial_speed_mps,
            ),
            ("lock.low_speed_kph", suite.lock.low_speed_mps),
            (
                "mu_jump.low_to_high.start_kph",
                suite.mu_jump.low_to_high.start_speed_mps,
            ),
        ];
        for j in &suite.mu_jump.high_to_low {
            speeds.push(("mu_jump.high_to_low.start_kph", j.start_speed_mps));
        }
        let over: Vec<SuiteProblem> = speeds
            .into_iter()
            .filter(|(_, v)| *v > vmax)
            .map(|(k, v)| SuiteProblem {
                line: 0,
                msg: format!(
                    "`{k}` = {} km/h is above the bench's largest belt speed, {} km/h",
                    absbench_sim::fmt_num(absbench_core::units::mps_to_kph(v)),
                    absbench_sim::fmt_num(suite.base.bench.limits.max_belt_speed_kph())
                ),
            })
            .collect();
        if !over.is_empty() {
            return Err(invalid(over));
        }
        Ok(suite)
    }

    /// The high initial speed of the lock test: `fraction · v_max`, capped (0.8 · v_max ≤ 120 km/h),
    /// v_max being the bench's largest belt speed (`BenchLimits::max_belt_speed_kph`), m/s.
    #[must_use]
    pub fn lock_high_speed_mps(&self) -> f64 {
        (self.lock.high_speed_fraction * self.base.bench.limits.max_belt_speed_mps)
            .min(self.lock.high_speed_cap_mps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_suite_reads_and_has_the_regulations_figures() {
        let s = Suite::defaults().unwrap();
        assert!(
            (s.adhesion.k_constant - 0.566).abs() < 1e-3,
            "{}",
            s.adhesion.k_constant
        );
        assert!(
            (s.adhesion.zal_constant - 0.849).abs() < 1e-3,
            "{}",
            s.adhesion.zal_constant
        );
        assert_eq!(s.adhesion.zal_runs, 3);
        assert!((absbench_core::units::mps_to_kph(s.lock_high_speed_mps()) - 120.0).abs() < 1e-9);
        assert_eq!(s.controllers.len(), 5);
        assert_eq!(s.surfaces.len(), 4);
    }

    #[test]
    fn bad_values_name_their_lines() {
        let text = "surfaces = [\"dry-asphalt\", \"mud\"]\n[adhesion]\nmin_epsilon = 1.5\n[lock]\nlock_slip = 0.0\n";
        let e = Suite::parse(text, Path::new("s.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("s.toml:1: `surfaces`: unknown surface `mud`"),
            "{e}"
        );
        assert!(e.contains("s.toml:3: `min_epsilon` = 1.5"), "{e}");
        assert!(e.contains("s.toml:5: `lock_slip` = 0"), "{e}");
    }

    #[test]
    fn unknown_keys_and_syntax_errors_name_their_lines() {
        let e = Suite::parse("\n[lock]\nlock_sleep = 0.9\n", Path::new("s.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("s.toml:3:") && e.contains("lock_sleep"),
            "{e}"
        );
        let e = Suite::parse("seed = \n", Path::new("s.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("s.toml:1:"), "{e}");
    }

    #[test]
    fn a_missing_base_scenario_is_named() {
        let e = Suite::parse(
            "\n\nbase_scenario = \"nope.toml\"\n",
            Path::new("/tmp/x/s.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("s.toml:3: `base_scenario`: no file"), "{e}");
    }

    #[test]
    fn a_start_above_the_benchs_range_is_refused() {
        let e = Suite::parse("[lock]\nlow_speed_kph = 250.0\n", Path::new("s.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("largest belt speed"), "{e}");
    }
}
