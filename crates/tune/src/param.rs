//! The search space: membership-function parameters as a point of ℝⁿ, every point valid.
//!
//! For a tuned term with starting parameters `x0` (a `trimf` or a `trapmf`) on a variable with
//! range `[lo, hi]`, the candidate `u` (one coordinate per parameter) gives
//!
//! ```text
//! y_i = clamp(x0_i + spread · (hi − lo) · u_i, lo, hi),   then y sorted ascending
//! ```
//!
//! so that every candidate's feet are ordered and inside the range whatever `u` is (a non-finite
//! coordinate counts as 0). `u = 0` gives the starting systems back. Terms of other shapes are
//! left as they are.
//!
//! Optionally ([`Parameterisation::with_rules`]) the rule consequents of a system are tuned too:
//! one more coordinate per rule and output whose consequent names a term (index c0 of n terms),
//! giving `c = clamp(round(c0 + (n/2) · u), 1, n)`: always one of the output's terms. Rules
//! whose consequent is 0 (none) or negative (NOT) are left as they are.

use absbench_fuzzy::{Fis, MembershipFn};

/// Which of the two systems.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum System {
    /// The road-type block.
    Road,
    /// The pressure block.
    Pressure,
}

impl System {
    /// The name used in a spec's `tune` list (`road.…`, `pressure.…`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Road => "road",
            Self::Pressure => "pressure",
        }
    }
}

/// One variable of one system: an input or the output, by index.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct VarRef {
    /// The system.
    pub system: System,
    /// Whether it is the output.
    pub output: bool,
    /// Its index among the inputs (or outputs).
    pub index: usize,
}

/// One tuned term.
#[derive(Debug, Clone, PartialEq)]
struct TermSlot {
    var: VarRef,
    term: usize,
    type_name: &'static str,
    x0: Vec<f64>,
    lo: f64,
    hi: f64,
    /// Its first coordinate in `u`.
    offset: usize,
}

/// One tuned rule consequent.
#[derive(Debug, Clone, Copy, PartialEq)]
struct RuleSlot {
    system: System,
    rule: usize,
    output: usize,
    c0: i32,
    terms: i32,
    offset: usize,
}

/// The mapping from ℝⁿ to a (road type, pressure) pair of systems (module docs).
#[derive(Debug, Clone)]
pub struct Parameterisation {
    road: Fis,
    pressure: Fis,
    spread: f64,
    slots: Vec<TermSlot>,
    rules: Vec<RuleSlot>,
    dim: usize,
}

/// The variable called `name` (`system.variable`) in the two systems, if any.
#[must_use]
pub fn find_var(road: &Fis, pressure: &Fis, name: &str) -> Option<VarRef> {
    let (sys, var) = name.split_once('.')?;
    let (system, fis) = match sys {
        "road" => (System::Road, road),
        "pressure" => (System::Pressure, pressure),
        _ => return None,
    };
    if let Some(index) = fis.inputs().iter().position(|v| v.name == var) {
        return Some(VarRef {
            system,
            output: false,
            index,
        });
    }
    fis.outputs()
        .iter()
        .position(|v| v.name == var)
        .map(|index| VarRef {
            system,
            output: true,
            index,
        })
}

/// Every `system.variable` name of the two systems, for error messages.
#[must_use]
pub fn var_names(road: &Fis, pressure: &Fis) -> Vec<String> {
    let mut out = Vec::new();
    for (sys, fis) in [("road", road), ("pressure", pressure)] {
        for v in fis.inputs().iter().chain(fis.outputs()) {
            out.push(format!("{sys}.{}", v.name));
        }
    }
    out
}

fn variable(fis: &Fis, var: VarRef) -> &absbench_fuzzy::Variable {
    if var.output {
        &fis.outputs()[var.index]
    } else {
        &fis.inputs()[var.index]
    }
}

impl Parameterisation {
    /// The space of the `trimf`/`trapmf` terms of `vars` in `road` and `pressure`; each
    /// parameter moves by at most `spread` × its variable's range (`spread` > 0).
    #[must_use]
    pub fn new(road: Fis, pressure: Fis, vars: &[VarRef], spread: f64) -> Self {
        let mut slots = Vec::new();
        let mut dim = 0;
        for &var in vars {
            let fis = match var.system {
                System::Road => &road,
                System::Pressure => &pressure,
            };
            let v = variable(fis, var);
            let [lo, hi] = v.range;
            for (term, t) in v.terms.iter().enumerate() {
                if !matches!(
                    t.mf,
                    MembershipFn::Trimf { .. } | MembershipFn::Trapmf { .. }
                ) {
                    continue;
                }
                let x0 = t.mf.params();
                let n = x0.len();
                slots.push(TermSlot {
                    var,
                    term,
                    type_name: t.mf.type_name(),
                    x0,
                    lo,
                    hi,
                    offset: dim,
                });
                dim += n;
            }
        }
        Self {
            road,
            pressure,
            spread,
            slots,
            rules: Vec::new(),
            dim,
        }
    }

