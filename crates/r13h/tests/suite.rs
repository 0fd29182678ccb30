//! The suite's procedures on the bench: k against µ*, the oracle passes, `none` locks, the pair check.

use absbench_control::ControllerKind;
use absbench_plant::Road;
use absbench_r13h::{Suite, Verdict, check_pair, k_series, run_suite};

#[test]
fn the_k_procedure_on_burckhardt_curves_finds_mu_peak_within_3_percent() {
    let suite = Suite::defaults().unwrap();
    for road in [Road::DryAsphalt, Road::WetAsphalt, Road::Snow, Road::Ice] {
        let k = k_series(&suite, road).unwrap();
        eprintln!(
            "{}: k {:.4} µ* {:.4} err {:+.4} t_min {:.3} t_m {:.3} n {} runs {}",
            k.surface,
            k.k,
            k.mu_peak,
            k.k_error,
            k.t_min_s,
            k.t_m_s,
            k.runs_averaged,
            k.series.len()
        );
        assert!(
            k.k_error.abs() <= 0.03,
            "{}: k {} µ* {}",
            k.surface,
            k.k,
            k.mu_peak
        );
        assert!(k.k_agrees && k.k_note.is_none());
    }
}

#[test]
fn the_oracle_passes_every_test_and_none_fails_the_lock_tests() {
    let mut suite = Suite::defaults().unwrap();
    suite.controllers = vec![ControllerKind::Oracle, ControllerKind::None];
    let r = run_suite(&suite, None).unwrap();
    let oracle = &r.controllers[0];
    assert_eq!(oracle.controller, "oracle");
    for t in &oracle.tests {
        assert_eq!(t.verdict, Verdict::Pass, "oracle {}: {}", t.id, t.detail);
    }
    assert_eq!(oracle.verdict, Verdict::Pass);
    let none = &r.controllers[1];
    let locks: Vec<_> = none
        .tests
        .iter()
        .filter(|t| t.id.starts_with("lock/") || t.id.starts_with("mu-jump/high-to-low"))
        .collect();
    assert_eq!(locks.len(), 2 * suite.surfaces.len() + 2);
    for t in locks {
        assert_eq!(t.verdict, Verdict::Fail, "none {}: {}", t.id, t.detail);
        assert!(t.lock.unwrap().longest_s > suite.lock.lock_duration_s);
    }
    assert_eq!(none.verdict, Verdict::Fail);
    // The jumps came while the oracle's ABS was cycling on the high surface.
    for t in oracle
        .tests
        .iter()
        .filter(|t| t.id.starts_with("mu-jump/high-to-low"))
    {
        assert!(t.jump.as_ref().unwrap().cycling_before_jump, "{}", t.id);
    }
}

#[test]
fn a_pair_that_does_not_qualify_is_refused_with_its_ratio() {
    let suite = Suite::defaults().unwrap();
    let e = check_pair(&suite, 1.162, 0.796).unwrap_err().to_string();
    assert!(
        e.contains("does not qualify") && e.contains("k_H / k_L = 1.46"),
        "{e}"
    );
    let e = check_pair(&suite, 0.4, 0.1).unwrap_err().to_string();
    assert!(e.contains("k_H = 0.400"), "{e}");
    let ok = check_pair(&suite, 1.162, 0.188).unwrap();
    assert!((ok.ratio - 1.162 / 0.188).abs() < 1e-12);
    // The whole suite refuses before any controller runs.
    let text = "controllers = [\"oracle\"]\nsurfaces = [\"ice\"]\n[mu_jump]\nhigh = \"dry-asphalt\"\nlow = \"wet-asphalt\"\n";
    let mut bad = Suite::parse(text, std::path::Path::new("pair.toml")).unwrap();
    bad.adhesion.k_levels = 2;
    let e = run_suite(&bad, None).unwrap_err().to_string();
    assert!(
        e.starts_with("pair.toml: mu_jump: the pair dry-asphalt / wet-asphalt does not qualify"),
        "{e}"
    );
}
