//! `resources/absbench-fmu.toml`: which unit an FMU is and how it is configured.
//!
//! ```toml
//! [unit]
//! kind = "controller"        # or "bench"
//! fmi = "2.0"                # or "3.0"
//! step_s = 0.01              # the communication step (the control period)
//! name = "abs_controller"    # the model name (optional)
//!
//! [controller]
//! kind = "paper-fuzzy"       # any controller kind
//! road_fis = "road_type.fis" # files in resources/ (paper-fuzzy, fuzzy-tuned)
//! pressure_fis = "pressure.fis"
//! [controller.model]         # the controller's model of the bench, SI
//! normal_load_n = 3200.0
//! [controller.params]        # the kind's parameters, as in a scenario's [controller]
//! slip_ref_gain = 0.3
//! ```
//!
//! `[bench]` is [`crate::bench::BenchUnitConfig`]. Every key is checked (unknown keys are errors)
//! and every error names the file and, where the TOML parser knows it, the line.

use std::path::{Path, PathBuf};

use absbench_control::{BenchModel, ControllerConfig, ControllerKind};
use serde::{Deserialize, Serialize};

use crate::bench::{BenchModel as BenchUnit, BenchUnitConfig};
use crate::controller::ControllerModel;
use crate::{FmiVersion, Model, RESOURCE_CONFIG};

/// Which unit an FMU is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum UnitKind {
    /// A controller of some kind.
    Controller,
    /// A scenario's bench.
    Bench,
}

/// `[unit]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnitSection {
    /// Controller or bench.
    pub kind: UnitKind,
    /// `"2.0"` or `"3.0"`.
    pub fmi: String,
    /// The communication step, s (the control period).
    pub step_s: f64,
    /// The model name in the model description (default: `abs_controller` / `bench`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
}

/// The controller's model of the bench (the control crate's `BenchModel`), SI.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[allow(missing_docs)]
pub struct ModelSection {
    pub normal_load_n: f64,
    pub rolling_radius_m: f64,
    pub wheel_inertia_kg_m2: f64,
    pub brake_gain_nm_per_pa: f64,
    pub drum_radius_m: f64,
    pub belt_inertia_kg_m2: f64,
    pub max_pressure_pa: f64,
}

impl Default for ModelSection {
    fn default() -> Self {
        Self::from(BenchModel::default())
    }
}

impl From<BenchModel> for ModelSection {
    fn from(m: BenchModel) -> Self {
        Self {
            normal_load_n: m.normal_load_n,
            rolling_radius_m: m.rolling_radius_m,
            wheel_inertia_kg_m2: m.wheel_inertia_kg_m2,
            brake_gain_nm_per_pa: m.brake_gain_nm_per_pa,
            drum_radius_m: m.drum_radius_m,
            belt_inertia_kg_m2: m.belt_inertia_kg_m2,
            max_pressure_pa: m.max_pressure_pa,
        }
    }
}

impl From<ModelSection> for BenchModel {
    fn from(m: ModelSection) -> Self {
        Self {
            normal_load_n: m.normal_load_n,
            rolling_radius_m: m.rolling_radius_m,
            wheel_inertia_kg_m2: m.wheel_inertia_kg_m2,
            brake_gain_nm_per_pa: m.brake_gain_nm_per_pa,
            drum_radius_m: m.drum_radius_m,
            belt_inertia_kg_m2: m.belt_inertia_kg_m2,
            max_pressure_pa: m.max_pressure_pa,
        }
    }
}

/// `[controller]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// The kind's name (`paper-fuzzy`, `pi`, …).
    pub kind: String,
    /// The road-type `.fis`, a file in `resources/` (paper-fuzzy and fuzzy-tuned only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub road_fis: Option<String>,
    /// The pressure `.fis`, a file in `resources/` (paper-fuzzy and fuzzy-tuned only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure_fis: Option<String>,
    /// The controller's model of the bench.
    #[serde(default)]
    pub model: ModelSection,
    /// The kind's parameters (the control crate's parameter struct, serde names, as a scenario's
    /// `[controller]` writes them); missing keys take their defaults.
    #[serde(default)]
    pub params: toml::Table,
}

/// A file to put into the FMU's `resources/`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ResourceFile {
    /// The name inside `resources/` (a plain relative path, `/`-separated).
    pub name: String,
    /// Where its bytes come from.
    pub source: ResourceSource,
}

/// Where a resource file's bytes come from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ResourceSource {
    /// A file on disk.
    File(PathBuf),
    /// Bytes in memory (e.g. a shipped `.fis`).
    Bytes(Vec<u8>),
}

