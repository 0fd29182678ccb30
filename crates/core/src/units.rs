//! Unit conversions, used only at the edges (scenario files, command line, plots).
//!
//! Inside the code every quantity is in SI base units with a unit suffix on its name.

/// Pascals per bar.
pub const BAR_TO_PA: f64 = 1.0e5;
/// Standard gravity, m/s².
pub const G_MPS2: f64 = 9.806_65;

/// km/h → m/s.
#[must_use]
pub fn kph_to_mps(kph: f64) -> f64 {
    kph / 3.6
}

/// m/s → km/h.
#[must_use]
pub fn mps_to_kph(mps: f64) -> f64 {
    mps * 3.6
}

/// bar → Pa.
#[must_use]
pub fn bar_to_pa(bar: f64) -> f64 {
    bar * BAR_TO_PA
}

/// Pa → bar.
#[must_use]
pub fn pa_to_bar(pa: f64) -> f64 {
    pa / BAR_TO_PA
}

/// N·m/bar → N·m/Pa.
#[must_use]
pub fn nm_per_bar_to_nm_per_pa(nm_per_bar: f64) -> f64 {
    nm_per_bar / BAR_TO_PA
}

/// rpm → rad/s.
#[must_use]
pub fn rpm_to_rad_s(rpm: f64) -> f64 {
    rpm * std::f64::consts::TAU / 60.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips() {
        assert!((mps_to_kph(kph_to_mps(97.92)) - 97.92).abs() < 1e-12);
        assert!((kph_to_mps(97.92) - 27.2).abs() < 1e-12);
        assert_eq!(pa_to_bar(bar_to_pa(15.0)), 15.0);
        assert_eq!(nm_per_bar_to_nm_per_pa(15.0), 15.0e-5);
        assert!((rpm_to_rad_s(60.0) - std::f64::consts::TAU).abs() < 1e-12);
    }
}
