//! The shipped fuzzy blocks: the values the paper's text fixes, and the rule behaviour.

use absbench_control::{PaperFuzzy, PaperFuzzyParams, RoadInput, shipped};
use absbench_fuzzy::Fis;

fn term(fis: &Fis, input: usize, name: &str, x: f64) -> f64 {
    let var = &fis.inputs()[input];
    let t = var
        .terms
        .iter()
        .find(|t| t.name == name)
        .unwrap_or_else(|| panic!("no term {name} in {}", var.name));
    t.mf.eval(x)
}

#[test]
fn slip_04_gives_the_papers_membership_grades() {
    // Paper, Section III: "for a slip input of 0.4 … µ(slip = zero) = 0, µ(slip = mid) = 0.67 and
    // µ(slip = high) = 0.5".
    let fis = Fis::parse(shipped::ROAD_TYPE_FIS).unwrap();
    assert_eq!(fis.inputs()[1].name, "slip");
    approx::assert_abs_diff_eq!(term(&fis, 1, "zero", 0.4), 0.0, epsilon = 1e-12);
    approx::assert_abs_diff_eq!(term(&fis, 1, "mid", 0.4), 2.0 / 3.0, epsilon = 1e-12);
    approx::assert_abs_diff_eq!(term(&fis, 1, "high", 0.4), 0.5, epsilon = 1e-12);
}

#[test]
fn road_block_follows_fig_8a() {
    let mut c = PaperFuzzy::new(&PaperFuzzyParams::default()).unwrap();
    // Zone A (slip zero): dry whatever the adhesion, so the pressure may rise.
    for mu in [0.05, 0.2, 0.8, 1.2] {
        let r = c.road_type(mu, 0.01);
        approx::assert_abs_diff_eq!(r, 0.7, epsilon = 1e-3);
    }
    // Zones B/C: the road follows the adhesion.
    let ice = c.road_type(0.05, 0.3);
    let snow = c.road_type(0.2, 0.3);
    let wet = c.road_type(0.75, 0.3);
    let dry = c.road_type(1.2, 0.3);
    approx::assert_abs_diff_eq!(ice, 0.35, epsilon = 2e-3);
    approx::assert_abs_diff_eq!(snow, 0.45, epsilon = 2e-3);
    // The wet output term sits at 0.62 (the reconstruction had 0.55; moved up so the wet slip reaches the
    // paper's 0.14–0.18, see crates/control/README.md).
    approx::assert_abs_diff_eq!(wet, 0.62, epsilon = 2e-3);
    approx::assert_abs_diff_eq!(dry, 0.70, epsilon = 2e-3);
    // s_ref = 0.3·road stays inside the text's 0.1–0.3.
    for r in [ice, snow, wet, dry] {
        assert!((0.1..=0.3).contains(&(0.3 * r)), "{r}");
    }
}

#[test]
fn slope_variant_follows_fig_8b() {
    let fis = Fis::parse(shipped::ROAD_TYPE_SLOPE_FIS).unwrap();
    assert_eq!(fis.inputs()[1].name, "slope");
    approx::assert_abs_diff_eq!(term(&fis, 1, "positive", 20.0), 1.0, epsilon = 1e-12);
    approx::assert_abs_diff_eq!(term(&fis, 1, "zero", 0.0), 1.0, epsilon = 1e-12);
    approx::assert_abs_diff_eq!(term(&fis, 1, "negative", -5.0), 1.0, epsilon = 1e-12);
    let p = PaperFuzzyParams {
        road_input: RoadInput::Slope,
        ..PaperFuzzyParams::default()
    };
    let mut c = PaperFuzzy::new(&p).unwrap();
    // Positive slope (zone A) → dry; zero or negative → the adhesion decides.
    approx::assert_abs_diff_eq!(c.road_type(0.2, 20.0), 0.7, epsilon = 1e-3);
    approx::assert_abs_diff_eq!(c.road_type(0.2, 0.0), 0.45, epsilon = 2e-3);
    approx::assert_abs_diff_eq!(c.road_type(0.05, -3.0), 0.35, epsilon = 2e-3);
}

#[test]
fn pressure_block_follows_fig_11() {
    let mut c = PaperFuzzy::new(&PaperFuzzyParams::default()).unwrap();
    // (a) positive error: high pressure.
    assert!(c.pressure_block_bar(0.1, 0.0) > 60.0);
    // (b) large negative error: zero pressure.
    approx::assert_abs_diff_eq!(c.pressure_block_bar(-0.5, 0.0), 0.0, epsilon = 1e-9);
    // (c)/(d) slightly negative error: a little pressure if the error is shrinking, none if growing.
    let n_p = c.pressure_block_bar(-0.08, 0.05);
    let n_z = c.pressure_block_bar(-0.08, 0.0);
    let n_n = c.pressure_block_bar(-0.08, -0.05);
    assert!(n_p > n_z && n_z > n_n, "{n_p} {n_z} {n_n}");
    // (e)/(f) zero error: more with de positive than with de negative.
    let z_p = c.pressure_block_bar(0.0, 0.05);
    let z_n = c.pressure_block_bar(0.0, -0.05);
    assert!(z_p > z_n, "{z_p} {z_n}");
    // Monotone in e at de = 0 from −0.3 up to the peak of P (to 0.1 bar: the 101-point centroid
    // wobbles by a few hundredths where two terms overlap). Above 0.06 only H fires, clipped
    // lower, and its centroid drifts by about 1 bar.
    let mut last = -1.0;
    for i in 0..=18 {
        let e = -0.3 + 0.02 * f64::from(i);
        let p = c.pressure_block_bar(e, 0.0);
        assert!(p >= last - 0.1, "e = {e}: {p} < {last}");
        last = p;
    }
}
