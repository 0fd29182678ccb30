//! The spec: axis forms, the run-index mapping, the Latin hypercube, per-kind keys, bad input.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use absbench_sweep::{
    AxisForm, Sampling, Spec, SweepError, SweepOptions, Value, VecSink, columns, run_sweep,
};

const BASE: &str = r#"
name = "t"
initial_speed_mps = 8.0
duration_s = 1.0
[controller]
kind = "paper-fuzzy"
[[surface]]
from_s = 0.0
road = "wet-asphalt"
[[surface]]
from_s = 0.5
road = "snow"
"#;

fn spec(dir: &Path, text: &str) -> Result<Spec, absbench_sweep::SpecError> {
    std::fs::write(dir.join("base.toml"), BASE).unwrap();
    let path: PathBuf = dir.join("spec.toml");
    std::fs::write(&path, text).unwrap();
    Spec::from_path(&path)
}

#[test]
fn the_three_axis_forms_and_the_product_mapping() {
    let dir = tempfile::tempdir().unwrap();
    let s = spec(
        dir.path(),
        "scenario = \"base.toml\"\nseed = 9\n\
         [[axis]]\npath = \"controller.kind\"\nvalues = [\"paper-fuzzy\", \"pi\"]\n\
         [[axis]]\npath = \"initial_speed_mps\"\nfrom = 5.0\nto = 6.0\nstep = 0.25\n\
         [[axis]]\npath = \"surface[1].from_s\"\ndraws = 3\ndistribution = \"log-uniform\"\nlow = 0.1\nhigh = 0.9\n",
    )
    .unwrap();
    assert_eq!(s.runs(), 2 * 5 * 3);
    assert_eq!(s.axes[1].form, AxisForm::Range);
    assert_eq!(s.axes[1].values.first(), Some(&Value::Float(5.0)));
    assert_eq!(
        s.axes[1].values.last(),
        Some(&Value::Float(6.0)),
        "both ends included"
    );
    for v in &s.axes[2].values {
        let x = v.as_f64().unwrap();
        assert!((0.1..0.9).contains(&x), "{x}");
    }
    // The last axis varies fastest.
    assert_eq!(s.params(0)[0], Value::Str("paper-fuzzy".into()));
    assert_eq!(s.params(1)[2], s.axes[2].values[1]);
    assert_eq!(s.params(3)[1], Value::Float(5.25));
    assert_eq!(s.params(15)[0], Value::Str("pi".into()));
    // Deterministic: parsing again gives the same draws.
    let again = spec(
        dir.path(),
        &std::fs::read_to_string(dir.path().join("spec.toml")).unwrap(),
    )
    .unwrap();
    assert_eq!(again.axes[2].values, s.axes[2].values);
    let text = s.scenario_text(15).unwrap();
    assert!(text.contains("kind = \"pi\""), "{text}");
}

#[test]
fn latin_hypercube_uses_each_stratum_once() {
    let dir = tempfile::tempdir().unwrap();
    let s = spec(
        dir.path(),
        "scenario = \"base.toml\"\nsampling = \"latin-hypercube\"\nsamples = 10\n\
         [[axis]]\npath = \"initial_speed_mps\"\ndraws = 1\nlow = 5.0\nhigh = 10.0\n\
         [[axis]]\npath = \"seed\"\nfrom = 0\nto = 9\nstep = 1\n",
    )
    .unwrap();
    assert_eq!(s.sampling, Sampling::LatinHypercube(10));
    assert_eq!(s.runs(), 10);
    let mut strata = BTreeSet::new();
    let mut seeds = BTreeSet::new();
    for r in 0..10 {
        let p = s.params(r);
        let v = p[0].as_f64().unwrap();
        strata.insert(((v - 5.0) / 0.5) as u32);
        let Value::Int(seed) = p[1] else { panic!() };
        seeds.insert(seed);
    }
    assert_eq!(strata.len(), 10, "{strata:?}");
    assert_eq!(seeds.len(), 10, "{seeds:?}");
}

#[test]
fn per_kind_keys_apply_to_their_kind_only() {
    let dir = tempfile::tempdir().unwrap();
    let s = spec(
        dir.path(),
        "scenario = \"base.toml\"\n[[axis]]\npath = \"controller.kind\"\nvalues = [\"paper-fuzzy\", \"pi\"]\n\
         [kind.pi]\nslip_ref = 0.125\n",
    )
    .unwrap();
    assert!(!s.scenario_text(0).unwrap().contains("slip_ref"));
    assert!(s.scenario_text(1).unwrap().contains("slip_ref = 0.125"));
    s.scenario(1).unwrap();
    // A key the kind does not have is an error at parse time, naming the table.
    let e = spec(
        dir.path(),
        "scenario = \"base.toml\"\n[[axis]]\npath = \"controller.kind\"\nvalues = [\"paper-fuzzy\", \"pi\"]\n\
         [kind.pi]\nengage_slip = 0.1\n",
    )
    .unwrap_err();
    assert!(e.to_string().contains("[kind.pi]"), "{e}");
    assert!(e.to_string().contains("engage_slip"), "{e}");
    let e = spec(dir.path(), "scenario = \"base.toml\"\n[[axis]]\npath = \"seed\"\nvalues = [1]\n[kind.pi]\nslip_ref = 0.1\n")
        .unwrap_err();
    assert!(
        e.to_string().contains("needs a `controller.kind` axis"),
        "{e}"
    );
}

