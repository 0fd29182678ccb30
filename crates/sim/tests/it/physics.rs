//! Physics checks of the closed loop against analytic stopping distances.

use absbench_core::units::G_MPS2;
use absbench_plant::Road;
use absbench_sim::Channel;

use crate::util::{minimal, parse, run};

/// A locked wheel (`none`, full pressure) on a constant surface stops in v0²/(2·µ(1)·g).
#[test]
fn locked_wheel_stops_in_the_sliding_distance() {
    for (road, v0) in [("dry-asphalt", 27.2), ("wet-asphalt", 20.0), ("snow", 15.0)] {
        let s = parse(&minimal(road, "none", v0, 30.0)).unwrap();
        let (trace, summary) = run(&s);
        let mu1 = Road::from_name(road).unwrap().burckhardt().mu(1.0);
        let expected = v0 * v0 / (2.0 * mu1 * G_MPS2);
        let d = summary.stopping_distance_m.expect("stops");
        assert!(
            (d - expected).abs() / expected < 0.03,
            "{road}: {d} m vs {expected} m"
        );
        // Locked nearly the whole way.
        let slip = trace.get(Channel::Slip);
        let locked = slip.iter().filter(|&&x| x > 0.99).count() as f64 / slip.len() as f64;
        assert!(locked > 0.9, "{road}: locked share {locked}");
        assert!(summary.wheel_locked_above_cutout);
    }
}

/// The `oracle` (true s*, true speed) stops close to the ideal v0²/(2·µ*·g). It loses a little to the
/// valve's dead time and lag at the start and to the cut-out below 3 m/s, so the bound is 6 %.
#[test]
fn oracle_stops_near_the_ideal_distance() {
    for (road, v0) in [("dry-asphalt", 27.2), ("wet-asphalt", 27.2), ("snow", 15.0)] {
        let s = parse(&minimal(road, "oracle", v0, 30.0)).unwrap();
        let (_, summary) = run(&s);
        let (_, mu_star) = Road::from_name(road).unwrap().burckhardt().peak();
        let ideal = v0 * v0 / (2.0 * mu_star * G_MPS2);
        let d = summary.stopping_distance_m.expect("stops");
        assert!(
            d >= ideal * 0.995,
            "{road}: {d} m beats the ideal {ideal} m"
        );
        assert!(d < ideal * 1.06, "{road}: {d} m vs ideal {ideal} m");
        assert!(summary.adhesion_utilization.unwrap() > 0.9);
    }
}

/// With no brake at all the belt keeps its speed (TM = 0, no rolling resistance).
#[test]
fn no_demand_no_deceleration() {
    let text = minimal("dry-asphalt", "none", 20.0, 1.0) + "[demand]\nconstant_bar = 0.0\n";
    let (trace, summary) = run(&parse(&text).unwrap());
    let v = trace.get(Channel::BeltSpeed);
    assert!((v[v.len() - 1] - 20.0).abs() < 1e-6, "{}", v[v.len() - 1]);
    assert!(!summary.stopped);
    assert_eq!(summary.brake_application_s, None);
    assert_eq!(summary.stopping_distance_m, None);
    // 1 s at 1 kHz, both ends included.
    assert_eq!(trace.len(), 1001);
    assert!((trace.get(Channel::Time)[1000] - 1.0).abs() < 1e-12);
}

/// Surfaces by belt distance switch where the wheel has travelled that far.
#[test]
fn distance_based_surfaces_switch_at_their_distance() {
    let text = "name = \"d\"\ninitial_speed_mps = 20.0\nduration_s = 10.0\n[controller]\n\
                kind = \"none\"\n[[surface]]\nfrom_m = 0.0\nroad = \"dry-asphalt\"\n\
                [[surface]]\nfrom_m = 10.0\nroad = \"snow\"\n";
    let (_, summary) = run(&parse(text).unwrap());
    let entry = summary.segments[1].from_m.expect("reached");
    assert!((entry - 10.0).abs() < 0.05, "{entry}");
    assert!(summary.segments[1].peak_mu.is_some_and(|m| m < 0.25));
}

/// A delayed brake application: distances and times count from the application.
#[test]
fn stopping_counts_from_brake_application() {
    let text = minimal("dry-asphalt", "none", 10.0, 10.0)
        + "[demand]\npoints_bar = [[0.0, 0.0], [0.5, 100.0]]\n";
    let (_, summary) = run(&parse(&text).unwrap());
    assert!((summary.brake_application_s.unwrap() - 0.5).abs() < 0.011);
    let mu1 = Road::DryAsphalt.burckhardt().mu(1.0);
    let expected = 100.0 / (2.0 * mu1 * G_MPS2);
    let d = summary.stopping_distance_m.unwrap();
    assert!((d - expected).abs() / expected < 0.04, "{d} vs {expected}");
}
