//! The `[controller]` section: `kind` plus that kind's parameters.
//!
//! The parameters are the control crate's own structs (`PaperFuzzyParams`, `PiParams`, …),
//! deserialized with serde; their `validate()` is the only range table. This module only maps
//! what goes wrong back to the key's line and column, moves the keys of schema version 1, and
//! fills in what the bench knows (the model, the control period, the disc's notch count).

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::Path;

use absbench_control::serde_units::RENAMED_FIELDS;
use absbench_control::{
    BenchModel, ControlError, ControllerConfig, ControllerKind, ControllerPlan,
    baseline::{BangBangParams, BoschParams, OracleParams, PassThroughParams, PiParams},
};

use super::error::Problems;
use super::raw::Sp;
use super::sp;

pub(crate) type Table = BTreeMap<Sp<String>, Sp<toml::Value>>;

/// The estimator keys that schema version 1 wrote flat in a paper-fuzzy `[controller]` table and
/// version 2 nests under `[controller.estimator]`.
pub(crate) const ESTIMATOR_KEYS: [&str; 13] = [
    "rls",
    "forgetting",
    "initial_covariance",
    "covariance_boost",
    "freeze_slip",
    "freeze_wheel_speed_mps",
    "mu_max",
    "pressure_average",
    "skip_stale_readings",
    "wheel_notches",
    "pressure_zero_settle_samples",
    "free_rolling_samples",
    "wheel_speed_floor",
];

/// What the bench tells the controller section.
pub(crate) struct BenchContext<'a> {
    /// The bench the controller runs on.
    pub model: BenchModel,
    /// The runner's control period, s.
    pub control_period_s: f64,
    /// The scenario's `sensors.wheel_notches` (the controller's estimator knows the disc it reads,
    /// unless `estimator.wheel_notches` says otherwise).
    pub wheel_notches: u32,
    /// The folder relative `.fis` paths start from.
    pub base_dir: &'a Path,
    /// The scenario's schema version (1 or 2).
    pub schema_version: i64,
    /// The scenario's text (to find nested keys).
    pub text: &'a str,
}

/// The default configuration of `kind` on a bench: its model, the control period and the disc's
/// notch count (the estimator knows the disc it reads).
pub(crate) fn default_config(
    kind: ControllerKind,
    model: BenchModel,
    control_period_s: f64,
    wheel_notches: u32,
) -> ControllerConfig {
    let mut c = ControllerConfig::default_for(kind);
    c.set_bench(model, control_period_s);
    if let Some(e) = c.estimator_mut() {
        e.wheel_notches = wheel_notches;
    }
    c
}

/// Every key `[controller]` accepts for `kind` (dotted for nested tables), `kind` included, from
/// the parameter structs themselves.
#[must_use]
pub fn controller_keys(kind: ControllerKind) -> Vec<String> {
    let value = match ControllerConfig::default_for(kind) {
        ControllerConfig::None(p) => toml::Value::try_from(p),
        ControllerConfig::PaperFuzzy(p) => toml::Value::try_from(p),
        ControllerConfig::BangBang(p) => toml::Value::try_from(p),
        ControllerConfig::Pi(p) => toml::Value::try_from(p),
        ControllerConfig::Bosch(p) => toml::Value::try_from(p),
        ControllerConfig::Oracle(p) => toml::Value::try_from(p),
        ControllerConfig::FuzzyTuned(p) => toml::Value::try_from(p),
    };
    let mut keys = vec!["kind".to_owned()];
    if let Ok(toml::Value::Table(t)) = value {
        for (k, v) in t {
            match v {
                toml::Value::Table(inner) => {
                    keys.extend(inner.keys().map(|ik| format!("{k}.{ik}")));
                }
                _ => keys.push(k),
            }
        }
    }
    // Optional fields are not serialized when unset.
    if matches!(
        kind,
        ControllerKind::PaperFuzzy | ControllerKind::FuzzyTuned
    ) {
        keys.push("road_fis".to_owned());
        keys.push("pressure_fis".to_owned());
    }
    keys.sort();
    keys
}

