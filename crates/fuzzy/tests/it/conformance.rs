//! The committed MATLAB-convention fixtures (`fixtures/fis/conformance`, made by
//! `fixtures/fis/regen.sh` with the Octave oracle) must be reproduced to 1e-12.

use std::path::{Path, PathBuf};

use absbench_fuzzy::Fis;

/// Absolute tolerance, relative for magnitudes above 1.
const TOL: f64 = 1e-12;

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/fis/conformance")
}

fn rows(path: &Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| {
            l.split_whitespace()
                .map(|v| {
                    v.parse::<f64>()
                        .unwrap_or_else(|e| panic!("{}: {v}: {e}", path.display()))
                })
                .collect()
        })
        .collect()
}

/// Checks one fis against one expected file; returns the number of values compared.
fn check(fis: &Fis, stem: &str, expected: &Path) -> usize {
    let inputs = rows(&dir().join(format!("{stem}.inputs.tsv")));
    let expected = rows(expected);
    assert_eq!(inputs.len(), expected.len(), "{stem}: row count");
    let mut scratch = fis.scratch();
    let mut y = vec![0.0; fis.outputs().len()];
    let mut n = 0;
    for (i, (x, want)) in inputs.iter().zip(&expected).enumerate() {
        fis.eval_into(x, &mut scratch, &mut y);
        assert_eq!(want.len(), y.len(), "{stem} row {}: output count", i + 1);
        for (k, (&got, &w)) in y.iter().zip(want).enumerate() {
            let err = (got - w).abs();
            assert!(
                err <= TOL * w.abs().max(1.0),
                "{stem} row {} output {}: inputs {x:?}: got {got:.17e}, oracle {w:.17e} (diff {err:e})",
                i + 1,
                k + 1
            );
            n += 1;
        }
    }
    n
}

#[test]
fn every_fixture_matches_the_matlab_convention_oracle() {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir())
        .expect("fixtures dir")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "fis"))
        .collect();
    files.sort();
    assert!(
        files.len() >= 11,
        "expected the conformance fixtures, found {}",
        files.len()
    );
    let mut total = 0;
    for path in &files {
        let stem = path.file_stem().unwrap().to_str().unwrap().to_string();
        let fis = Fis::from_path(path).unwrap_or_else(|e| panic!("{e}"));
        total += check(&fis, &stem, &dir().join(format!("{stem}.expected.tsv")));
        let p51 = dir().join(format!("{stem}.points51.expected.tsv"));
        if p51.exists() {
            total += check(&fis.clone().with_points(51), &stem, &p51);
        }
    }
    assert!(total > 700, "only {total} values compared");
}

#[test]
fn fixtures_cover_every_feature() {
    use absbench_fuzzy::{AggMethod, AndMethod, DefuzzMethod, ImpMethod, OrMethod};
    use std::collections::BTreeSet;
    let mut mfs = BTreeSet::new();
    let (mut and, mut or, mut imp, mut agg, mut dfz) = (
        BTreeSet::new(),
        BTreeSet::new(),
        BTreeSet::new(),
        BTreeSet::new(),
        BTreeSet::new(),
    );
    let (mut neg, mut dont_care, mut weight, mut or_rule, mut zero_cons, mut multi_out) =
        (false, false, false, false, false, false);
    for e in std::fs::read_dir(dir()).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_none_or(|e| e != "fis") {
            continue;
        }
        let fis = Fis::from_path(&p).unwrap();
        let parts = fis.parts();
        and.insert(parts.and_method.as_str());
        or.insert(parts.or_method.as_str());
        imp.insert(parts.imp_method.as_str());
        agg.insert(parts.agg_method.as_str());
        dfz.insert(parts.defuzz_method.as_str());
        for v in fis.inputs().iter().chain(fis.outputs()) {
            for t in &v.terms {
                mfs.insert(t.mf.type_name());
            }
        }
        multi_out |= fis.outputs().len() > 1;
        for r in fis.rules() {
            neg |= r.antecedents.iter().any(|&a| a < 0);
            dont_care |= r.antecedents.contains(&0);
            weight |= r.weight != 1.0;
            or_rule |= r.connection == absbench_fuzzy::Connection::Or;
            zero_cons |= r.consequents.contains(&0);
        }
    }
    assert_eq!(mfs.len(), 13, "{mfs:?}");
    assert_eq!(and.len(), AndMethod::ALL.len());
    assert_eq!(or.len(), OrMethod::ALL.len());
    assert_eq!(imp.len(), ImpMethod::ALL.len());
    assert_eq!(agg.len(), AggMethod::ALL.len());
    assert_eq!(dfz.len(), DefuzzMethod::ALL.len(), "{dfz:?}");
    assert!(neg && dont_care && weight && or_rule && zero_cons && multi_out);
}
