//! absbench-fuzzy: a type-1 fuzzy inference engine that reads and writes MATLAB `.fis` files and
//! gives the numbers of MATLAB's `evalfis`.
//!
//! - [`Fis`]: an immutable, `Send + Sync` fuzzy inference system (Mamdani or Sugeno, any number
//!   of inputs and outputs), loaded with [`Fis::parse`] / [`Fis::from_path`] or built from
//!   [`FisParts`] with [`Fis::new`], written back with [`Fis::to_fis_string`].
//! - [`Scratch`]: per-caller buffers, so that [`Fis::eval_into`] allocates nothing and one `Fis`
//!   can serve many threads.
//! - Membership functions ([`MembershipFn`]): every MATLAB built-in (`trimf`, `trapmf`,
//!   `gaussmf`, `gauss2mf`, `gbellmf`, `sigmf`, `dsigmf`, `psigmf`, `pimf`, `smf`, `zmf`) and the
//!   Sugeno outputs `constant` and `linear`.
//! - Methods: AND `min`/`prod`, OR `max`/`probor`/`sum`, implication `min`/`prod`, aggregation
//!   `max`/`sum`/`probor`, defuzzification `centroid`/`bisector`/`mom`/`som`/`lom` (Mamdani) and
//!   `wtaver`/`wtsum` (Sugeno).
//!
//! MATLAB's conventions (listed below), which this crate follows exactly:
//! a Mamdani output is sampled at 101 points (`linspace(min, max, 101)`, configurable with
//! [`Fis::with_points`]); the centroid is the plain discrete `Σ x·µ / Σ µ`; an output whose
//! aggregated set is empty (no rule fired) is the midpoint of its range; there is no firing
//! threshold, and inputs outside their range are evaluated as they are, not clamped.
//!
//! The rule firing strength is `weight · AND(µ…)` (or `OR`), where a negated antecedent
//! contributes `1 − µ` and a don't-care contributes nothing (MATLAB's `evalfis`). Sugeno
//! outputs are `Σ w·z / Σ w` (`wtaver`) or `Σ w·z` (`wtsum`) over the rules that fired.
//!
//! ```
//! use absbench_fuzzy::Fis;
//!
//! let fis = Fis::parse(
//!     "[System]\nName='demo'\nType='mamdani'\nNumInputs=1\nNumOutputs=1\nNumRules=2\n\
//!      AndMethod='min'\nOrMethod='max'\nImpMethod='min'\nAggMethod='max'\nDefuzzMethod='centroid'\n\
//!      [Input1]\nName='x'\nRange=[0 1]\nNumMFs=2\n\
//!      MF1='low':'trimf',[0 0 1]\nMF2='high':'trimf',[0 1 1]\n\
//!      [Output1]\nName='y'\nRange=[0 10]\nNumMFs=2\n\
//!      MF1='small':'trimf',[0 0 10]\nMF2='big':'trimf',[0 10 10]\n\
//!      [Rules]\n1, 1 (1) : 1\n2, 2 (1) : 1\n",
//! )?;
//! // The loop form: buffers made once, no allocation per call.
//! let mut scratch = fis.scratch();
//! let mut y = [0.0];
//! fis.eval_into(&[0.5], &mut scratch, &mut y);
//! assert!((y[0] - 5.0).abs() < 1e-12); // symmetric system
//! // The convenient form, and the file form round trip.
//! assert_eq!(fis.eval(&[0.5]), y.to_vec());
//! assert_eq!(Fis::parse(&fis.to_fis_string())?, fis);
//! # Ok::<(), absbench_fuzzy::FisError>(())
//! ```

mod defuzz;
mod error;
mod eval;
mod method;
mod mf;
mod parse;
mod validate;
mod write;

use std::path::Path;

pub use error::FisError;
pub use eval::Scratch;
pub use method::{AggMethod, AndMethod, Connection, DefuzzMethod, FisType, ImpMethod, OrMethod};
pub use mf::{MembershipFn, MfError};