/// Reads the section into a validated controller plan (its `.fis` files loaded once). `None`
/// when something was wrong (reported into `p`).
pub(crate) fn config(
    p: &mut Problems<'_>,
    warnings: &mut Problems<'_>,
    raw: Option<&Sp<Table>>,
    ctx: &BenchContext<'_>,
) -> Option<ControllerPlan> {
    let Some(table) = raw else {
        // No `[controller]`: the paper's controller (documented in the README).
        let c = default_config(
            ControllerKind::PaperFuzzy,
            ctx.model,
            ctx.control_period_s,
            ctx.wheel_notches,
        );
        return plan(p, c, None, ctx);
    };
    let kind = read_kind(p, table)?;
    let mut rest = toml::Table::new();
    let mut spans: BTreeMap<String, (Range<usize>, Range<usize>)> = BTreeMap::new();
    for (k, v) in table.get_ref() {
        if k.get_ref() != "kind" {
            rest.insert(k.get_ref().clone(), v.get_ref().clone());
            spans.insert(k.get_ref().clone(), (k.span(), v.span()));
        }
    }
    if matches!(kind, ControllerKind::None | ControllerKind::Oracle)
        && let Some((key_span, _)) = spans.get("estimator")
    {
        p.at(
            Some(key_span.clone()),
            format!(
                "controller kind `{}` has no estimator ({}): remove `[controller.estimator]`",
                kind.name(),
                if kind == ControllerKind::None {
                    "the demand passes through"
                } else {
                    "it is given the true speed and surface"
                }
            ),
        );
        return None;
    }
    // Schema version 1 wrote the paper controller's estimator keys flat.
    if kind == ControllerKind::PaperFuzzy {
        let mut ok = true;
        for key in ESTIMATOR_KEYS {
            let Some(v) = rest.remove(key) else { continue };
            let key_span = spans.get(key).map(|s| s.0.clone());
            if ctx.schema_version >= 2 {
                p.at(
                    key_span,
                    format!(
                        "`controller.{key}` moved to `[controller.estimator]` in schema_version 2: \
                         write `{key} = …` under `[controller.estimator]`"
                    ),
                );
                ok = false;
                continue;
            }
            let est = rest
                .entry("estimator")
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            match est {
                toml::Value::Table(t) if !t.contains_key(key) => {
                    t.insert(key.to_owned(), v);
                    warnings.at(
                        key_span,
                        format!(
                            "`controller.{key}` is a schema_version 1 key: read as \
                             `controller.estimator.{key}` (set schema_version = 2 and move it \
                             under `[controller.estimator]`)"
                        ),
                    );
                }
                _ => {
                    p.at(
                        key_span,
                        format!(
                            "`controller.{key}` is given twice: flat and under `[controller.estimator]`"
                        ),
                    );
                    ok = false;
                }
            }
        }
        if !ok {
            return None;
        }
    }
    let mut config = de(p, kind, &rest, &spans, ctx)?;
    let given_notches = rest
        .get("estimator")
        .and_then(toml::Value::as_table)
        .is_some_and(|t| t.contains_key("wheel_notches"));
    if !given_notches && let Some(e) = config.estimator_mut() {
        e.wheel_notches = ctx.wheel_notches;
    }
    config.set_bench(ctx.model, ctx.control_period_s);
    if let ControllerConfig::PaperFuzzy(x) | ControllerConfig::FuzzyTuned(x) = &mut config {
        x.road_fis = x.road_fis.take().map(|f| ctx.base_dir.join(f));
        x.pressure_fis = x.pressure_fis.take().map(|f| ctx.base_dir.join(f));
    }
    plan(p, config, Some((table, &spans)), ctx)
}

fn read_kind(p: &mut Problems<'_>, table: &Sp<Table>) -> Option<ControllerKind> {
    let Some((_, v)) = table.get_ref().iter().find(|(k, _)| k.get_ref() == "kind") else {
        p.at(sp(table), "[controller]: missing `kind`");
        return None;
    };
    let Some(name) = v.get_ref().as_str() else {
        p.at(
            sp(v),
            format!(
                "`controller.kind` must be a string, not {}",
                v.get_ref().type_str()
            ),
        );
        return None;
    };
    match ControllerKind::from_name(name) {
        Some(k) => Some(k),
        None => {
            let names: Vec<&str> = ControllerKind::ALL_WITH_TUNED
                .iter()
                .map(|k| k.name())
                .collect();
            p.at(
                sp(v),
                format!(
                    "unknown controller `{name}` (expected one of {})",
                    names.join(", ")
                ),
            );
            None
        }
    }
}

type Spans = BTreeMap<String, (Range<usize>, Range<usize>)>;

