//! Membership functions: MATLAB's built-in shapes plus Sugeno's constant and linear outputs.
//!
//! Every formula is written in the same arithmetic order as the reference implementation
//! (MATLAB's documented definitions, as evaluated by the MATLAB-convention oracle), so that results
//! agree to the last few bits, not only to a tolerance.

use std::fmt;

/// A membership function (MF) and its parameters, in MATLAB's parameter order.
///
/// Input and Mamdani output terms use the shapes; [`MembershipFn::Constant`] and
/// [`MembershipFn::Linear`] are only legal as Sugeno output terms.
#[derive(Debug, Clone, PartialEq)]
pub enum MembershipFn {
    /// `trimf [a b c]`: `max(0, min(min(1, (x−a)/(b−a)), (c−x)/(c−b)))`, with `a ≤ b ≤ c`.
    /// Shoulders (`a = b` or `b = c`) equal 1 at the shoulder.
    Trimf {
        /// Left foot.
        a: f64,
        /// Peak.
        b: f64,
        /// Right foot.
        c: f64,
    },
    /// `trapmf [a b c d]`: `max(0, min(min(1, (x−a)/(b−a)), (d−x)/(d−c)))`, with `a ≤ b ≤ c ≤ d`.
    Trapmf {
        /// Left foot.
        a: f64,
        /// Left shoulder.
        b: f64,
        /// Right shoulder.
        c: f64,
        /// Right foot.
        d: f64,
    },
    /// `gaussmf [sigma c]`: `exp(−(x−c)² / (2σ²))`, σ ≠ 0.
    Gaussmf {
        /// Standard deviation σ.
        sigma: f64,
        /// Centre.
        c: f64,
    },
    /// `gauss2mf [sigma1 c1 sigma2 c2]`: left Gaussian flank for `x ≤ c1`, right flank for
    /// `x > c2`, the product of both (1 between the centres when `c1 ≤ c2`).
    Gauss2mf {
        /// Left flank σ.
        sigma1: f64,
        /// Left flank centre.
        c1: f64,
        /// Right flank σ.
        sigma2: f64,
        /// Right flank centre.
        c2: f64,
    },
    /// `gbellmf [a b c]`: `1 / (1 + |(x−c)/a|^(2b))`, a ≠ 0.
    Gbellmf {
        /// Width.
        a: f64,
        /// Slope exponent.
        b: f64,
        /// Centre.
        c: f64,
    },
    /// `sigmf [a c]`: `1 / (1 + exp(−a(x−c)))`.
    Sigmf {
        /// Slope.
        a: f64,
        /// Crossover point.
        c: f64,
    },
    /// `dsigmf [a1 c1 a2 c2]`: `max(0, min(1, sig(a1,c1) − sig(a2,c2)))`.
    Dsigmf {
        /// First slope.
        a1: f64,
        /// First crossover.
        c1: f64,
        /// Second slope.
        a2: f64,
        /// Second crossover.
        c2: f64,
    },
    /// `psigmf [a1 c1 a2 c2]`: `sig(a1,c1) · sig(a2,c2)`.
    Psigmf {
        /// First slope.
        a1: f64,
        /// First crossover.
        c1: f64,
        /// Second slope.
        a2: f64,
        /// Second crossover.
        c2: f64,
    },
    /// `pimf [a b c d]`: an S-curve rising from `a` to `b`, 1 up to `c`, a Z-curve down to `d`.
    Pimf {
        /// Left foot.
        a: f64,
        /// Left shoulder.
        b: f64,
        /// Right shoulder.
        c: f64,
        /// Right foot.
        d: f64,
    },
    /// `smf [a b]`: spline S-curve, 0 for `x ≤ a`, 1 for `x ≥ b` (a step at `(a+b)/2` when
    /// `a ≥ b`, as in MATLAB).
    Smf {
        /// Foot.
        a: f64,
        /// Shoulder.
        b: f64,
    },
    /// `zmf [a b]`: spline Z-curve, 1 for `x ≤ a`, 0 for `x ≥ b` (a step at `(a+b)/2` when
    /// `a ≥ b`, as in MATLAB).
    Zmf {
        /// Shoulder.
        a: f64,
        /// Foot.
        b: f64,
    },
    /// Sugeno `constant [c]`: the rule output is `c`.
    Constant {
        /// The output value.
        c: f64,
    },
    /// Sugeno `linear [a1 … an c]`: the rule output is `Σ aᵢ·xᵢ + c` (one coefficient per input,
    /// then the constant).
    Linear {
        /// `n` input coefficients followed by the constant term.
        coeffs: Vec<f64>,
    },
}

