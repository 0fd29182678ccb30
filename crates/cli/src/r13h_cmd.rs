//! `absbench r13h`: the UN ECE R13-H Annex 6 ABS tests on the bench, per controller, with a
//! pass/fail verdict per test beside its limit (`r13h.json`, `report.md`, `report.html`).
//!
//! Exit codes: 0 when the suite ran, whatever the verdicts (a verdict is a result, not an error);
//! 1 with `--strict` when a required test failed; 2 for bad input (a suite file, a name, a µ pair
//! that does not qualify); 130 / 143 interrupted by SIGINT / SIGTERM.

mod figures;
mod markdown;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use absbench_control::ControllerKind;
use absbench_plant::Road;
use absbench_r13h::{Suite, Verdict};
use anyhow::bail;
use clap::Args;

use crate::signals;
use crate::sim_cmd::{parse_kind, prepare_out, say};

/// `absbench r13h`.
#[derive(Debug, Args)]
pub struct R13hArgs {
    /// The suite file (TOML; default: the regulation's figures, as in scenarios/r13h/r13h.toml).
    #[arg(long)]
    pub suite: Option<PathBuf>,
    /// Controllers, comma-separated (default: the suite's: paper-fuzzy,pi,bosch,oracle,none).
    #[arg(long, value_delimiter = ',')]
    pub controllers: Vec<String>,
    /// Surfaces for the utilisation of adhesion and the lock tests, comma-separated (default: the
    /// suite's: dry-asphalt,wet-asphalt,snow,ice).
    #[arg(long, value_delimiter = ',')]
    pub surfaces: Vec<String>,
    /// Output folder.
    #[arg(long, default_value = "out/r13h")]
    pub out: PathBuf,
    /// Exit with code 1 when a required test of any controller fails.
    #[arg(long)]
    pub strict: bool,
    /// Write into an output folder that absbench did not write (its files may be overwritten).
    #[arg(long)]
    pub force: bool,
}

fn parse_road(name: &str) -> anyhow::Result<Road> {
    Road::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = Road::ALL.iter().map(Road::name).collect();
        anyhow::anyhow!(
            "--surfaces: unknown surface `{name}` (expected one of {})",
            names.join(", ")
        )
    })
}

/// Runs `absbench r13h`.
pub fn run(a: &R13hArgs) -> anyhow::Result<ExitCode> {
    let mut suite = match &a.suite {
        Some(p) => Suite::from_path(p)?,
        None => Suite::defaults()?,
    };
    if !a.controllers.is_empty() {
        let mut kinds: Vec<ControllerKind> = Vec::new();
        for n in &a.controllers {
            let k = parse_kind(n).map_err(|e| anyhow::anyhow!("--controllers: {e}"))?;
            if !kinds.contains(&k) {
                kinds.push(k);
            }
        }
        suite.controllers = kinds;
    }
    if !a.surfaces.is_empty() {
        let mut roads: Vec<Road> = Vec::new();
        for n in &a.surfaces {
            let r = parse_road(n)?;
            if !roads.contains(&r) {
                roads.push(r);
            }
        }
        suite.surfaces = roads;
    }
    if suite.controllers.is_empty() || suite.surfaces.is_empty() {
        bail!("give at least one controller and one surface");
    }
    let dir = prepare_out(&a.out, "r13h", a.force)?;
    let report = match absbench_r13h::run_suite(&suite, Some(signals::stop_flag())) {
        Ok(r) => r,
        Err(absbench_r13h::R13hError::Interrupted) => {
            eprintln!("interrupted: no verdicts written");
            return Ok(ExitCode::from(signals::exit_code().unwrap_or(130)));
        }
        Err(e) => return Err(e.into()),
    };
    let json = serde_json::to_string_pretty(&report)? + "\n";
    dir.write_atomic(Path::new("r13h.json"), json.as_bytes())?;
    let figs = figures::all(&dir, &report)?;
    let md = markdown::report(&suite, &report, &figs);
    dir.write_atomic(Path::new("report.md"), md.as_bytes())?;
    let svgs: Vec<(String, PathBuf)> = figs
        .iter()
        .map(|f| (f.name.clone(), f.svg.clone()))
        .collect();
    let html = crate::sim_cmd::report::html_page("absbench: R13-H Annex 6", &md, &svgs);
    dir.write_atomic(Path::new("report.html"), html.as_bytes())?;
    say(&markdown::text(&report));
    say(&format!(
        "wrote {}, {} and {}\n",
        a.out.join("r13h.json").display(),
        a.out.join("report.md").display(),
        a.out.join("report.html").display()
    ));
    if let Some(code) = signals::exit_code() {
        return Ok(ExitCode::from(code));
    }
    if a.strict
        && report
            .controllers
            .iter()
            .any(|c| c.verdict != Verdict::Pass)
    {
        eprintln!("--strict: a required test failed");
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}
