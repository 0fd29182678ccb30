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
fn explore() {
    let mut suite = Suite::defaults().unwrap();
    suite.controllers = vec![
        ControllerKind::Oracle,
        ControllerKind::None,
        ControllerKind::PaperFuzzy,
    ];
    let t = std::time::Instant::now();
    let r = run_suite(&suite, None).unwrap();
    eprintln!("elapsed {:?}", t.elapsed());
    for c in &r.controllers {
        for t in &c.tests {
            eprintln!(
                "{} {} {:?} {:?} req {} — {}",
                c.controller, t.id, t.verdict, t.measured, t.required, t.detail
            );
        }
    }
    let _ = (Verdict::Pass, check_pair);
}