    /// The same space with the rule consequents of `systems` tuned as well (module docs); their
    /// coordinates follow the membership functions'.
    #[must_use]
    pub fn with_rules(mut self, systems: &[System]) -> Self {
        for &system in systems {
            if self.rules.iter().any(|r| r.system == system) {
                continue;
            }
            let fis = match system {
                System::Road => &self.road,
                System::Pressure => &self.pressure,
            };
            for (rule, r) in fis.rules().iter().enumerate() {
                for (output, &c0) in r.consequents.iter().enumerate() {
                    let terms = fis.outputs()[output].terms.len() as i32;
                    if c0 > 0 && terms > 1 {
                        self.rules.push(RuleSlot {
                            system,
                            rule,
                            output,
                            c0,
                            terms,
                            offset: self.dim,
                        });
                        self.dim += 1;
                    }
                }
            }
        }
        self
    }

    /// The consequent of every tuned rule at `u`: (system, rule index, output index, term, 1-based).
    #[must_use]
    pub fn rule_consequents(&self, u: &[f64]) -> Vec<(System, usize, usize, i32)> {
        self.rules
            .iter()
            .map(|r| {
                let ui = u
                    .get(r.offset)
                    .copied()
                    .filter(|x| x.is_finite())
                    .unwrap_or(0.0);
                let n = f64::from(r.terms);
                let c = (f64::from(r.c0) + 0.5 * n * ui).round().clamp(1.0, n);
                // In [1, n] by the clamp: the cast is exact.
                (r.system, r.rule, r.output, c as i32)
            })
            .collect()
    }

    /// The number of coordinates n.
    #[must_use]
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The starting systems (road type, pressure).
    #[must_use]
    pub fn base(&self) -> (&Fis, &Fis) {
        (&self.road, &self.pressure)
    }

    /// The parameters of every tuned term at `u`: (variable, term index, parameters).
    #[must_use]
    pub fn term_params(&self, u: &[f64]) -> Vec<(VarRef, usize, Vec<f64>)> {
        self.slots
            .iter()
            .map(|s| {
                let mut y: Vec<f64> =
                    s.x0.iter()
                        .enumerate()
                        .map(|(i, &x0)| {
                            let ui = u.get(s.offset + i).copied().unwrap_or(0.0);
                            let ui = if ui.is_finite() { ui } else { 0.0 };
                            (x0 + self.spread * (s.hi - s.lo) * ui).clamp(s.lo, s.hi)
                        })
                        .collect();
                y.sort_by(f64::total_cmp);
                (s.var, s.term, y)
            })
            .collect()
    }

    /// The systems (road type, pressure) at `u`.
    ///
    /// # Errors
    ///
    /// A message if a system does not validate (never for this mapping: every term it makes is
    /// ordered and inside its range).
    pub fn decode(&self, u: &[f64]) -> Result<(Fis, Fis), String> {
        let mut road = self.road.parts().clone();
        let mut pressure = self.pressure.parts().clone();
        for ((var, term, y), slot) in self.term_params(u).into_iter().zip(&self.slots) {
            let parts = match var.system {
                System::Road => &mut road,
                System::Pressure => &mut pressure,
            };
            let n_inputs = parts.inputs.len();
            let v = if var.output {
                &mut parts.outputs[var.index]
            } else {
                &mut parts.inputs[var.index]
            };
            v.terms[term].mf = MembershipFn::from_name(slot.type_name, &y, n_inputs)
                .map_err(|e| format!("term {}: {e:?}", v.terms[term].name))?;
        }
        for (system, rule, output, c) in self.rule_consequents(u) {
            let parts = match system {
                System::Road => &mut road,
                System::Pressure => &mut pressure,
            };
            parts.rules[rule].consequents[output] = c;
        }
        let road = Fis::new(road).map_err(|e| format!("road-type system: {e}"))?;
        let pressure = Fis::new(pressure).map_err(|e| format!("pressure system: {e}"))?;
        Ok((road, pressure))
    }

    /// The range `[lo, hi]` of each tuned term's variable, in the order of [`Self::term_params`].
    #[must_use]
    pub fn term_ranges(&self) -> Vec<[f64; 2]> {
        self.slots.iter().map(|s| [s.lo, s.hi]).collect()
    }
}
