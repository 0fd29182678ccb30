//! Defuzzification of a sampled Mamdani output set: centroid, bisector, mean / smallest /
//! largest of maximum, with MATLAB's `defuzz` conventions.

use crate::DefuzzMethod;

/// Defuzzifies the aggregated set `mu` sampled at `x` (the part of the grid where it may be
/// non-zero; the rest is exactly 0). `mid` is the result for an empty set.
pub(crate) fn defuzz(method: DefuzzMethod, x: &[f64], mu: &[f64], mid: f64) -> f64 {
    match method {
        DefuzzMethod::Centroid => {
            let mut num = 0.0;
            let mut den = 0.0;
            for (&xi, &m) in x.iter().zip(mu) {
                num += xi * m;
                den += m;
            }
            if den == 0.0 { mid } else { num / den }
        }
        DefuzzMethod::Bisector => {
            let mut total = 0.0;
            for &m in mu {
                total += m;
            }
            if total == 0.0 {
                return mid;
            }
            let half = total / 2.0;
            let mut acc = 0.0;
            for (&xi, &m) in x.iter().zip(mu) {
                acc += m;
                if acc >= half {
                    return xi;
                }
            }
            x[x.len() - 1]
        }
        DefuzzMethod::Mom | DefuzzMethod::Som | DefuzzMethod::Lom => {
            let mut max = 0.0f64;
            for &m in mu {
                if m > max {
                    max = m;
                }
            }
            if max == 0.0 {
                return mid;
            }
            match method {
                DefuzzMethod::Mom => {
                    let mut sum = 0.0;
                    let mut count = 0.0;
                    for (&xi, &m) in x.iter().zip(mu) {
                        if m == max {
                            sum += xi;
                            count += 1.0;
                        }
                    }
                    sum / count
                }
                DefuzzMethod::Som => {
                    let mut best = f64::NAN;
                    for (&xi, &m) in x.iter().zip(mu) {
                        if m == max && (best.is_nan() || xi.abs() < best.abs()) {
                            best = xi;
                        }
                    }
                    best
                }
                _ => {
                    let mut best = f64::NAN;
                    for (&xi, &m) in x.iter().zip(mu) {
                        if m == max && (best.is_nan() || xi.abs() > best.abs()) {
                            best = xi;
                        }
                    }
                    best
                }
            }
        }
        // Not reachable for a validated Mamdani system; Sugeno never comes here.
        DefuzzMethod::Wtaver | DefuzzMethod::Wtsum => mid,
    }
}
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defuzz_methods_on_a_plateau() {
        let x = [-2.0, -1.0, 0.0, 1.0, 2.0, 3.0];
        let mu = [0.0, 0.5, 1.0, 1.0, 1.0, 0.2];
        assert_eq!(defuzz(DefuzzMethod::Mom, &x, &mu, 9.0), 1.0);
        assert_eq!(defuzz(DefuzzMethod::Som, &x, &mu, 9.0), 0.0);
        assert_eq!(defuzz(DefuzzMethod::Lom, &x, &mu, 9.0), 2.0);
        // total 3.7, half 1.85: running sums 0, 0.5, 1.5, 2.5 -> x = 1.
        assert_eq!(defuzz(DefuzzMethod::Bisector, &x, &mu, 9.0), 1.0);
        let c = defuzz(DefuzzMethod::Centroid, &x, &mu, 9.0);
        assert!((c - (-0.5 + 0.0 + 1.0 + 2.0 + 0.6) / 3.7).abs() < 1e-15);
        let zero = [0.0; 6];
        for m in [
            DefuzzMethod::Centroid,
            DefuzzMethod::Bisector,
            DefuzzMethod::Som,
        ] {
            assert_eq!(defuzz(m, &x, &zero, 9.0), 9.0);
        }
    }

    #[test]
    fn som_lom_pick_by_absolute_value() {
        let x = [-3.0, -1.0, 2.0];
        let mu = [1.0, 1.0, 1.0];
        assert_eq!(defuzz(DefuzzMethod::Som, &x, &mu, 0.0), -1.0);
        assert_eq!(defuzz(DefuzzMethod::Lom, &x, &mu, 0.0), -3.0);
    }
}