#[test]
fn bad_specs_name_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("scenario = \"base.toml\"\n", "no `[[axis]]`"),
        (
            "scenario = \"base.toml\"\nbogus = 1\n[[axis]]\npath = \"seed\"\nvalues = [1]\n",
            "spec.toml:2:",
        ),
        (
            "scenario = \"base.toml\"\n[[axis]]\npath = \"seed\"\nvalues = []\n",
            "`values` is empty",
        ),
        (
            "scenario = \"base.toml\"\n[[axis]]\npath = \"seed\"\nvalues = [1]\nfrom = 1\n",
            "exactly one of",
        ),
        (
            "scenario = \"base.toml\"\n[[axis]]\npath = \"seed\"\nvalues = [1, \"a\"]\n",
            "mix types",
        ),
        (
            "scenario = \"base.toml\"\n[[axis]]\npath = \"x\"\ndraws = 2\nlow = 0.0\nhigh = 1.0\ndistribution = \"log-uniform\"\n",
            "low` > 0",
        ),
        (
            "scenario = \"base.toml\"\n[[axis]]\npath = \"surface[\"\nvalues = [1]\n",
            "spec.toml:2: axis 0",
        ),
        (
            "scenario = \"nope.toml\"\n[[axis]]\npath = \"seed\"\nvalues = [1]\n",
            "spec.toml:1: scenario",
        ),
        (
            "scenario = \"base.toml\"\nsampling = \"latin-hypercube\"\n[[axis]]\npath = \"seed\"\nvalues = [1]\n",
            "needs `samples`",
        ),
        (
            "scenario = \"base.toml\"\n[[axis]]\npath = \"seed\"\nvalues = [1]\n[[axis]]\npath = \"seed\"\nvalues = [2]\n",
            "the same path as axis 0",
        ),
        (
            "scenario = \"base.toml\"\n[[axis]]\npath = \"duration_s\"\nvalues = [1.0, -2.0]\n",
            "axis 0 `duration_s` = -2.0",
        ),
    ];
    for (text, want) in cases {
        let e = spec(dir.path(), text).unwrap_err().to_string();
        assert!(e.contains(want), "{text:?}: {e}");
    }
}

#[test]
fn every_summary_key_is_a_column_and_rows_do_not_depend_on_threads_or_shards() {
    let dir = tempfile::tempdir().unwrap();
    let s = spec(
        dir.path(),
        "scenario = \"base.toml\"\n[[axis]]\npath = \"initial_speed_mps\"\nvalues = [5.0, 6.0, 7.0]\n\
         [[axis]]\npath = \"seed\"\nvalues = [1, 2]\n",
    )
    .unwrap();
    let cols = columns(&s);
    let scenario = s.scenario(0).unwrap();
    let run = absbench_sim::run(&scenario).unwrap();
    let summary = absbench_sim::metrics::summarize(
        &run.trace,
        &scenario.metrics_config(),
        "t",
        "paper-fuzzy",
    );
    let json = serde_json::to_value(&summary).unwrap();
    for key in json.as_object().unwrap().keys() {
        assert!(
            cols.iter()
                .any(|c| c.name == *key || c.name == format!("summary.{key}")),
            "summary key `{key}` has no column"
        );
    }
    let mut one = VecSink::default();
    let opts = SweepOptions {
        threads: Some(1),
        chunk_runs: 2,
        ..SweepOptions::default()
    };
    let sum = run_sweep(&s, &opts, &mut one).unwrap();
    assert_eq!(sum.written, 6);
    let mut two = VecSink::default();
    run_sweep(
        &s,
        &SweepOptions {
            threads: Some(2),
            ..SweepOptions::default()
        },
        &mut two,
    )
    .unwrap();
    assert_eq!(one.rows, two.rows);
    let mut shard = VecSink::default();
    let skip: BTreeSet<u64> = [1].into();
    let sum = run_sweep(
        &s,
        &SweepOptions {
            shard: Some((2, 2)),
            skip: Some(&skip),
            ..SweepOptions::default()
        },
        &mut shard,
    )
    .unwrap();
    assert_eq!(sum.skipped, 1);
    assert_eq!(shard.rows, vec![one.rows[3].clone(), one.rows[5].clone()]);
    let too_big = SweepOptions {
        shard: Some((3, 2)),
        ..SweepOptions::default()
    };
    assert!(matches!(
        run_sweep(&s, &too_big, &mut shard),
        Err(SweepError::Shard { .. })
    ));
}

#[test]
fn a_panicking_run_is_a_failed_row_not_the_end_of_the_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let s = spec(
        dir.path(),
        "scenario = \"base.toml\"\n[[axis]]\npath = \"seed\"\nvalues = [1, 2, 3]\n",
    )
    .unwrap();
    let hook = |i: u64, _: &absbench_sim::Trace| -> std::io::Result<()> {
        assert_ne!(i, 1, "a bug in run 1");
        Ok(())
    };
    let mut sink = VecSink::default();
    let opts = SweepOptions {
        traces: Some(&hook),
        ..SweepOptions::default()
    };
    let sum = run_sweep(&s, &opts, &mut sink).unwrap();
    assert_eq!((sum.written, sum.failed), (3, 1));
    assert_eq!(sink.rows[1].status, "failed");
    let e = sink.rows[1].error.as_deref().unwrap();
    assert!(
        e.contains("panicked") && e.contains("a bug in run 1"),
        "{e}"
    );
    assert_eq!(sink.rows[0].status, "completed");
}