impl ControllerSection {
    /// The section for `config` (its kind, model and parameters), and the `.fis` files the unit
    /// needs in `resources/`: the configuration's own files, or the shipped ones where it has
    /// none (so the FMU always loads its fuzzy systems from its resources).
    ///
    /// # Errors
    /// Parameters that do not serialise (never for the control crate's structs).
    pub fn from_config(config: &ControllerConfig) -> Result<(Self, Vec<ResourceFile>), String> {
        use absbench_control::{RoadInput, shipped};
        let value = match config {
            ControllerConfig::None(p) => toml::Table::try_from(p),
            ControllerConfig::PaperFuzzy(p) | ControllerConfig::FuzzyTuned(p) => {
                toml::Table::try_from(p)
            }
            ControllerConfig::BangBang(p) => toml::Table::try_from(p),
            ControllerConfig::Pi(p) => toml::Table::try_from(p),
            ControllerConfig::Bosch(p) => toml::Table::try_from(p),
            ControllerConfig::Oracle(p) => toml::Table::try_from(p),
        };
        let mut params = value.map_err(|e| format!("controller parameters: {e}"))?;
        params.remove("road_fis");
        params.remove("pressure_fis");
        let mut files = Vec::new();
        let (mut road_fis, mut pressure_fis) = (None, None);
        if let ControllerConfig::PaperFuzzy(p) | ControllerConfig::FuzzyTuned(p) = config {
            let tuned = config.kind() == ControllerKind::FuzzyTuned;
            let (road_text, road_name) = match p.road_input {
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
            let (pressure_text, pressure_name) = if tuned {
                (
                    shipped::TUNED_PRESSURE_FIS,
                    shipped::TUNED_PRESSURE_FIS_NAME,
                )
            } else {
                (shipped::PRESSURE_FIS, shipped::PRESSURE_FIS_NAME)
            };
            let mut add = |given: &Option<PathBuf>, text: &str, name: &str, fallback: &str| {
                let file = match given {
                    Some(path) => ResourceFile {
                        name: path
                            .file_name()
                            .map_or_else(|| fallback.to_owned(), |n| n.to_string_lossy().into()),
                        source: ResourceSource::File(path.clone()),
                    },
                    None => ResourceFile {
                        name: name.to_owned(),
                        source: ResourceSource::Bytes(text.as_bytes().to_vec()),
                    },
                };
                let n = file.name.clone();
                files.push(file);
                n
            };
            road_fis = Some(add(&p.road_fis, road_text, road_name, "road_type.fis"));
            let mut pname = add(
                &p.pressure_fis,
                pressure_text,
                pressure_name,
                "pressure.fis",
            );
            if road_fis.as_deref() == Some(pname.as_str()) {
                // Two user files of the same name from different folders.
                pname = format!("pressure_{pname}");
                if let Some(last) = files.last_mut() {
                    last.name.clone_from(&pname);
                }
            }
            pressure_fis = Some(pname);
        }
        Ok((
            Self {
                kind: config.kind().name().to_owned(),
                road_fis,
                pressure_fis,
                model: ModelSection::from(*config.model()),
                params,
            },
            files,
        ))
    }
}

/// The whole `resources/absbench-fmu.toml`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnitConfig {
    /// `[unit]`.
    pub unit: UnitSection,
    /// `[controller]`, for a controller unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<ControllerSection>,
    /// `[bench]`, for a bench unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bench: Option<BenchUnitConfig>,
}

impl UnitConfig {
    /// A controller unit's configuration for `config`, with the `.fis` files it needs in
    /// `resources/`. The communication step is the configuration's sample time.
    ///
    /// # Errors
    /// As [`ControllerSection::from_config`].
    pub fn controller(
        config: &ControllerConfig,
        fmi: FmiVersion,
    ) -> Result<(Self, Vec<ResourceFile>), String> {
        let (section, files) = ControllerSection::from_config(config)?;
        Ok((
            Self {
                unit: UnitSection {
                    kind: UnitKind::Controller,
                    fmi: fmi_name(fmi).to_owned(),
                    step_s: config.sample_time_s(),
                    name: None,
                },
                controller: Some(section),
                bench: None,
            },
            files,
        ))
    }

    /// A bench unit's configuration.
    #[must_use]
    pub fn bench(bench: BenchUnitConfig, step_s: f64, fmi: FmiVersion) -> Self {
        Self {
            unit: UnitSection {
                kind: UnitKind::Bench,
                fmi: fmi_name(fmi).to_owned(),
                step_s,
                name: None,
            },
            controller: None,
            bench: Some(bench),
        }
    }

    /// Parses and checks the file's text; `path` names it in errors.
    ///
    /// # Errors
    /// A TOML error (with its line), an unknown key, a wrong FMI version, a bad step, a missing
    /// section for the unit's kind.
    pub fn parse(text: &str, path: &Path) -> Result<Self, String> {
        let c: Self = toml::from_str(text).map_err(|e| {
            format!(
                "{}: {}",
                path.display(),
                e.to_string().trim_end().replace('\n', " ")
            )
        })?;
        c.check().map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(c)
    }

