//! Properties: round trips through the writer, outputs inside their ranges, determinism,
//! non-finite inputs, and sharing across threads.

use std::path::Path;
use std::sync::Arc;

use absbench_fuzzy::{
    AggMethod, AndMethod, Connection, DefuzzMethod, Fis, FisParts, FisType, ImpMethod,
    MembershipFn, OrMethod, Rule, Term, Variable,
};
use proptest::prelude::*;

fn fixture(stem: &str) -> Fis {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(format!("../../fixtures/fis/conformance/{stem}.fis"));
    Fis::from_path(&p).unwrap()
}

const STEMS: [&str; 12] = [
    "allmf_centroid",
    "bench_35rules",
    "max_agg_som",
    "no_rule_fired",
    "or_sum_multi",
    "paper_pressure",
    "paper_road_type",
    "probor_agg_mom",
    "prod_imp_lom",
    "prod_probor_sum_bisector",
    "sugeno_wtaver",
    "sugeno_wtsum",
];

#[test]
fn fixtures_round_trip_through_the_writer() {
    for stem in STEMS {
        let fis = fixture(stem);
        let text = fis.to_fis_string();
        let back = Fis::parse(&text).unwrap_or_else(|e| panic!("{stem}: {e}\n{text}"));
        assert_eq!(back, fis, "{stem}");
        assert_eq!(
            back.to_fis_string(),
            text,
            "{stem}: writer is not a fixed point"
        );
        assert_eq!(
            back.eval(&vec![0.3; fis.inputs().len()]),
            fis.eval(&vec![0.3; fis.inputs().len()])
        );
    }
}

#[test]
fn non_finite_inputs() {
    for stem in STEMS {
        let fis = fixture(stem);
        let n = fis.inputs().len();
        let mut x = vec![0.5; n];
        x[0] = f64::NAN;
        assert!(
            fis.eval(&x).iter().all(|y| y.is_nan()),
            "{stem}: NaN in, NaN out"
        );
        for inf in [f64::INFINITY, f64::NEG_INFINITY] {
            let x = vec![inf; n];
            let y = fis.eval(&x);
            if fis.kind() == FisType::Mamdani {
                for (v, o) in y.iter().zip(fis.outputs()) {
                    assert!(*v >= o.range[0] && *v <= o.range[1], "{stem}: {inf} -> {v}");
                }
            } else {
                assert_eq!(y.len(), fis.outputs().len());
            }
        }
    }
}

#[test]
fn no_rule_fired_gives_the_midpoint() {
    let fis = fixture("no_rule_fired");
    assert_eq!(fis.eval(&[5.0, 5.0]), vec![2.0, 15.0]);
    assert_eq!(fis.eval(&[-100.0, 3.0]), vec![2.0, 15.0]);
}

#[test]
fn the_scratch_says_whether_a_rule_fired() {
    let fis = fixture("no_rule_fired");
    let mut s = fis.scratch();
    assert!(
        !s.fired() && s.max_firing().is_nan(),
        "before any evaluation"
    );
    let mut y = [0.0; 2];
    fis.eval_into(&[5.0, 5.0], &mut s, &mut y);
    assert_eq!((s.fired(), s.max_firing()), (false, 0.0));
    // x = 3 is the peak of 'a', y = 3 inside the plateau of 'c': rule 1 fires at 1.
    fis.eval_into(&[3.0, 3.0], &mut s, &mut y);
    assert_eq!((s.fired(), s.max_firing()), (true, 1.0));
    // x = 7.5: 'b' at 0.5; rule 2 (min with 'c' = 0 at y = 9) does not fire, rule 3 fires at
    // weight 0.5 · 0.5.
    fis.eval_into(&[7.5, 9.0], &mut s, &mut y);
    assert_eq!(s.max_firing(), 0.25);
    fis.eval_into(&[f64::NAN, 3.0], &mut s, &mut y);
    assert!(!s.fired() && s.max_firing().is_nan(), "NaN input");
}

