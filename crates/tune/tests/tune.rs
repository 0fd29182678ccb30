//! The tuner: the parameterisation keeps every constraint, bad specs name their line, a tiny
//! problem tunes deterministically.

use std::path::Path;

use absbench_control::shipped;
use absbench_fuzzy::{Fis, MembershipFn};
use absbench_tune::param::{Parameterisation, System, find_var};
use absbench_tune::{TuneError, TuneSpec, tune};
use proptest::prelude::*;

fn paper() -> (Fis, Fis) {
    (
        Fis::parse(shipped::ROAD_TYPE_FIS).unwrap(),
        Fis::parse(shipped::PRESSURE_FIS).unwrap(),
    )
}

fn every_var(road: &Fis, pressure: &Fis) -> Vec<absbench_tune::VarRef> {
    absbench_tune::param::var_names(road, pressure)
        .iter()
        .map(|n| find_var(road, pressure, n).unwrap())
        .collect()
}

fn check_valid(fis: &Fis) {
    for v in fis.inputs().iter().chain(fis.outputs()) {
        let [lo, hi] = v.range;
        for t in &v.terms {
            let p = t.mf.params();
            assert!(
                matches!(
                    t.mf,
                    MembershipFn::Trimf { .. } | MembershipFn::Trapmf { .. }
                ),
                "{}",
                t.name
            );
            for w in p.windows(2) {
                assert!(w[0] <= w[1], "{}.{} not ordered: {p:?}", v.name, t.name);
            }
            for x in &p {
                assert!(
                    x.is_finite() && *x >= lo && *x <= hi,
                    "{}.{} outside [{lo}, {hi}]: {p:?}",
                    v.name,
                    t.name
                );
            }
        }
    }
}

#[test]
fn zero_is_the_paper() {
    let (road, pressure) = paper();
    let space = Parameterisation::new(
        road.clone(),
        pressure.clone(),
        &every_var(&road, &pressure),
        0.3,
    );
    // 4+3+3+4 + 4+3+4 + 3·4 (road) + 4+3+3+3+4 + 4+3+4 + 3+3+3+3+4 (pressure)
    assert_eq!(space.dim(), 37 + 44);
    let (r, p) = space.decode(&vec![0.0; space.dim()]).unwrap();
    assert_eq!(r.parts(), road.parts());
    assert_eq!(p.parts(), pressure.parts());
    let space = space.with_rules(&[System::Pressure]);
    assert_eq!(space.dim(), 81 + 9);
    let (_, p) = space.decode(&vec![0.0; space.dim()]).unwrap();
    assert_eq!(p.parts(), pressure.parts());
    // A large move of the first rule's coordinate picks the last (or first) output term.
    let mut u = vec![0.0; space.dim()];
    u[81] = 10.0;
    assert_eq!(space.rule_consequents(&u)[0], (System::Pressure, 0, 0, 5));
    u[81] = -10.0;
    assert_eq!(space.rule_consequents(&u)[0], (System::Pressure, 0, 0, 1));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    /// Whatever the optimiser proposes (huge, tiny, non-finite), every term stays ordered and
    /// inside its variable's range, and the systems validate.
    #[test]
    fn every_candidate_is_valid(
        u in prop::collection::vec(
            prop_oneof![
                -5.0f64..5.0,
                prop::num::f64::ANY,
                Just(f64::NAN),
                Just(f64::INFINITY),
                Just(-1e300),
            ],
            81,
        ),
        spread in 0.01f64..1.0,
    ) {
        let (road, pressure) = paper();
        let space = Parameterisation::new(road.clone(), pressure.clone(), &every_var(&road, &pressure), spread);
        let (r, p) = space.decode(&u).unwrap();
        check_valid(&r);
        check_valid(&p);
        // The structure is kept: same rules, same term names.
        prop_assert_eq!(r.rules(), road.rules());
        prop_assert_eq!(p.rules(), pressure.rules());
        // With the rule consequents: each names one of its output's terms; antecedents kept.
        let with_rules = space.clone().with_rules(&[System::Road, System::Pressure]);
        prop_assert_eq!(with_rules.dim(), 81 + 18);
        let mut v = u.clone();
        v.extend(u.iter().take(18).map(|x| x * 3.0));
        let (r2, p2) = with_rules.decode(&v).unwrap();
        check_valid(&r2);
        check_valid(&p2);
        for (fis, base) in [(&r2, &road), (&p2, &pressure)] {
            let n = fis.outputs()[0].terms.len() as i32;
            for (a, b) in fis.rules().iter().zip(base.rules()) {
                prop_assert_eq!(&a.antecedents, &b.antecedents);
                prop_assert!((1..=n).contains(&a.consequents[0]));
            }
        }
        for ((_, _, y), [lo, hi]) in space.term_params(&u).iter().zip(space.term_ranges()) {
            prop_assert!(y.windows(2).all(|w| w[0] <= w[1]));
            prop_assert!(y.iter().all(|x| *x >= lo && *x <= hi));
        }
    }
}