    /// Reads `resources/absbench-fmu.toml`.
    ///
    /// # Errors
    /// The file cannot be read, or as [`UnitConfig::parse`].
    pub fn read(resources: &Path) -> Result<(Self, String), String> {
        let path = resources.join(RESOURCE_CONFIG);
        let text = std::fs::read_to_string(&path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        Ok((Self::parse(&text, &path)?, text))
    }

    /// The text of the file.
    ///
    /// # Errors
    /// A value TOML cannot hold (never for a checked configuration).
    pub fn to_toml(&self) -> Result<String, String> {
        toml::to_string(self).map_err(|e| format!("cannot write {RESOURCE_CONFIG}: {e}"))
    }

    /// Checks what serde does not.
    ///
    /// # Errors
    /// The first problem.
    pub fn check(&self) -> Result<(), String> {
        self.fmi_version()?;
        if !(self.unit.step_s.is_finite() && self.unit.step_s > 0.0 && self.unit.step_s <= 1.0) {
            return Err(format!(
                "[unit] step_s = {}: must be a positive number of seconds (at most 1)",
                self.unit.step_s
            ));
        }
        match self.unit.kind {
            UnitKind::Controller => {
                let Some(c) = &self.controller else {
                    return Err("[unit] kind = \"controller\" needs a [controller] section".into());
                };
                if self.bench.is_some() {
                    return Err("a controller unit has no [bench] section".into());
                }
                if ControllerKind::from_name(&c.kind).is_none() {
                    return Err(format!(
                        "[controller] kind = \"{}\": not a controller kind (one of {})",
                        c.kind,
                        ControllerKind::ALL_WITH_TUNED.map(|k| k.name()).join(", ")
                    ));
                }
            }
            UnitKind::Bench => {
                if self.bench.is_none() {
                    return Err("[unit] kind = \"bench\" needs a [bench] section".into());
                }
                if self.controller.is_some() {
                    return Err("a bench unit has no [controller] section".into());
                }
            }
        }
        Ok(())
    }

    /// The FMI version.
    ///
    /// # Errors
    /// Neither `"2.0"` nor `"3.0"`.
    pub fn fmi_version(&self) -> Result<FmiVersion, String> {
        match self.unit.fmi.as_str() {
            "2.0" | "2" => Ok(FmiVersion::V2),
            "3.0" | "3" => Ok(FmiVersion::V3),
            other => Err(format!(
                "[unit] fmi = \"{other}\": must be \"2.0\" or \"3.0\""
            )),
        }
    }

    /// The model name.
    #[must_use]
    pub fn model_name(&self) -> String {
        self.unit
            .name
            .clone()
            .unwrap_or_else(|| match self.unit.kind {
                UnitKind::Controller => "abs_controller".to_owned(),
                UnitKind::Bench => "bench".to_owned(),
            })
    }

    /// Builds the unit from its resources folder (what instantiation does).
    ///
    /// # Errors
    /// A missing `.fis` or scenario (named), parameters that do not validate.
    pub fn build(&self, resources: &Path) -> Result<Box<dyn Model>, String> {
        match self.unit.kind {
            UnitKind::Controller => {
                let section = self
                    .controller
                    .as_ref()
                    .ok_or("[unit] kind = \"controller\" needs a [controller] section")?;
                Ok(Box::new(ControllerModel::new(
                    section,
                    self.unit.step_s,
                    resources,
                )?))
            }
            UnitKind::Bench => {
                let section = self
                    .bench
                    .clone()
                    .ok_or("[unit] kind = \"bench\" needs a [bench] section")?;
                Ok(Box::new(BenchUnit::new(section, resources)?))
            }
        }
    }
}

/// `"2.0"` / `"3.0"`.
#[must_use]
pub fn fmi_name(v: FmiVersion) -> &'static str {
    match v {
        FmiVersion::V2 => "2.0",
        FmiVersion::V3 => "3.0",
    }
}

