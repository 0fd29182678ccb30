//! The closed sets of inference methods, with their MATLAB names.

use std::fmt;

macro_rules! method_enum {
    ($(#[$doc:meta])* $name:ident { $($(#[$vdoc:meta])* $var:ident => $s:literal),+ $(,)? }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum $name {
            $($(#[$vdoc])* $var),+
        }

        impl $name {
            /// Every variant, in declaration order.
            pub const ALL: &'static [$name] = &[$($name::$var),+];

            /// The MATLAB name (as written in a `.fis` file).
            #[must_use]
            pub fn as_str(self) -> &'static str {
                match self {
                    $($name::$var => $s),+
                }
            }

            /// Parses a MATLAB name (ASCII case-insensitive); `None` when unknown.
            #[must_use]
            pub fn from_name(name: &str) -> Option<Self> {
                $(if name.eq_ignore_ascii_case($s) { return Some($name::$var); })+
                None
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.as_str())
            }
        }
    };
}

method_enum! {
    /// The kind of system: how rule consequents are represented and combined.
    FisType {
        /// Fuzzy consequents, aggregated and defuzzified over sampled output points.
        Mamdani => "mamdani",
        /// Constant or linear consequents combined by a weighted average or sum.
        Sugeno => "sugeno",
    }
}

method_enum! {
    /// The AND operator (t-norm) joining antecedents of an AND rule.
    AndMethod {
        /// `min(a, b)`.
        Min => "min",
        /// `a · b`.
        Prod => "prod",
    }
}

method_enum! {
    /// The OR operator (s-norm) joining antecedents of an OR rule.
    OrMethod {
        /// `max(a, b)`.
        Max => "max",
        /// Probabilistic OR, `a + b − a·b`.
        Probor => "probor",
        /// Plain sum `a + b` (not clamped; MATLAB's `sum` function as an OR method).
        Sum => "sum",
    }
}

method_enum! {
    /// The implication: how a rule's firing strength shapes its consequent set (Mamdani).
    ImpMethod {
        /// Clip: `min(w, µ(x))`.
        Min => "min",
        /// Scale: `w · µ(x)`.
        Prod => "prod",
    }
}

method_enum! {
    /// The aggregation of the implied rule sets of one output (Mamdani).
    AggMethod {
        /// Point-wise maximum.
        Max => "max",
        /// Point-wise sum (in rule order).
        Sum => "sum",
        /// Point-wise probabilistic OR (in rule order).
        Probor => "probor",
    }
}

method_enum! {
    /// Defuzzification: centroid … lom for Mamdani, wtaver / wtsum for Sugeno.
    DefuzzMethod {
        /// `Σ x·µ / Σ µ` over the output samples (a plain sum, MATLAB's definition).
        Centroid => "centroid",
        /// The first sample at which the running sum of µ reaches half the total.
        Bisector => "bisector",
        /// Mean of the samples where µ is maximal.
        Mom => "mom",
        /// Of the samples where µ is maximal, the one smallest in absolute value.
        Som => "som",
        /// Of the samples where µ is maximal, the one largest in absolute value.
        Lom => "lom",
        /// Sugeno: `Σ w·z / Σ w`.
        Wtaver => "wtaver",
        /// Sugeno: `Σ w·z`.
        Wtsum => "wtsum",
    }
}

impl DefuzzMethod {
    /// `true` for the Sugeno methods (`wtaver`, `wtsum`).
    #[must_use]
    pub fn is_sugeno(self) -> bool {
        matches!(self, Self::Wtaver | Self::Wtsum)
    }
}

method_enum! {
    /// How a rule joins its antecedents (`: 1` or `: 2` in a `.fis` rule line).
    Connection {
        /// `: 1`, joined with the [`AndMethod`].
        And => "and",
        /// `: 2`, joined with the [`OrMethod`].
        Or => "or",
    }
}

impl Connection {
    /// The `.fis` code: 1 for AND, 2 for OR.
    #[must_use]
    pub fn code(self) -> u8 {
        match self {
            Self::And => 1,
            Self::Or => 2,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for m in DefuzzMethod::ALL {
            assert_eq!(DefuzzMethod::from_name(m.as_str()), Some(*m));
        }
        for m in AggMethod::ALL {
            assert_eq!(AggMethod::from_name(m.as_str()), Some(*m));
        }
        assert_eq!(FisType::from_name("Mamdani"), Some(FisType::Mamdani));
        assert_eq!(AndMethod::from_name("einstein_product"), None);
        assert!(DefuzzMethod::Wtsum.is_sugeno());
        assert!(!DefuzzMethod::Lom.is_sugeno());
    }
}
