//! Numbers in messages: plain for ordinary magnitudes, exponent form for very large or small ones
//! (`1e300`, not 301 digits).

/// Formats `x` for a message: Rust's shortest round-trip form when `1e-4 <= |x| < 1e9` (or 0),
/// the exponent form (`1e300`, `-2.5e-12`) otherwise; `NaN`, `inf` and `-inf` as such.
///
/// ```
/// use absbench_sim::fmt_num;
/// assert_eq!(fmt_num(150.0), "150");
/// assert_eq!(fmt_num(0.25), "0.25");
/// assert_eq!(fmt_num(1e300), "1e300");
/// assert_eq!(fmt_num(1e-12), "1e-12");
/// assert_eq!(fmt_num(f64::NAN), "NaN");
/// ```
#[must_use]
pub fn fmt_num(x: f64) -> String {
    let a = x.abs();
    if !x.is_finite() || a == 0.0 || (1e-4..1e9).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}
