//! A scenario text checked as the CLI checks it: its problems (`Scenario::parse`, then
//! `RunPlan::new`, then the bench-range check of the runner), then its warnings. Before the parse,
//! the keys that name files (`road_fis`, `pressure_fis`, a surface's `csv`) must be plain file
//! names: they are read from DATA/scenarios/ and nowhere else.

use std::path::Path;

use absbench_sim::{RunPlan, Scenario};

use crate::TestRunner;
use crate::error::ProblemOut;
use crate::live::RunMode;
use crate::util::is_safe_name;

/// A checked text.
pub struct Checked {
    /// Errors, then warnings.
    pub problems: Vec<ProblemOut>,
    /// The scenario and its plan, when there is no error.
    pub ready: Option<(Scenario, RunPlan)>,
}

impl Checked {
    /// Whether there is no error.
    #[must_use]
    pub fn ok(&self) -> bool {
        self.problems.iter().all(|p| p.severity != "error")
    }
}

/// The line (1-based) of the first `key =` at or after line `from`, 0 if none.
fn line_of(text: &str, key: &str, from: usize) -> usize {
    text.lines()
        .enumerate()
        .skip(from.saturating_sub(1))
        .find(|(_, l)| {
            let l = l.trim_start();
            l.strip_prefix(key)
                .is_some_and(|r| r.trim_start().starts_with('='))
        })
        .map_or(0, |(i, _)| i + 1)
}

/// The file-naming keys that are not plain names (line, message).
#[must_use]
pub fn file_references(text: &str) -> Vec<ProblemOut> {
    let Ok(table) = toml::from_str::<toml::Table>(text) else {
        // Not TOML: the parse says where.
        return Vec::new();
    };
    let mut out = Vec::new();
    let mut check = |key: &str, v: &toml::Value| {
        if let Some(s) = v.as_str()
            && !is_safe_name(s)
        {
            let shown: String = s.chars().take(100).collect();
            out.push(ProblemOut::error(
                line_of(text, key, 1),
                0,
                format!(
                    "{key} = \"{shown}\": the console reads only files in its data folder's scenarios/ folder: give a plain file name (letters, digits, `_`, `.`, `-`)"
                ),
            ));
        }
    };
    if let Some(c) = table.get("controller").and_then(toml::Value::as_table) {
        for key in ["road_fis", "pressure_fis"] {
            if let Some(v) = c.get(key) {
                check(key, v);
            }
        }
    }
    if let Some(list) = table.get("surface").and_then(toml::Value::as_array) {
        for s in list {
            if let Some(v) = s.as_table().and_then(|t| t.get("csv")) {
                check("csv", v);
            }
        }
    }
    out
}

/// The named files (plain names already) that resolve outside `dir`: a symbolic link in
/// DATA/scenarios/ pointing elsewhere is refused, never read (its parse error would show a line
/// of the file it points to).
fn linked_out(text: &str, dir: &Path) -> Vec<ProblemOut> {
    let Ok(table) = toml::from_str::<toml::Table>(text) else {
        return Vec::new();
    };
    let mut named: Vec<(&str, String)> = Vec::new();
    if let Some(c) = table.get("controller").and_then(toml::Value::as_table) {
        for key in ["road_fis", "pressure_fis"] {
            if let Some(v) = c.get(key).and_then(toml::Value::as_str) {
                named.push((key, v.to_owned()));
            }
        }
    }
    if let Some(list) = table.get("surface").and_then(toml::Value::as_array) {
        for s in list {
            if let Some(v) = s
                .as_table()
                .and_then(|t| t.get("csv"))
                .and_then(toml::Value::as_str)
            {
                named.push(("csv", v.to_owned()));
            }
        }
    }
    let base = dir.canonicalize().ok();
    named
        .into_iter()
        .filter(|(_, name)| {
            let p = dir.join(name);
            // Missing: the parse says so. Present: it must resolve inside the folder.
            p.symlink_metadata().is_ok()
                && !matches!((&base, p.canonicalize()), (Some(b), Ok(r)) if r.starts_with(b))
        })
        .map(|(key, name)| {
            ProblemOut::error(
                line_of(text, key, 1),
                0,
                format!(
                    "{key} = \"{name}\": this file of the scenarios/ folder points outside the data folder: refused"
                ),
            )
        })
        .collect()
}

/// Checks `text` as a scenario read from `path` (a file under DATA/scenarios/).
pub fn check_text(text: &str, path: &Path, runner: &dyn TestRunner, mode: RunMode) -> Checked {
    let mut refs = file_references(text);
    if refs.is_empty() {
        refs = linked_out(text, path.parent().unwrap_or(Path::new(".")));
    }
    if !refs.is_empty() {
        return Checked {
            problems: refs,
            ready: None,
        };
    }
    let scenario = match Scenario::parse(text, path) {
        Ok(s) => s,
        Err(e) => {
            let mut problems: Vec<ProblemOut> = e
                .problems()
                .iter()
                .map(|p| ProblemOut::error(p.line, p.col, p.msg.clone()))
                .collect();
            if problems.is_empty() {
                problems.push(ProblemOut::error(0, 0, e.to_string()));
            }
            return Checked {
                problems,
                ready: None,
            };
        }
    };
    let mut problems = Vec::new();
    let plan = match RunPlan::new(&scenario) {
        Ok(p) => Some(p),
        Err(e) => {
            problems.push(ProblemOut::error(0, 0, format!("building the test: {e}")));
            None
        }
    };
    if let Some(p) = &plan
        && let Err(e) = runner.check(p, mode)
    {
        problems.push(ProblemOut::error(0, 0, e));
    }
    let ok = problems.is_empty();
    problems.extend(scenario.warnings.iter().map(|w| ProblemOut {
        line: w.line,
        col: w.col,
        message: w.msg.clone(),
        severity: "warning",
    }));
    Checked {
        problems,
        ready: match (ok, plan) {
            (true, Some(p)) => Some((scenario, p)),
            _ => None,
        },
    }
}

/// The scenario of `text` when it parses and plans (file references checked first), whatever
/// the bench says: what makes an embedded scenario an example.
#[must_use]
pub fn runnable(text: &str, path: &Path) -> Option<Scenario> {
    if !file_references(text).is_empty() {
        return None;
    }
    let s = Scenario::parse(text, path).ok()?;
    RunPlan::new(&s).ok().map(|_| s)
}

/// Whether `text` parses as a scenario (file references checked first), whatever the bench says.
#[must_use]
pub fn parses(text: &str, path: &Path) -> bool {
    file_references(text).is_empty() && Scenario::parse(text, path).is_ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_keys_must_be_plain_names() {
        let text = "name = \"x\"\n[controller]\nkind = \"paper-fuzzy\"\nroad_fis = \"../../etc/passwd\"\n\
                    [[surface]]\nfrom_s = 0.0\ncsv = \"/etc/shadow\"\n[[surface]]\nfrom_s = 1.0\ncsv = \"mine.csv\"\n";
        let p = file_references(text);
        assert_eq!(p.len(), 2, "{p:?}");
        assert_eq!(p[0].line, 4);
        assert!(p[0].message.contains("road_fis"), "{}", p[0].message);
        assert_eq!(p[1].line, 7);
        assert!(file_references("[controller]\nroad_fis = \"road.fis\"\n").is_empty());
    }
}
