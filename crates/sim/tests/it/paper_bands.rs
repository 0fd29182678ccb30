//! The paper's tests (`scenarios/paper/*.toml`) against the bands the project set for them, computed
//! from the runs themselves: slip p50 per surface class (dry 0.10–0.16, wet 0.12–0.20, snow
//! 0.12–0.22; ice has no band), µ used / µ* ≥ 0.85 on every segment, no locked wheel above the
//! cut-out speed, adhesion utilisation ε ≥ 0.85 over the ABS stop and a belt-speed estimate within
//! 0.5 m/s RMS. Every failure is collected and reported together.

use absbench_sim::Scenario;
use absbench_sim::metrics::RoadClass;

use crate::util::{repo_root, run};

const MIN_UTILIZATION: f64 = 0.85;
const MAX_VHAT_RMSE_MPS: f64 = 0.5;

fn slip_band(class: RoadClass) -> Option<(f64, f64)> {
    match class {
        RoadClass::Dry => Some((0.10, 0.16)),
        RoadClass::Wet => Some((0.12, 0.20)),
        RoadClass::Snow => Some((0.12, 0.22)),
        RoadClass::Ice => None,
    }
}

#[test]
fn the_papers_tests_are_inside_their_bands() {
    let dir = repo_root().join("scenarios/paper");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    let stems: Vec<String> = files
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        stems,
        [
            "fig13-measured",
            "fig14-dry-wet",
            "fig15-wet-snow",
            "fig16-wet-ice"
        ]
    );
    let mut failures = Vec::new();
    let mut checks = 0usize;
    let mut classes = Vec::new();
    for (file, stem) in files.iter().zip(&stems) {
        let scenario = Scenario::from_path(file).unwrap();
        let (_, s) = run(&scenario);
        let mut check = |what: String, pass: bool| {
            checks += 1;
            if !pass {
                failures.push(format!("{stem}: {what}"));
            }
        };
        for g in &s.segments {
            let class = g.road_class.expect("every segment is entered");
            classes.push(class);
            if let Some((lo, hi)) = slip_band(class) {
                let p50 = g.slip_p50.unwrap_or(f64::NAN);
                check(
                    format!(
                        "segment {} ({}): slip p50 {p50:.3} not in {lo}–{hi}",
                        g.index, g.road
                    ),
                    (lo..=hi).contains(&p50),
                );
            }
            let u = g.mu_utilization.unwrap_or(f64::NAN);
            check(
                format!(
                    "segment {} ({}): µ/µ* {u:.3} < {MIN_UTILIZATION}",
                    g.index, g.road
                ),
                u >= MIN_UTILIZATION,
            );
        }
        check(
            format!(
                "wheel locked {:.3} s above the cut-out",
                s.wheel_lock_time_s
            ),
            !s.wheel_locked_above_cutout && s.wheel_lock_time_s == 0.0,
        );
        let eps = s.adhesion_utilization.unwrap_or(f64::NAN);
        check(
            format!("ε {eps:.3} < {MIN_UTILIZATION}"),
            eps >= MIN_UTILIZATION,
        );
        let e = s.belt_speed_estimate_rmse_mps.unwrap_or(f64::NAN);
        check(
            format!("v̂ RMS error {e:.3} m/s ≥ {MAX_VHAT_RMSE_MPS}"),
            e < MAX_VHAT_RMSE_MPS,
        );
    }
    // The surfaces are what the figures say: a measured dry-like belt, dry → wet, wet → snow, wet → ice.
    use RoadClass::{Dry, Ice, Snow, Wet};
    assert_eq!(classes, [Dry, Dry, Wet, Wet, Snow, Wet, Ice]);
    assert_eq!(checks, 25);
    assert!(
        failures.is_empty(),
        "{} of 25 checks fail:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
