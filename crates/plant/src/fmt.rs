//! Numbers in messages.

use std::fmt;

/// A number formatted for error messages: plain decimal for magnitudes in `[1e-4, 1e6)` (and for 0),
/// exponent form outside (`1e300`, `-2.5e-12`), so that an absurd input prints as a short number
/// instead of 300 digits. NaN and infinities print as `NaN`, `inf`, `-inf`. Both forms are the
/// shortest text that reads back to the same `f64`.
///
/// ```
/// use absbench_plant::fmt_num;
/// assert_eq!(fmt_num(1e300).to_string(), "1e300");
/// assert_eq!(fmt_num(-1e-12).to_string(), "-1e-12");
/// assert_eq!(fmt_num(0.0003).to_string(), "0.0003");
/// assert_eq!(fmt_num(3200.0).to_string(), "3200");
/// assert_eq!(format!("dt_s = {} s", fmt_num(1.5e-7)), "dt_s = 1.5e-7 s");
/// ```
#[must_use]
pub fn fmt_num(value: f64) -> FmtNum {
    FmtNum(value)
}

/// The [`std::fmt::Display`] wrapper that [`fmt_num`] returns (no allocation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FmtNum(pub f64);

impl fmt::Display for FmtNum {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        let a = x.abs();
        if x.is_finite() && x != 0.0 && !(1e-4..1e6).contains(&a) {
            write!(f, "{x:e}")
        } else {
            write!(f, "{x}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::fmt_num;

    #[test]
    fn exponent_form_only_for_large_and_small_magnitudes() {
        let s = |x: f64| fmt_num(x).to_string();
        assert_eq!(s(1e300), "1e300");
        assert_eq!(s(-1e300), "-1e300");
        assert_eq!(s(1e-12), "1e-12");
        assert_eq!(s(1e6), "1e6");
        assert_eq!(s(999_999.5), "999999.5");
        assert_eq!(s(1e-4), "0.0001");
        assert_eq!(s(9.9e-5), "9.9e-5");
        assert_eq!(s(0.0), "0");
        assert_eq!(s(-1.2), "-1.2");
        assert_eq!(s(f64::NAN), "NaN");
        assert_eq!(s(f64::INFINITY), "inf");
        assert_eq!(s(f64::NEG_INFINITY), "-inf");
        assert_eq!(s(f64::MAX), "1.7976931348623157e308");
        assert!(s(f64::MAX).parse::<f64>().unwrap() == f64::MAX);
    }
}
