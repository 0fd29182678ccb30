//! Every shipped scenario parses, validates and runs.

use std::path::PathBuf;

use absbench_sim::Scenario;

use crate::util::repo_root;

fn shipped() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for dir in ["scenarios/examples", "scenarios/paper", "scenarios/curve"] {
        let d = repo_root().join(dir);
        for e in std::fs::read_dir(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display())) {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

#[test]
fn every_shipped_scenario_parses_and_runs_briefly() {
    let files = shipped();
    assert!(files.len() >= 16, "{} scenarios", files.len());
    for f in files {
        let mut s = Scenario::from_path(&f).unwrap_or_else(|e| panic!("{e}"));
        s.duration_s = s.duration_s.min(0.3);
        let out = absbench_sim::run(&s).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        assert!(out.trace.len() > 10, "{}", f.display());
    }
}

#[test]
fn the_paper_scenarios_start_at_27_2_mps() {
    let dir = repo_root().join("scenarios/paper");
    let mut n = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let s = Scenario::from_path(&p).unwrap();
            assert_eq!(s.initial_speed_mps, 27.2, "{}", p.display());
            n += 1;
        }
    }
    assert_eq!(n, 4);
}