/// The default number of output samples of a Mamdani system (MATLAB's `evalfis`).
pub const DEFAULT_POINTS: usize = 101;

/// One linguistic term of a variable: a name and its membership function.
#[derive(Debug, Clone, PartialEq)]
pub struct Term {
    /// The term name (for example `"dry"`).
    pub name: String,
    /// Its membership function.
    pub mf: MembershipFn,
}

/// An input or output variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// The variable name.
    pub name: String,
    /// `[min, max]` in the variable's own units, `min ≤ max`. For a Mamdani output it is the
    /// sampled universe; for an input it is informative only (inputs are never clamped).
    pub range: [f64; 2],
    /// The terms, in file order (rules refer to them by 1-based index).
    pub terms: Vec<Term>,
}

impl Variable {
    /// The midpoint of the range, `(min + max) / 2`.
    #[must_use]
    pub fn midpoint(&self) -> f64 {
        (self.range[0] + self.range[1]) / 2.0
    }
}

/// One rule, in MATLAB's numeric form.
///
/// Term references are 1-based term indices into the variable's [`Variable::terms`]; a negative
/// index `-k` means NOT term `k`; `0` means "don't care" (antecedent) or "no consequent for this
/// output".
#[derive(Debug, Clone, PartialEq)]
pub struct Rule {
    /// One entry per input.
    pub antecedents: Vec<i32>,
    /// One entry per output.
    pub consequents: Vec<i32>,
    /// Rule weight in `[0, 1]`; multiplies the firing strength.
    pub weight: f64,
    /// How the antecedents are joined.
    pub connection: Connection,
}

/// Everything that defines a fuzzy system, as plain data: build one in code and pass it to
/// [`Fis::new`], or get one back from [`Fis::parts`] to modify a loaded system.
#[derive(Debug, Clone, PartialEq)]
pub struct FisParts {
    /// System name.
    pub name: String,
    /// Mamdani or Sugeno.
    pub kind: FisType,
    /// AND operator.
    pub and_method: AndMethod,
    /// OR operator.
    pub or_method: OrMethod,
    /// Implication (Mamdani; written to files but unused by Sugeno).
    pub imp_method: ImpMethod,
    /// Aggregation (Mamdani; written to files but unused by Sugeno).
    pub agg_method: AggMethod,
    /// Defuzzification; must suit `kind`.
    pub defuzz_method: DefuzzMethod,
    /// Input variables.
    pub inputs: Vec<Variable>,
    /// Output variables.
    pub outputs: Vec<Variable>,
    /// Rules.
    pub rules: Vec<Rule>,
}

/// An immutable fuzzy inference system, ready to evaluate. `Send + Sync`: share it (for example
/// in an `Arc`) and give each caller its own [`Scratch`].
#[derive(Debug, Clone)]
pub struct Fis {
    parts: FisParts,
    points: usize,
    plan: eval::Plan,
}

impl PartialEq for Fis {
    /// Two systems are equal when their definitions are; the number of output samples (not part
    /// of a `.fis` file) is not compared.
    fn eq(&self, other: &Self) -> bool {
        self.parts == other.parts
    }
}

impl Fis {
    /// Validates `parts` and prepares the system for evaluation (with [`DEFAULT_POINTS`]
    /// output samples).
    ///
    /// # Errors
    /// [`FisError::Invalid`] naming the first inconsistency: a range with `min > max` or a
    /// non-finite bound, a membership function that does not suit the system type, a rule with
    /// the wrong number of entries, a term index out of range, a weight outside `[0, 1]`, a
    /// negated Sugeno consequent, or a defuzzification method that does not suit the type.
    pub fn new(parts: FisParts) -> Result<Self, FisError> {
        validate::validate(&parts).map_err(FisError::Invalid)?;
        let plan = eval::Plan::build(&parts, DEFAULT_POINTS);
        Ok(Self {
            parts,
            points: DEFAULT_POINTS,
            plan,
        })
    }