/// Writes a spec into `dir` (scenarios referenced from the repo) and reads it.
fn spec_in(dir: &Path, text: &str) -> Result<TuneSpec, TuneError> {
    let p = dir.join("spec.toml");
    std::fs::write(&p, text).unwrap();
    TuneSpec::from_path(&p)
}

const SHORT: &str = r#"schema_version = 2
name = "tiny"
initial_speed_mps = 12.0
duration_s = 1.5
seed = 3

[controller]
kind = "paper-fuzzy"

[[surface]]
from_s = 0.0
road = "wet-asphalt"
"#;

fn tiny_dir() -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("short.toml"), SHORT).unwrap();
    d
}

fn expect_spec_err(text: &str, line: usize, needle: &str) {
    let d = tiny_dir();
    let e = spec_in(d.path(), text).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains(&format!("spec.toml:{line}:")), "{msg}");
    assert!(msg.contains(needle), "{msg}");
}

#[test]
fn bad_specs_name_the_line() {
    let ok = "train = [\"short.toml\"]\ntest = [\"short.toml\"]\n";
    let d = tiny_dir();
    spec_in(d.path(), ok).unwrap();
    expect_spec_err("train = [\"short.toml\"]\n", 1, "missing `test`");
    expect_spec_err(&format!("{ok}colour = 1\n"), 3, "unknown field `colour`");
    expect_spec_err(
        &format!("{ok}tune = [\"road.road\", \"pressure.torque\"]\n"),
        3,
        "no variable `pressure.torque`",
    );
    expect_spec_err(
        &format!("{ok}tune = [\"road.road\", \"road.road\"]\n"),
        3,
        "given twice",
    );
    expect_spec_err(&format!("{ok}spread = 1.5\n"), 3, "`spread` = 1.5");
    expect_spec_err(
        &format!("{ok}rules = [\"pressure\", \"brake\"]\n"),
        3,
        "no system `brake`",
    );
    expect_spec_err(&format!("{ok}seed = -1\n"), 3, "`seed` = -1");
    expect_spec_err(
        &format!("{ok}[optimiser]\ngenerations = 0\n"),
        4,
        "`optimiser.generations` = 0",
    );
    expect_spec_err(
        &format!("{ok}[optimiser]\npopulation = 2\n"),
        4,
        "`optimiser.population` = 2",
    );
    expect_spec_err(
        &format!("{ok}[optimiser]\ninitial_step = \"big\"\n"),
        4,
        "invalid type",
    );
    expect_spec_err(
        &format!("{ok}[weights]\nepsilon = -1.0\n"),
        3,
        "`weights.epsilon` = -1",
    );
    expect_spec_err(
        "train = []\ntest = [\"short.toml\"]\n",
        1,
        "`train` is empty",
    );
    expect_spec_err(&format!("{ok}pressure_fis = \"nope.fis\"\n"), 3, "nope.fis");
    // A scenario that is missing, or that uses another controller: the entry's line.
    expect_spec_err(
        "train = [\"short.toml\"]\ntest = [\n  \"short.toml\",\n  \"missing.toml\",\n]\n",
        4,
        "missing.toml",
    );
    let d = tiny_dir();
    std::fs::write(d.path().join("pi.toml"), SHORT.replace("paper-fuzzy", "pi")).unwrap();
    let e = spec_in(d.path(), "train = [\"pi.toml\"]\ntest = [\"short.toml\"]\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("spec.toml:1:") && e.contains("controller kind `pi`"),
        "{e}"
    );
}