/// The firing strength of every rule, computed naively from the public definition.
fn naive_max_firing(fis: &Fis, x: &[f64]) -> f64 {
    let p = fis.parts();
    let mut max = 0.0f64;
    for r in &p.rules {
        let mut acc: f64 = if r.connection == Connection::And {
            1.0
        } else {
            0.0
        };
        for (j, &t) in r.antecedents.iter().enumerate() {
            if t == 0 {
                continue;
            }
            let m = p.inputs[j].terms[t.unsigned_abs() as usize - 1]
                .mf
                .eval(x[j]);
            let m = if m.is_nan() { 0.0 } else { m };
            let d = if t < 0 { 1.0 - m } else { m };
            acc = match (r.connection, p.and_method, p.or_method) {
                (Connection::And, AndMethod::Min, _) => acc.min(d),
                (Connection::And, AndMethod::Prod, _) => acc * d,
                (Connection::Or, _, OrMethod::Max) => acc.max(d),
                (Connection::Or, _, OrMethod::Probor) => acc + d - acc * d,
                (Connection::Or, _, OrMethod::Sum) => acc + d,
            };
        }
        max = max.max(r.weight * acc);
    }
    max
}

#[test]
fn shared_across_threads_gives_identical_bits() {
    let fis = Arc::new(fixture("bench_35rules"));
    let serial: Vec<f64> = (0..200)
        .map(|i| fis.eval(&[i as f64 / 100.0 - 1.0, 0.7])[0])
        .collect();
    let handles: Vec<_> = (0..2)
        .map(|_| {
            let fis = Arc::clone(&fis);
            std::thread::spawn(move || {
                let mut s = fis.scratch();
                let mut y = [0.0];
                (0..200)
                    .map(|i| {
                        fis.eval_into(&[i as f64 / 100.0 - 1.0, 0.7], &mut s, &mut y);
                        y[0]
                    })
                    .collect::<Vec<f64>>()
            })
        })
        .collect();
    for h in handles {
        let v = h.join().unwrap();
        assert!(
            v.iter()
                .zip(&serial)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
    }
}

fn arb_mf(n_in: usize, sugeno_out: bool) -> BoxedStrategy<MembershipFn> {
    if sugeno_out {
        return prop_oneof![
            (-10.0..10.0f64).prop_map(|c| MembershipFn::Constant { c }),
            proptest::collection::vec(-3.0..3.0f64, n_in + 1)
                .prop_map(|coeffs| MembershipFn::Linear { coeffs }),
        ]
        .boxed();
    }
    let s = proptest::collection::vec(-1.0..2.0f64, 4);
    s.prop_flat_map(|mut p| {
        p.sort_by(f64::total_cmp);
        let q = p.clone();
        prop_oneof![
            Just(MembershipFn::Trimf {
                a: q[0],
                b: q[1],
                c: q[2]
            }),
            Just(MembershipFn::Trapmf {
                a: q[0],
                b: q[1],
                c: q[2],
                d: q[3]
            }),
            Just(MembershipFn::Gaussmf {
                sigma: q[1] - q[0] + 0.05,
                c: q[2]
            }),
            Just(MembershipFn::Gbellmf {
                a: q[1] - q[0] + 0.05,
                b: 1.5,
                c: q[2]
            }),
            Just(MembershipFn::Sigmf { a: 4.0, c: q[1] }),
            Just(MembershipFn::Pimf {
                a: q[0],
                b: q[1],
                c: q[2],
                d: q[3]
            }),
            Just(MembershipFn::Zmf { a: q[0], b: q[2] }),
        ]
    })
    .boxed()
}

fn arb_var(n_in: usize, sugeno_out: bool) -> BoxedStrategy<Variable> {
    (
        proptest::collection::vec(arb_mf(n_in, sugeno_out), 1..4),
        -1.0..0.0f64,
        1.0..2.0f64,
    )
        .prop_map(|(mfs, lo, hi)| Variable {
            name: "v".into(),
            range: [lo, hi],
            terms: mfs
                .into_iter()
                .enumerate()
                .map(|(i, mf)| Term {
                    name: format!("t{i}"),
                    mf,
                })
                .collect(),
        })
        .boxed()
}

fn arb_fis() -> impl Strategy<Value = Fis> {
    (1usize..4, 1usize..3, any::<bool>()).prop_flat_map(|(n_in, n_out, sugeno)| {
        let ins = proptest::collection::vec(arb_var(n_in, false), n_in);
        let outs = proptest::collection::vec(arb_var(n_in, sugeno), n_out);
        (
            ins,
            outs,
            proptest::collection::vec(any::<(u32, bool, bool, u8)>(), 0..8),
            0usize..7,
            any::<u8>(),
        )
            .prop_map(move |(inputs, outputs, rules, dfz, methods)| {
                let rules = rules
                    .into_iter()
                    .map(|(seed, or, neg, w)| {
                        let pick = |k: usize, n: usize| -> i32 {
                            ((seed as usize / (k + 1)) % (n + 1)) as i32
                        };
                        Rule {
                            antecedents: inputs
                                .iter()
                                .enumerate()
                                .map(|(k, v)| {
                                    pick(k, v.terms.len()) * if neg && k == 0 { -1 } else { 1 }
                                })
                                .collect(),
                            consequents: outputs
                                .iter()
                                .enumerate()
                                .map(|(k, v)| pick(k + 5, v.terms.len()).max(1))
                                .collect(),
                            weight: f64::from(w % 5 + 1) / 5.0,
                            connection: if or { Connection::Or } else { Connection::And },
                        }
                    })
                    .collect();
                let defuzz_method = if sugeno {
                    [DefuzzMethod::Wtaver, DefuzzMethod::Wtsum][dfz % 2]
                } else {
                    [
                        DefuzzMethod::Centroid,
                        DefuzzMethod::Bisector,
                        DefuzzMethod::Mom,
                        DefuzzMethod::Som,
                        DefuzzMethod::Lom,
                    ][dfz % 5]
                };
                Fis::new(FisParts {
                    name: "prop".into(),
                    kind: if sugeno {
                        FisType::Sugeno
                    } else {
                        FisType::Mamdani
                    },
                    and_method: AndMethod::ALL[usize::from(methods) % 2],
                    or_method: OrMethod::ALL[usize::from(methods >> 1) % 2],
                    imp_method: ImpMethod::ALL[usize::from(methods >> 2) % 2],
                    agg_method: AggMethod::ALL[usize::from(methods >> 3) % 3],
                    defuzz_method,
                    inputs,
                    outputs,
                    rules,
                })
                .unwrap()
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn written_systems_parse_back_equal(fis in arb_fis(), x in proptest::collection::vec(-2.0..3.0f64, 3)) {
        let back = Fis::parse(&fis.to_fis_string()).unwrap();
        prop_assert_eq!(&back, &fis);
        let x = &x[..fis.inputs().len()];
        let (a, b) = (fis.eval(x), back.eval(x));
        prop_assert!(a.iter().zip(&b).all(|(p, q)| p.to_bits() == q.to_bits()));
    }

    #[test]
    fn mamdani_outputs_stay_in_range(fis in arb_fis(), x in proptest::collection::vec(-2.0..3.0f64, 3)) {
        let y = fis.eval(&x[..fis.inputs().len()]);
        if fis.kind() == FisType::Mamdani {
            for (v, o) in y.iter().zip(fis.outputs()) {
                prop_assert!(*v >= o.range[0] - 1e-12 && *v <= o.range[1] + 1e-12, "{} not in {:?}", v, o.range);
            }
        } else {
            prop_assert!(y.iter().all(|v| v.is_finite()));
        }
    }

    #[test]
    fn max_firing_is_the_largest_rule_strength(fis in arb_fis(), x in proptest::collection::vec(-2.0..3.0f64, 3)) {
        let x = &x[..fis.inputs().len()];
        let mut s = fis.scratch();
        let mut y = vec![0.0; fis.outputs().len()];
        fis.eval_into(x, &mut s, &mut y);
        let want = naive_max_firing(&fis, x);
        prop_assert!((s.max_firing() - want).abs() <= 1e-15, "{} vs {}", s.max_firing(), want);
        prop_assert_eq!(s.fired(), want > 0.0);
        if !s.fired() {
            for (v, o) in y.iter().zip(fis.outputs()) {
                prop_assert_eq!(*v, o.midpoint(), "no rule fired: the midpoint");
            }
        }
    }

    #[test]
    fn the_parser_never_panics(s in "\\PC{0,400}") {
        let _ = Fis::parse(&s);
    }

    #[test]
    fn mutated_files_never_panic(idx in 0usize..12, pos in 0usize..2000, byte in any::<u8>()) {
        let mut text = fixture(STEMS[idx]).to_fis_string().into_bytes();
        let p = pos % text.len();
        text[p] = byte;
        if let Ok(s) = std::str::from_utf8(&text)
            && let Ok(f) = Fis::parse(s)
        {
            let _ = f.eval(&vec![0.5; f.inputs().len()]);
        }
    }
}