/// The FMU's GUID (FMI 2) / instantiation token (FMI 3): a digest of the configuration's text
/// and this library's version, so an FMU's model description and its resources belong together.
#[must_use]
pub fn token(config_text: &str) -> String {
    // Two FNV-1a 64-bit digests with different offsets: 128 bits, formatted as a UUID.
    let fnv = |seed: u64| {
        let mut h = seed;
        for b in env!("CARGO_PKG_VERSION")
            .bytes()
            .chain([0u8])
            .chain(config_text.bytes())
        {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        h
    };
    let a = fnv(0xcbf2_9ce4_8422_2325);
    let b = fnv(0x8422_2325_cbf2_9ce4);
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

/// Reads an FMU's configuration from its resources folder, checks the FMI version and the token
/// the importer gives, and builds the unit.
///
/// # Errors
/// Every problem as a message for the importer's logger.
pub fn load_unit(
    resources: &Path,
    version: FmiVersion,
    expected_token: Option<&str>,
) -> Result<(UnitConfig, Box<dyn Model>), String> {
    let (config, text) = UnitConfig::read(resources)?;
    let v = config.fmi_version()?;
    if v != version {
        return Err(format!(
            "{} says fmi = \"{}\", but the importer called the FMI {} interface",
            resources.join(RESOURCE_CONFIG).display(),
            config.unit.fmi,
            fmi_name(version)
        ));
    }
    if let Some(t) = expected_token {
        let mine = token(&text);
        if t != mine {
            return Err(format!(
                "the {} {t} does not match the resources ({mine}): the model description and \
                 resources/{RESOURCE_CONFIG} are not of the same FMU",
                match version {
                    FmiVersion::V2 => "GUID",
                    FmiVersion::V3 => "instantiation token",
                }
            ));
        }
    }
    let model = config.build(resources)?;
    Ok((config, model))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_every_kind() {
        for kind in ControllerKind::ALL_WITH_TUNED {
            let cfg = ControllerConfig::default_for(kind);
            let (unit, files) = UnitConfig::controller(&cfg, FmiVersion::V2).unwrap();
            let text = unit.to_toml().unwrap();
            let back = UnitConfig::parse(&text, Path::new("x.toml")).unwrap();
            assert_eq!(back.to_toml().unwrap(), text, "{kind}");
            let paper = matches!(
                kind,
                ControllerKind::PaperFuzzy | ControllerKind::FuzzyTuned
            );
            assert_eq!(files.len(), if paper { 2 } else { 0 }, "{kind}");
        }
    }

    #[test]
    fn errors_name_the_file_and_line() {
        let text = "[unit]\nkind = \"controller\"\nfmi = \"2.0\"\nstep_s = 0.01\nbogus = 1\n";
        let e = UnitConfig::parse(text, Path::new("res/absbench-fmu.toml")).unwrap_err();
        assert!(e.contains("res/absbench-fmu.toml"), "{e}");
        assert!(e.contains("line 5"), "{e}");
        assert!(e.contains("bogus"), "{e}");
        let text = "[unit]\nkind = \"controller\"\nfmi = \"4.0\"\nstep_s = 0.01\n[controller]\nkind = \"pi\"\n";
        let e = UnitConfig::parse(text, Path::new("a.toml")).unwrap_err();
        assert!(e.contains("must be \"2.0\" or \"3.0\""), "{e}");
        let text = "[unit]\nkind = \"controller\"\nfmi = \"2.0\"\nstep_s = -1\n[controller]\nkind = \"pi\"\n";
        assert!(
            UnitConfig::parse(text, Path::new("a.toml"))
                .unwrap_err()
                .contains("step_s")
        );
        let text = "[unit]\nkind = \"controller\"\nfmi = \"2.0\"\nstep_s = 0.01\n[controller]\nkind = \"abs\"\n";
        assert!(
            UnitConfig::parse(text, Path::new("a.toml"))
                .unwrap_err()
                .contains("not a controller kind")
        );
        let text = "[unit]\nkind = \"controller\"\nfmi = \"2.0\"\nstep_s = 0.01\n";
        assert!(
            UnitConfig::parse(text, Path::new("a.toml"))
                .unwrap_err()
                .contains("needs a [controller]")
        );
    }

    #[test]
    fn fis_files_for_a_kind_without_fuzzy_blocks_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let text = "[unit]\nkind = \"controller\"\nfmi = \"2.0\"\nstep_s = 0.01\n[controller]\nkind = \"pi\"\nroad_fis = \"x.fis\"\n";
        let c = UnitConfig::parse(text, Path::new("a.toml")).unwrap();
        let Err(e) = c.build(dir.path()) else {
            panic!("built")
        };
        assert!(e.contains("no fuzzy blocks"), "{e}");
        // A misspelt parameter is named.
        let text = "[unit]\nkind = \"controller\"\nfmi = \"2.0\"\nstep_s = 0.01\n[controller]\nkind = \"pi\"\n[controller.params]\nkp_barr = 1.0\n";
        let c = UnitConfig::parse(text, Path::new("a.toml")).unwrap();
        let Err(e) = c.build(dir.path()) else {
            panic!("built")
        };
        assert!(e.contains("kp_barr"), "{e}");
    }

    #[test]
    fn token_depends_on_the_text() {
        let a = token("a");
        assert_eq!(a, token("a"));
        assert_ne!(a, token("b"));
        assert_eq!(a.len(), 38);
        assert!(a.starts_with('{') && a.ends_with('}'));
    }
}
