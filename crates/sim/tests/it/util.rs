//! Helpers shared by the tests.

use std::path::{Path, PathBuf};

use absbench_sim::metrics::{self, Summary};
use absbench_sim::{Scenario, ScenarioError, Trace};

/// The repository root.
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Parses scenario text as if read from `test.toml` in a temporary folder.
pub fn parse(text: &str) -> Result<Scenario, ScenarioError> {
    Scenario::parse(text, Path::new("test.toml"))
}

/// A minimal-form scenario on one road with one controller.
pub fn minimal(road: &str, kind: &str, speed_mps: f64, duration_s: f64) -> String {
    format!(
        "name = \"t\"\ninitial_speed_mps = {speed_mps:?}\nduration_s = {duration_s:?}\n\
         [controller]\nkind = \"{kind}\"\n[[surface]]\nfrom_s = 0.0\nroad = \"{road}\"\n"
    )
}

/// Runs a scenario and summarises it.
pub fn run(s: &Scenario) -> (Trace, Summary) {
    let out = absbench_sim::run(s).unwrap_or_else(|e| panic!("run failed: {e}"));
    let summary = metrics::summarize(
        &out.trace,
        &s.metrics_config(),
        &s.name,
        s.controller_kind().name(),
    );
    (out.trace, summary)
}

/// The problems of a failed parse as "line: message" strings.
pub fn problems(e: &ScenarioError) -> Vec<(usize, String)> {
    e.problems()
        .iter()
        .map(|p| (p.line, p.msg.clone()))
        .collect()
}