/// The logistic function as MATLAB writes it: `1 / (1 + exp(−a(x−c)))`.
#[inline]
/// Checks that the breakpoints of a piecewise MF are in order (`a <= b <= c [<= d]`).
fn ordered(name: &str, p: &[f64]) -> Result<(), MfError> {
    if p.windows(2).all(|w| w[0] <= w[1]) {
        return Ok(());
    }
    let letters = ["a", "b", "c", "d"][..p.len()].join(" <= ");
    let got: Vec<String> = p.iter().map(|x| x.to_string()).collect();
    Err(MfError::Invalid(format!(
        "{name} parameters must satisfy {letters}, got [{}]",
        got.join(" ")
    )))
}

fn sig(a: f64, c: f64, x: f64) -> f64 {
    1.0 / (1.0 + (-a * (x - c)).exp())
}

/// The Gaussian flank `exp(−(x−c)² / (2σ²))`.
#[inline]
fn gauss(sigma: f64, c: f64, x: f64) -> f64 {
    let d = x - c;
    ((-(d * d)) / (2.0 * (sigma * sigma))).exp()
}

impl MembershipFn {
    /// The MATLAB name of this shape (`"trimf"`, …, `"constant"`, `"linear"`).
    #[must_use]
    pub fn type_name(&self) -> &'static str {
        match self {
            Self::Trimf { .. } => "trimf",
            Self::Trapmf { .. } => "trapmf",
            Self::Gaussmf { .. } => "gaussmf",
            Self::Gauss2mf { .. } => "gauss2mf",
            Self::Gbellmf { .. } => "gbellmf",
            Self::Sigmf { .. } => "sigmf",
            Self::Dsigmf { .. } => "dsigmf",
            Self::Psigmf { .. } => "psigmf",
            Self::Pimf { .. } => "pimf",
            Self::Smf { .. } => "smf",
            Self::Zmf { .. } => "zmf",
            Self::Constant { .. } => "constant",
            Self::Linear { .. } => "linear",
        }
    }

    /// The parameters in MATLAB order (as written in a `.fis` file).
    #[must_use]
    pub fn params(&self) -> Vec<f64> {
        match self {
            Self::Trimf { a, b, c } | Self::Gbellmf { a, b, c } => vec![*a, *b, *c],
            Self::Trapmf { a, b, c, d } | Self::Pimf { a, b, c, d } => vec![*a, *b, *c, *d],
            Self::Gaussmf { sigma, c } => vec![*sigma, *c],
            Self::Gauss2mf {
                sigma1,
                c1,
                sigma2,
                c2,
            } => vec![*sigma1, *c1, *sigma2, *c2],
            Self::Sigmf { a, c } => vec![*a, *c],
            Self::Dsigmf { a1, c1, a2, c2 } | Self::Psigmf { a1, c1, a2, c2 } => {
                vec![*a1, *c1, *a2, *c2]
            }
            Self::Smf { a, b } | Self::Zmf { a, b } => vec![*a, *b],
            Self::Constant { c } => vec![*c],
            Self::Linear { coeffs } => coeffs.clone(),
        }
    }

    /// Builds a membership function from its MATLAB name and parameters.
    ///
    /// `num_inputs` is the number of system inputs (the length a `linear` term needs is
    /// `num_inputs + 1`). Returns a lowercase message on a wrong count, an unknown name, a
    /// non-finite parameter or an illegal ordering.
    pub fn from_name(name: &str, params: &[f64], num_inputs: usize) -> Result<Self, MfError> {
        let lname = name.to_ascii_lowercase();
        let want = match lname.as_str() {
            "trimf" | "gbellmf" => 3,
            "trapmf" | "gauss2mf" | "dsigmf" | "psigmf" | "pimf" => 4,
            "gaussmf" | "sigmf" | "smf" | "zmf" => 2,
            "constant" => 1,
            "linear" => num_inputs + 1,
            _ => return Err(MfError::Unknown(name.to_string())),
        };
        // Old MATLAB files pad every parameter vector of a variable with zeros to a common
        // length (e.g. `gbellmf [2 4 -4 0]`); MATLAB ignores the padding, and so do we.
        let mut params = params;
        while params.len() > want && params.last() == Some(&0.0) {
            params = &params[..params.len() - 1];
        }
        if params.len() != want {
            return Err(MfError::Invalid(format!(
                "{lname} takes {want} parameter{}, got {}",
                if want == 1 { "" } else { "s" },
                params.len()
            )));
        }
        if let Some(p) = params.iter().find(|p| !p.is_finite()) {
            return Err(MfError::Invalid(format!(
                "{lname} parameter {p} is not a finite number"
            )));
        }
        let p = params;
        let mf = match lname.as_str() {
            "trimf" => {
                ordered("trimf", p)?;
                Self::Trimf {
                    a: p[0],
                    b: p[1],
                    c: p[2],
                }
            }
            "trapmf" => {
                ordered("trapmf", p)?;
                Self::Trapmf {
                    a: p[0],
                    b: p[1],
                    c: p[2],
                    d: p[3],
                }
            }
            "gaussmf" => {
                if p[0] == 0.0 {
                    return Err(MfError::Invalid("gaussmf sigma must not be 0".into()));
                }
                Self::Gaussmf {
                    sigma: p[0],
                    c: p[1],
                }
            }
            "gauss2mf" => {
                if p[0] == 0.0 || p[2] == 0.0 {
                    return Err(MfError::Invalid("gauss2mf sigmas must not be 0".into()));
                }
                Self::Gauss2mf {
                    sigma1: p[0],
                    c1: p[1],
                    sigma2: p[2],
                    c2: p[3],
                }
            }
            "gbellmf" => {
                if p[0] == 0.0 {
                    return Err(MfError::Invalid("gbellmf width a must not be 0".into()));
                }
                Self::Gbellmf {
                    a: p[0],
                    b: p[1],
                    c: p[2],
                }
            }
            "sigmf" => Self::Sigmf { a: p[0], c: p[1] },
            "dsigmf" => Self::Dsigmf {
                a1: p[0],
                c1: p[1],
                a2: p[2],
                c2: p[3],
            },
            "psigmf" => Self::Psigmf {
                a1: p[0],
                c1: p[1],
                a2: p[2],
                c2: p[3],
            },
            "pimf" => {
                ordered("pimf", p)?;
                Self::Pimf {
                    a: p[0],
                    b: p[1],
                    c: p[2],
                    d: p[3],
                }
            }
            "smf" => Self::Smf { a: p[0], b: p[1] },
            "zmf" => Self::Zmf { a: p[0], b: p[1] },
            "constant" => Self::Constant { c: p[0] },
            _ => Self::Linear { coeffs: p.to_vec() },
        };
        Ok(mf)
    }

    /// `true` for the Sugeno output kinds (`constant`, `linear`).
    #[must_use]
    pub fn is_sugeno_output(&self) -> bool {
        matches!(self, Self::Constant { .. } | Self::Linear { .. })
    }

    /// The membership degree of `x` (in `[0, 1]` for the shapes; `NaN` for a `NaN` input; the
    /// limit for `±∞`).
    ///
    /// For [`MembershipFn::Constant`] this is the constant and for [`MembershipFn::Linear`] it is
    /// `NaN` (a linear output needs every input: use [`MembershipFn::sugeno_value`]).
    #[must_use]
    #[inline(always)]
    pub fn eval(&self, x: f64) -> f64 {
        if x.is_nan() {
            return f64::NAN;
        }
        match *self {
            Self::Trimf { a, b, c } => {
                if x < a || x > c {
                    // The formula gives exactly 0 here; skip its two divisions.
                    return 0.0;
                }
                // f64::min ignores a NaN operand, as Octave's and MATLAB's min do: the 0/0 of a
                // shoulder at x = a = b gives 1.
                0.0f64.max(1.0f64.min((x - a) / (b - a)).min((c - x) / (c - b)))
            }
            Self::Trapmf { a, b, c, d } => {
                if x < a || x > d {
                    return 0.0;
                }
                0.0f64.max(1.0f64.min((x - a) / (b - a)).min((d - x) / (d - c)))
            }
            Self::Gaussmf { sigma, c } => gauss(sigma, c, x),
            Self::Gauss2mf {
                sigma1,
                c1,
                sigma2,
                c2,
            } => {
                let f1 = if x <= c1 { gauss(sigma1, c1, x) } else { 1.0 };
                let f2 = if x <= c2 { 1.0 } else { gauss(sigma2, c2, x) };
                f1 * f2
            }
            Self::Gbellmf { a, b, c } => 1.0 / (1.0 + ((x - c) / a).abs().powf(2.0 * b)),
            Self::Sigmf { a, c } => sig(a, c, x),
            Self::Dsigmf { a1, c1, a2, c2 } => {
                0.0f64.max(1.0f64.min(sig(a1, c1, x) - sig(a2, c2, x)))
            }
            Self::Psigmf { a1, c1, a2, c2 } => {
                // `1/(1+e1) * 1/(1+e2)`, evaluated left to right.
                (1.0 / (1.0 + (-a1 * (x - c1)).exp())) / (1.0 + (-a2 * (x - c2)).exp())
            }
            Self::Pimf { a, b, c, d } => {
                if a >= b || c >= d {
                    // Degenerate feet: MATLAB's definition, smf(x, [a b]) · zmf(x, [c d]).
                    Self::Smf { a, b }.eval(x) * Self::Zmf { a: c, b: d }.eval(x)
                } else if x <= a {
                    0.0
                } else if x <= (a + b) / 2.0 {
                    let t = (x - a) / (b - a);
                    2.0 * (t * t)
                } else if x < b {
                    let t = (x - b) / (b - a);
                    1.0 - 2.0 * (t * t)
                } else if x <= c {
                    1.0
                } else if x <= (c + d) / 2.0 {
                    let t = (x - c) / (d - c);
                    1.0 - 2.0 * (t * t)
                } else if x < d {
                    let t = (x - d) / (d - c);
                    2.0 * (t * t)
                } else {
                    0.0
                }
            }
            Self::Smf { a, b } => {
                if a >= b {
                    // MATLAB's smf: a step at the midpoint when the feet are not ordered.
                    if x >= (a + b) / 2.0 { 1.0 } else { 0.0 }
                } else if x <= a {
                    0.0
                } else if x <= (a + b) / 2.0 {
                    let t = (x - a) / (b - a);
                    2.0 * (t * t)
                } else if x < b {
                    let t = (x - b) / (b - a);
                    1.0 - 2.0 * (t * t)
                } else {
                    1.0
                }
            }
            Self::Zmf { a, b } => {
                if a >= b {
                    if x <= (a + b) / 2.0 { 1.0 } else { 0.0 }
                } else if x <= a {
                    1.0
                } else if x <= (a + b) / 2.0 {
                    let t = (x - a) / (b - a);
                    1.0 - 2.0 * (t * t)
                } else if x < b {
                    let t = (x - b) / (b - a);
                    2.0 * (t * t)
                } else {
                    0.0
                }
            }
            Self::Constant { c } => c,
            Self::Linear { .. } => f64::NAN,
        }
    }

    /// The Sugeno rule output for the crisp `inputs`: the constant, or `Σ aᵢ·xᵢ + c` summed in
    /// input order. For a shape this is `NaN`.
    ///
    /// Does not allocate. A `linear` term with fewer coefficients than `inputs.len() + 1` uses
    /// only the inputs it has coefficients for (cannot happen for a validated [`crate::Fis`]).
    #[must_use]
    pub fn sugeno_value(&self, inputs: &[f64]) -> f64 {
        match self {
            Self::Constant { c } => *c,
            Self::Linear { coeffs } => {
                let (c, a) = coeffs.split_last().map_or((0.0, &[][..]), |(c, a)| (*c, a));
                let mut s = 0.0;
                for (ai, xi) in a.iter().zip(inputs) {
                    s += ai * xi;
                }
                s + c
            }
            _ => f64::NAN,
        }
    }
}