fn tiny_spec(seed: u64) -> TuneSpec {
    let d = tiny_dir();
    let text = format!(
        "seed = {seed}\ntrain = [\"short.toml\"]\ntest = [\"short.toml\"]\ntune = [\"road.road\"]\n\
         [optimiser]\ngenerations = 2\npopulation = 4\n"
    );
    let s = spec_in(d.path(), &text).unwrap();
    // The scenarios are read into the spec: the folder may go.
    drop(d);
    s
}

#[test]
fn same_seed_same_result() {
    let a = tune(&tiny_spec(11), &mut |_| true).unwrap();
    let b = tune(&tiny_spec(11), &mut |_| true).unwrap();
    assert_eq!(a.history, b.history);
    assert_eq!(a.best_point, b.best_point);
    assert_eq!(a.road.to_fis_string(), b.road.to_fis_string());
    assert_eq!(a.test, b.test);
    assert_eq!(a.history.len(), 2);
    assert_eq!(a.dim, 12);
    // The result is never worse than the start on the training set.
    assert!(a.best_cost <= a.start_cost);
    assert!((a.train.tuned_cost - a.best_cost).abs() < 1e-12);
    let c = tune(&tiny_spec(12), &mut |_| true).unwrap();
    assert_ne!(a.history, c.history, "another seed draws other candidates");
    // A caller can stop after any generation and still gets the best so far.
    let d = tune(&tiny_spec(11), &mut |_| false).unwrap();
    assert_eq!(d.history.len(), 1);
    assert_eq!(d.history[0], a.history[0]);
    assert_eq!(d.termination, "stopped by the caller");
}

#[test]
fn shipped_tuned_files_round_trip_and_keep_the_papers_structure() {
    let (road, pressure) = paper();
    for (text, base) in [
        (shipped::TUNED_ROAD_TYPE_FIS, &road),
        (shipped::TUNED_PRESSURE_FIS, &pressure),
    ] {
        let fis = Fis::parse(text).unwrap();
        let back = Fis::parse(&fis.to_fis_string()).unwrap();
        assert_eq!(back.parts(), fis.parts());
        assert_eq!(fis.rules(), base.rules());
        for (a, b) in fis
            .inputs()
            .iter()
            .chain(fis.outputs())
            .zip(base.inputs().iter().chain(base.outputs()))
        {
            assert_eq!(a.name, b.name);
            assert_eq!(a.range, b.range);
            let names = |v: &absbench_fuzzy::Variable| {
                v.terms.iter().map(|t| t.name.clone()).collect::<Vec<_>>()
            };
            assert_eq!(names(a), names(b));
        }
        check_valid(&fis);
    }
}

#[test]
fn fuzzy_tuned_loads_and_runs() {
    let d = tiny_dir();
    let p = d.path().join("tuned.toml");
    std::fs::write(&p, SHORT.replace("paper-fuzzy", "fuzzy-tuned")).unwrap();
    let scenario = absbench_sim::Scenario::from_path(&p).unwrap();
    assert_eq!(
        scenario.controller_kind(),
        absbench_control::ControllerKind::FuzzyTuned
    );
    let (road, pressure) = scenario.controller.paper_systems().unwrap();
    assert_eq!(road.path, Path::new("<shipped road_type_tuned.fis>"));
    assert_eq!(pressure.path, Path::new("<shipped pressure_tuned.fis>"));
    let out = absbench_sim::run(&scenario).unwrap();
    assert!(out.trace.len() > 10);
    // A user file still overrides the tuned default.
    std::fs::write(d.path().join("p.fis"), shipped::PRESSURE_FIS).unwrap();
    std::fs::write(
        &p,
        SHORT.replace(
            "kind = \"paper-fuzzy\"",
            "kind = \"fuzzy-tuned\"\npressure_fis = \"p.fis\"",
        ),
    )
    .unwrap();
    let scenario = absbench_sim::Scenario::from_path(&p).unwrap();
    let (_, pressure) = scenario.controller.paper_systems().unwrap();
    assert_eq!(pressure.path, d.path().join("p.fis"));
}