    /// Parses MATLAB `.fis` text (LF or CRLF line ends, with or without a `Version=` line).
    ///
    /// # Errors
    /// A [`FisError`] that names the line and the problem: a missing section, counts that do not
    /// match, an unknown MF or method, a wrong number of parameters, a rule naming a missing term,
    /// a range with `min > max`, a non-numeric field, an empty or binary input.
    pub fn parse(text: &str) -> Result<Self, FisError> {
        let parts = parse::parse(text)?;
        Self::new(parts)
    }

    /// Parses the raw bytes of a `.fis` file: UTF-8, or Latin-1 for other text; binary data
    /// (control bytes, invalid UTF-8 with them) is an error naming its line.
    ///
    /// # Errors
    /// As [`Fis::parse`], plus binary input.
    pub fn parse_bytes(bytes: &[u8]) -> Result<Self, FisError> {
        let text = parse::decode(bytes)?;
        Self::parse(&text)
    }

    /// Reads and parses a `.fis` file.
    ///
    /// # Errors
    /// [`FisError::Io`] when the file cannot be read; otherwise a [`FisError::File`] that names
    /// the file and wraps the parse error (which names the line).
    pub fn from_path(path: &Path) -> Result<Self, FisError> {
        let bytes = read_bounded(path, MAX_FIS_BYTES).map_err(|error| FisError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        let wrap = |error| FisError::File {
            path: path.to_path_buf(),
            error: Box::new(error),
        };
        Self::parse_bytes(&bytes).map_err(wrap)
    }

    /// The system as MATLAB `.fis` text; `Fis::parse(&fis.to_fis_string()) == Ok(fis)`.
    #[must_use]
    pub fn to_fis_string(&self) -> String {
        write::write(&self.parts)
    }

    /// The system name.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.parts.name
    }

    /// Mamdani or Sugeno.
    #[must_use]
    pub fn kind(&self) -> FisType {
        self.parts.kind
    }

    /// The full definition.
    #[must_use]
    pub fn parts(&self) -> &FisParts {
        &self.parts
    }

    /// The input variables.
    #[must_use]
    pub fn inputs(&self) -> &[Variable] {
        &self.parts.inputs
    }

    /// The output variables.
    #[must_use]
    pub fn outputs(&self) -> &[Variable] {
        &self.parts.outputs
    }

    /// The rules.
    #[must_use]
    pub fn rules(&self) -> &[Rule] {
        &self.parts.rules
    }

    /// The number of output samples used by Mamdani defuzzification (default 101).
    #[must_use]
    pub fn points(&self) -> usize {
        self.points
    }

    /// The same system with `n` output samples (MATLAB's `evalfis(…, numPoints)`).
    ///
    /// # Panics
    /// If `n < 2` (a caller bug; see [`Fis::try_with_points`] for a checked form).
    #[must_use]
    pub fn with_points(self, n: usize) -> Self {
        match self.try_with_points(n) {
            Ok(f) => f,
            Err(e) => panic!("{e}"),
        }
    }

    /// The same system with `n` output samples.
    ///
    /// # Errors
    /// [`FisError::Points`] when `n < 2` or `n > 1_000_000`.
    pub fn try_with_points(self, n: usize) -> Result<Self, FisError> {
        if !(2..=1_000_000).contains(&n) {
            return Err(FisError::Points(n));
        }
        let plan = eval::Plan::build(&self.parts, n);
        Ok(Self {
            parts: self.parts,
            points: n,
            plan,
        })
    }

    /// Buffers for [`Fis::eval_into`], sized for this system (and its number of points).
    #[must_use]
    pub fn scratch(&self) -> Scratch {
        self.plan.scratch()
    }