impl fmt::Display for MembershipFn {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} [", self.type_name())?;
        for (i, p) in self.params().iter().enumerate() {
            if i > 0 {
                f.write_str(" ")?;
            }
            f.write_str(&crate::write::fmt_num(*p))?;
        }
        f.write_str("]")
    }
}

/// Why [`MembershipFn::from_name`] rejected a definition.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum MfError {
    /// Not a MATLAB built-in name.
    Unknown(String),
    /// Wrong parameter count or illegal values (the message says which).
    Invalid(String),
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mf(name: &str, p: &[f64]) -> MembershipFn {
        MembershipFn::from_name(name, p, 2).unwrap()
    }

    #[test]
    fn trimf_values_and_shoulders() {
        let t = mf("trimf", &[0.0, 1.0, 3.0]);
        assert_eq!(t.eval(-1.0), 0.0);
        assert_eq!(t.eval(0.5), 0.5);
        assert_eq!(t.eval(1.0), 1.0);
        assert_eq!(t.eval(2.0), 0.5);
        assert_eq!(t.eval(3.0), 0.0);
        let left = mf("trimf", &[0.0, 0.0, 2.0]);
        assert_eq!(left.eval(0.0), 1.0);
        assert_eq!(left.eval(-0.1), 0.0);
        assert_eq!(left.eval(1.0), 0.5);
        let right = mf("trimf", &[0.0, 2.0, 2.0]);
        assert_eq!(right.eval(2.0), 1.0);
        assert_eq!(right.eval(2.1), 0.0);
        let spike = mf("trimf", &[1.0, 1.0, 1.0]);
        assert_eq!(spike.eval(1.0), 1.0);
        assert_eq!(spike.eval(1.5), 0.0);
        assert_eq!(t.eval(f64::INFINITY), 0.0);
        assert_eq!(t.eval(f64::NEG_INFINITY), 0.0);
    }

    #[test]
    fn paper_slip_terms_match_the_text() {
        // docs/model.md §3: slip 0.4 -> zero 0, mid 0.67, high 0.5.
        let zero = mf("trapmf", &[0.0, 0.0, 0.02, 0.08]);
        let mid = mf("trimf", &[0.02, 0.20, 0.80]);
        let high = mf("trapmf", &[0.20, 0.60, 1.0, 1.0]);
        assert_eq!(zero.eval(0.4), 0.0);
        assert!((mid.eval(0.4) - 0.4 / 0.6).abs() < 1e-12);
        assert!((high.eval(0.4) - 0.5).abs() < 1e-12);
        assert_eq!(high.eval(1.0), 1.0);
    }

    #[test]
    fn smooth_shapes() {
        assert_eq!(mf("gaussmf", &[2.0, 5.0]).eval(5.0), 1.0);
        assert!((mf("gaussmf", &[2.0, 5.0]).eval(7.0) - (-0.5f64).exp()).abs() < 1e-15);
        assert_eq!(mf("gbellmf", &[2.0, 4.0, 6.0]).eval(6.0), 1.0);
        assert!((mf("gbellmf", &[2.0, 4.0, 6.0]).eval(8.0) - 0.5).abs() < 1e-15);
        assert_eq!(mf("sigmf", &[2.0, 4.0]).eval(4.0), 0.5);
        let g2 = mf("gauss2mf", &[1.0, 3.0, 2.0, 5.0]);
        assert_eq!(g2.eval(4.0), 1.0);
        assert!((g2.eval(7.0) - (-0.5f64).exp()).abs() < 1e-15);
        let ps = mf("psigmf", &[2.0, 3.0, -5.0, 8.0]);
        assert!((ps.eval(3.0) - 0.5 / (1.0 + (-5.0f64 * 5.0).exp())).abs() < 1e-15);
        let ds = mf("dsigmf", &[5.0, 2.0, 5.0, 7.0]);
        assert!(ds.eval(4.5) > 0.99);
        assert_eq!(mf("dsigmf", &[5.0, 7.0, 5.0, 2.0]).eval(4.5), 0.0);
    }

    #[test]
    fn spline_shapes() {
        let s = mf("smf", &[1.0, 3.0]);
        assert_eq!(s.eval(1.0), 0.0);
        assert_eq!(s.eval(2.0), 0.5);
        assert_eq!(s.eval(3.0), 1.0);
        let z = mf("zmf", &[1.0, 3.0]);
        assert_eq!(z.eval(2.0), 0.5);
        assert_eq!(z.eval(3.5), 0.0);
        let step = mf("pimf", &[1.0, 1.0, 3.0, 3.0]);
        assert_eq!(
            (
                step.eval(0.9),
                step.eval(1.0),
                step.eval(3.0),
                step.eval(3.1)
            ),
            (0.0, 1.0, 1.0, 0.0)
        );
        let p = mf("pimf", &[0.0, 2.0, 4.0, 6.0]);
        assert_eq!(p.eval(1.0), 0.5);
        assert_eq!(p.eval(3.0), 1.0);
        assert_eq!(p.eval(5.0), 0.5);
        assert_eq!(p.eval(7.0), 0.0);
    }

    #[test]
    fn sugeno_outputs() {
        assert_eq!(mf("constant", &[3.5]).sugeno_value(&[1.0, 2.0]), 3.5);
        assert_eq!(
            mf("linear", &[1.0, 2.0, 0.5]).sugeno_value(&[1.0, 2.0]),
            5.5
        );
        assert!(mf("linear", &[1.0, 2.0, 0.5]).eval(1.0).is_nan());
    }

    #[test]
    fn rejects_bad_definitions() {
        assert!(matches!(
            MembershipFn::from_name("foomf", &[1.0], 1),
            Err(MfError::Unknown(_))
        ));
        assert!(matches!(
            MembershipFn::from_name("trimf", &[1.0, 2.0], 1),
            Err(MfError::Invalid(_))
        ));
        assert!(matches!(
            MembershipFn::from_name("trimf", &[3.0, 2.0, 1.0], 1),
            Err(MfError::Invalid(_))
        ));
        assert!(matches!(
            MembershipFn::from_name("linear", &[1.0, 2.0], 2),
            Err(MfError::Invalid(_))
        ));
        assert!(matches!(
            MembershipFn::from_name("gaussmf", &[0.0, 2.0], 2),
            Err(MfError::Invalid(_))
        ));
        assert!(matches!(
            MembershipFn::from_name("sigmf", &[f64::NAN, 2.0], 2),
            Err(MfError::Invalid(_))
        ));
        assert_eq!(
            MembershipFn::from_name("TRIMF", &[1.0, 2.0, 3.0], 1)
                .unwrap()
                .type_name(),
            "trimf"
        );
    }
}
