//! Validation of a fuzzy system's definition (for systems built in code; the parser checks
//! files as it reads them, naming the line).

use crate::{FisParts, FisType};

/// Checks a definition; the message names the first problem.
pub(crate) fn validate(p: &FisParts) -> Result<(), String> {
    let n_in = p.inputs.len();
    let n_out = p.outputs.len();
    let mamdani = p.kind == FisType::Mamdani;
    if mamdani == p.defuzz_method.is_sugeno() {
        return Err(format!(
            "defuzzification method '{}' does not suit a {} system",
            p.defuzz_method, p.kind
        ));
    }
    for (what, vars) in [("input", &p.inputs), ("output", &p.outputs)] {
        for v in vars.iter() {
            let [lo, hi] = v.range;
            if !lo.is_finite() || !hi.is_finite() {
                return Err(format!(
                    "{what} '{}': range bounds must be finite numbers",
                    v.name
                ));
            }
            if lo > hi {
                return Err(format!(
                    "{what} '{}': range [{lo} {hi}] has min > max",
                    v.name
                ));
            }
            for t in &v.terms {
                let sugeno_out = what == "output" && !mamdani;
                if t.mf.is_sugeno_output() != sugeno_out {
                    return Err(if sugeno_out {
                        format!(
                            "output '{}' term '{}': a sugeno output term must be constant or linear, not {}",
                            v.name,
                            t.name,
                            t.mf.type_name()
                        )
                    } else {
                        format!(
                            "{what} '{}' term '{}': {} is only allowed for sugeno outputs",
                            v.name,
                            t.name,
                            t.mf.type_name()
                        )
                    });
                }
                let params = t.mf.params();
                if let Err(e) = crate::MembershipFn::from_name(t.mf.type_name(), &params, n_in) {
                    let msg = match e {
                        crate::MfError::Unknown(n) => format!("unknown membership function '{n}'"),
                        crate::MfError::Invalid(m) => m,
                    };
                    return Err(format!("{what} '{}' term '{}': {msg}", v.name, t.name));
                }
            }
        }
    }
    for (i, r) in p.rules.iter().enumerate() {
        let n = i + 1;
        if r.antecedents.len() != n_in || r.consequents.len() != n_out {
            return Err(format!(
                "rule {n}: has {} antecedents and {} consequents, the system has {n_in} inputs and {n_out} outputs",
                r.antecedents.len(),
                r.consequents.len()
            ));
        }
        if !(r.weight >= 0.0 && r.weight <= 1.0) {
            return Err(format!("rule {n}: weight {} is not in [0, 1]", r.weight));
        }
        for (what, refs, vars) in [
            ("input", &r.antecedents, &p.inputs),
            ("output", &r.consequents, &p.outputs),
        ] {
            for (k, (&t, v)) in refs.iter().zip(vars.iter()).enumerate() {
                let idx = t.unsigned_abs() as usize;
                if idx > v.terms.len() {
                    return Err(format!(
                        "rule {n}: {what} {} ('{}') has no term {idx} (it has {})",
                        k + 1,
                        v.name,
                        v.terms.len()
                    ));
                }
                if what == "output" && t < 0 && !mamdani {
                    return Err(format!("rule {n}: a sugeno consequent cannot be negated"));
                }
            }
        }
    }
    Ok(())
}