/// Deserializes a `[controller]` table (without `kind`) into `kind`'s parameters.
fn config_of(
    kind: ControllerKind,
    table: toml::Table,
) -> Result<ControllerConfig, toml::de::Error> {
    let v = toml::Value::Table(table);
    Ok(match kind {
        ControllerKind::None => ControllerConfig::None(v.try_into::<PassThroughParams>()?),
        ControllerKind::PaperFuzzy => ControllerConfig::PaperFuzzy(v.try_into()?),
        ControllerKind::BangBang => ControllerConfig::BangBang(v.try_into::<BangBangParams>()?),
        ControllerKind::Pi => ControllerConfig::Pi(v.try_into::<PiParams>()?),
        ControllerKind::Bosch => ControllerConfig::Bosch(v.try_into::<BoschParams>()?),
        ControllerKind::Oracle => ControllerConfig::Oracle(v.try_into::<OracleParams>()?),
        ControllerKind::FuzzyTuned => ControllerConfig::FuzzyTuned(v.try_into()?),
    })
}

fn message(e: &toml::de::Error) -> String {
    e.message().trim().replace('\n', " ")
}

/// Deserializes `rest` into `T`; on failure finds the key (or the nested key) that fails on its
/// own and reports the error there.
fn de(
    p: &mut Problems<'_>,
    kind: ControllerKind,
    rest: &toml::Table,
    spans: &Spans,
    ctx: &BenchContext<'_>,
) -> Option<ControllerConfig> {
    let whole = config_of(kind, rest.clone());
    let err = match whole {
        Ok(v) => return Some(v),
        Err(e) => e,
    };
    let mut found = false;
    for (k, v) in rest {
        let single = toml::Table::from_iter([(k.clone(), v.clone())]);
        let Err(e) = config_of(kind, single) else {
            continue;
        };
        let (key_span, value_span) = spans.get(k).cloned().unwrap_or_default();
        if let toml::Value::Table(inner) = v {
            // A nested table: find the key inside it.
            for (ik, iv) in inner {
                let nested = toml::Table::from_iter([(
                    k.clone(),
                    toml::Value::Table(toml::Table::from_iter([(ik.clone(), iv.clone())])),
                )]);
                if let Err(ie) = config_of(kind, nested) {
                    let span =
                        find_key(ctx.text, value_span.clone(), ik).or(Some(key_span.clone()));
                    p.at(span, format!("`controller.{k}.{ik}`: {}", message(&ie)));
                    found = true;
                }
            }
            if found {
                continue;
            }
        }
        let span = if message(&e).starts_with("unknown field") {
            key_span
        } else {
            value_span
        };
        p.at(Some(span), format!("`controller.{k}`: {}", message(&e)));
        found = true;
    }
    if !found {
        p.at(None, format!("[controller]: {}", message(&err)));
    }
    None
}

/// The span of `key = …` in the table whose value starts at `within` (an inline table, or a
/// `[header]` table whose keys follow on the next lines up to the next header), if found.
fn find_key(text: &str, within: Range<usize>, key: &str) -> Option<Range<usize>> {
    let start = text[..within.start.min(text.len())]
        .rfind('\n')
        .map_or(0, |i| i + 1);
    let mut offset = start;
    for (i, line) in text.get(start..)?.split_inclusive('\n').enumerate() {
        let trimmed = line.trim_start();
        let lead = line.len() - trimmed.len();
        if i > 0 && trimmed.starts_with('[') {
            break;
        }
        // Inline tables (`estimator = { forgetting = 0.9 }`) have the key mid-line.
        let mut from = 0;
        while let Some(pos) = trimmed[from..].find(key) {
            let at = from + pos;
            let before = trimmed[..at].chars().next_back();
            let after = trimmed[at + key.len()..].trim_start();
            if before.is_none_or(|c| c == '{' || c == ',' || c.is_whitespace())
                && after.starts_with('=')
            {
                return Some(offset + lead + at..offset + lead + at + key.len());
            }
            from = at + key.len();
        }
        offset += line.len();
    }
    None
}