    /// Evaluates the system: `inputs` (one value per input variable) → `outputs` (one per output).
    ///
    /// Allocates nothing, performs no I/O and never fails for any `f64` input values:
    /// - if any input is `NaN`, every output is `NaN`;
    /// - `±∞` inputs are evaluated as limits of the membership functions (a Mamdani output then
    ///   stays inside its range; a Sugeno `linear` output may be infinite or `NaN`);
    /// - an output for which no rule fired is the midpoint of its range.
    ///
    /// # Panics
    /// If `inputs.len()` or `outputs.len()` does not match the system, or `scratch` was made by a
    /// system of another shape (caller bugs).
    pub fn eval_into(&self, inputs: &[f64], scratch: &mut Scratch, outputs: &mut [f64]) {
        assert_eq!(
            inputs.len(),
            self.parts.inputs.len(),
            "eval_into: wrong number of inputs"
        );
        assert_eq!(
            outputs.len(),
            self.parts.outputs.len(),
            "eval_into: wrong number of outputs"
        );
        self.plan.eval(&self.parts, inputs, scratch, outputs);
    }

    /// Evaluates the system into a new vector (allocates; for tests and tools).
    ///
    /// # Panics
    /// If `inputs.len()` is not the number of inputs.
    #[must_use]
    pub fn eval(&self, inputs: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.parts.outputs.len()];
        let mut s = self.scratch();
        self.eval_into(inputs, &mut s, &mut out);
        out
    }
}

/// The largest `.fis` file read, bytes (4 MiB; MATLAB's own files are a few kB).
pub const MAX_FIS_BYTES: u64 = 4 << 20;

/// Reads a regular file of at most `max` bytes (never a FIFO, a device or a folder).
fn read_bounded(path: &Path, max: u64) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    if !std::fs::metadata(path)?.is_file() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a regular file",
        ));
    }
    let mut buf = Vec::new();
    std::fs::File::open(path)?
        .take(max.saturating_add(1))
        .read_to_end(&mut buf)?;
    if buf.len() as u64 > max {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("larger than the limit of {max} bytes"),
        ));
    }
    Ok(buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_send_sync<T: Send + Sync>() {}

    const ONE: &str = "[System]\nName='one'\nType='mamdani'\nNumInputs=1\nNumOutputs=1\nNumRules=1\n\
        AndMethod='min'\nOrMethod='max'\nImpMethod='min'\nAggMethod='max'\nDefuzzMethod='centroid'\n\
        [Input1]\nName='x'\nRange=[0 1]\nNumMFs=1\nMF1='a':'trimf',[0 0.5 1]\n\
        [Output1]\nName='y'\nRange=[0 4]\nNumMFs=1\nMF1='b':'trimf',[0 1 2]\n[Rules]\n1, 1 (1) : 1\n";

    #[test]
    fn points_are_configurable_and_checked() {
        let fis = Fis::parse(ONE).unwrap();
        assert_eq!(fis.points(), DEFAULT_POINTS);
        // 5 points on [0 4]: x = 0..4, clipped triangle at 0.5 (x = 0.5) -> samples 0, 0.5, 0, 0, 0.
        let five = fis.clone().with_points(5);
        assert_eq!(five.eval(&[0.25]), vec![1.0]);
        assert!(matches!(
            fis.clone().try_with_points(1),
            Err(FisError::Points(1))
        ));
        assert_eq!(five, fis, "points are not part of the definition");
    }

    #[test]
    #[should_panic(expected = "number of output points")]
    fn with_points_panics_below_two() {
        let _ = Fis::parse(ONE).unwrap().with_points(0);
    }

    #[test]
    #[should_panic(expected = "scratch was made by a different system")]
    fn foreign_scratch_is_a_caller_bug() {
        let fis = Fis::parse(ONE).unwrap();
        let mut s = fis.clone().with_points(7).scratch();
        fis.eval_into(&[0.5], &mut s, &mut [0.0]);
    }

    #[test]
    #[should_panic(expected = "wrong number of inputs")]
    fn wrong_input_length_is_a_caller_bug() {
        let fis = Fis::parse(ONE).unwrap();
        let _ = fis.eval(&[0.5, 0.5]);
    }

    #[test]
    fn fis_is_send_and_sync() {
        assert_send_sync::<Fis>();
        assert_send_sync::<Scratch>();
    }
}