/// Validates the configuration and loads its `.fis` files, mapping errors back to the keys.
fn plan(
    p: &mut Problems<'_>,
    config: ControllerConfig,
    table: Option<(&Sp<Table>, &Spans)>,
    ctx: &BenchContext<'_>,
) -> Option<ControllerPlan> {
    let road_path = match &config {
        ControllerConfig::PaperFuzzy(x) | ControllerConfig::FuzzyTuned(x) => x.road_fis.clone(),
        _ => None,
    };
    match ControllerPlan::new(config) {
        Ok(plan) => Some(plan),
        Err(e) => {
            let Some((table, spans)) = table else {
                p.at(None, format!("controller: {e}"));
                return None;
            };
            match &e {
                ControlError::InvalidParam {
                    field,
                    value,
                    reason,
                    ..
                } => {
                    // Every key that is out of range on its own, so that all are named at once;
                    // when none is, the error is between keys (min above max): name that one.
                    let mut alone = alone_invalid(table, ctx);
                    if alone.is_empty() {
                        alone.push((field, *value, reason));
                    }
                    for (field, value, reason) in alone {
                        report_invalid(p, field, value, reason, table, spans, ctx);
                    }
                }
                ControlError::FisLoad { path, .. } | ControlError::FisShape { path, .. } => {
                    let key = if road_path.as_deref() == Some(path.as_path()) {
                        "road_fis"
                    } else {
                        "pressure_fis"
                    };
                    let span = spans.get(key).map(|s| s.1.clone()).or_else(|| sp(table));
                    p.at(span, format!("`controller.{key}`: {e}"));
                }
                _ => p.at(sp(table), format!("controller: {e}")),
            }
            None
        }
    }
}

/// The `InvalidParam` errors of each `[controller]` key (and `[controller.estimator]` key) set
/// alone on the kind's defaults.
fn alone_invalid(
    table: &Sp<Table>,
    ctx: &BenchContext<'_>,
) -> Vec<(&'static str, f64, &'static str)> {
    let Some(kind) = table
        .get_ref()
        .iter()
        .find(|(k, _)| k.get_ref() == "kind")
        .and_then(|(_, v)| v.get_ref().as_str())
        .and_then(ControllerKind::from_name)
    else {
        return Vec::new();
    };
    // (the key set alone, the table holding it)
    let mut singles: Vec<(String, toml::Table)> = Vec::new();
    for (k, v) in table.get_ref() {
        match (k.get_ref().as_str(), v.get_ref()) {
            ("kind", _) => {}
            ("estimator", toml::Value::Table(inner)) => {
                for (ik, iv) in inner {
                    let est = toml::Table::from_iter([(ik.clone(), iv.clone())]);
                    singles.push((
                        ik.clone(),
                        toml::Table::from_iter([("estimator".to_owned(), toml::Value::Table(est))]),
                    ));
                }
            }
            (key, value) => {
                let key = if ctx.schema_version < 2 && ESTIMATOR_KEYS.contains(&key) {
                    // Version 1 wrote these flat.
                    singles.push((
                        key.to_owned(),
                        toml::Table::from_iter([(
                            "estimator".to_owned(),
                            toml::Value::Table(toml::Table::from_iter([(
                                key.to_owned(),
                                value.clone(),
                            )])),
                        )]),
                    ));
                    continue;
                } else {
                    key
                };
                singles.push((
                    key.to_owned(),
                    toml::Table::from_iter([(key.to_owned(), value.clone())]),
                ));
            }
        }
    }
    let mut out: Vec<(&'static str, f64, &'static str)> = Vec::new();
    for (key, single) in singles {
        let Ok(mut config) = config_of(kind, single) else {
            continue;
        };
        config.set_bench(ctx.model, ctx.control_period_s);
        if let Err(ControlError::InvalidParam {
            field,
            value,
            reason,
            ..
        }) = config.validate()
            && file_key(field) == key
            && !out.iter().any(|(f, _, _)| *f == field)
        {
            out.push((field, value, reason));
        }
    }
    out
}

/// The file's key of a parameter field (`kp_pa` is written `kp_bar`).
fn file_key(field: &str) -> &str {
    RENAMED_FIELDS
        .iter()
        .find(|(f, _, _)| *f == field)
        .map_or(field, |(_, k, _)| k)
}

/// Reports one out-of-range parameter at its key, in the file's units.
fn report_invalid(
    p: &mut Problems<'_>,
    field: &str,
    value: f64,
    reason: &str,
    table: &Sp<Table>,
    spans: &Spans,
    ctx: &BenchContext<'_>,
) {
    let (key, scale) = RENAMED_FIELDS
        .iter()
        .find(|(f, _, _)| *f == field)
        .map_or((field, 1.0), |(_, k, s)| (*k, *s));
    let (name, span) = if let Some((_, v)) = spans.get(key) {
        (format!("controller.{key}"), Some(v.clone()))
    } else if let Some((_, v)) = spans.get("estimator") {
        (
            format!("controller.estimator.{key}"),
            find_key(ctx.text, v.clone(), key).or(Some(v.clone())),
        )
    } else {
        (format!("controller.{key}"), sp(table))
    };
    p.at(
        span,
        format!(
            "`{name}` = {} is out of range: {reason}",
            crate::fmt_num(value * scale)
        ),
    );
}
