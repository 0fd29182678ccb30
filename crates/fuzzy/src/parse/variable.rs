//! `[InputN]` / `[OutputN]` sections: a variable's name, range and terms.

use crate::{FisError, FisType, MembershipFn, MfError, Term, Variable};

use super::lex::{Entry, Section, count, number_list, string_value};

/// Parses `'name':'type',[params]`.
fn mf_entry(e: &Entry<'_>, num_inputs: usize) -> Result<Term, FisError> {
    let v = e.value.trim();
    let bad = |msg: &str| {
        FisError::parse(
            e.line,
            format!("{}: {msg}, expected 'name':'type',[params]", e.key),
        )
    };
    // The name: quoted (may contain ':' and ',') or bare up to ':'.
    let (name, rest) = if let Some(r) = v.strip_prefix('\'') {
        let mut end = None;
        let b = r.as_bytes();
        let mut i = 0;
        while i < b.len() {
            if b[i] == b'\'' {
                if i + 1 < b.len() && b[i + 1] == b'\'' {
                    i += 2;
                    continue;
                }
                end = Some(i);
                break;
            }
            i += 1;
        }
        let end = end.ok_or_else(|| bad("unterminated term name"))?;
        (r[..end].replace("''", "'"), r[end + 1..].trim_start())
    } else {
        let i = v.find(':').ok_or_else(|| bad("missing ':'"))?;
        (v[..i].trim().to_string(), &v[i..])
    };
    let rest = rest
        .strip_prefix(':')
        .ok_or_else(|| bad("missing ':' after the term name"))?
        .trim_start();
    let (ty, rest) = if let Some(r) = rest.strip_prefix('\'') {
        let end = r.find('\'').ok_or_else(|| bad("unterminated type name"))?;
        (&r[..end], r[end + 1..].trim_start())
    } else {
        let i = rest
            .find(',')
            .ok_or_else(|| bad("missing ',' before the parameters"))?;
        (rest[..i].trim(), &rest[i..])
    };
    let rest = rest
        .strip_prefix(',')
        .ok_or_else(|| bad("missing ',' before the parameters"))?;
    let params = number_list(e.line, &format!("{} parameters", e.key), rest)?;
    let mf = MembershipFn::from_name(ty.trim(), &params, num_inputs).map_err(|err| match err {
        MfError::Unknown(name) => FisError::UnknownMf { name, line: e.line },
        MfError::Invalid(msg) => FisError::parse(e.line, format!("term '{name}': {msg}")),
    })?;
    Ok(Term { name, mf })
}

pub(super) fn variable(
    sec: &Section<'_>,
    num_inputs: usize,
    output_of: Option<FisType>,
) -> Result<Variable, FisError> {
    let label = sec.kind.label();
    let name = string_value(sec.require("Name")?)?;
    let re = sec.require("Range")?;
    let r = number_list(re.line, "Range", re.value)?;
    if r.len() != 2 {
        return Err(FisError::parse(
            re.line,
            format!("Range must have 2 numbers [min max], found {}", r.len()),
        ));
    }
    if r[0] > r[1] {
        return Err(FisError::parse(
            re.line,
            format!("Range [{} {}] has min > max", r[0], r[1]),
        ));
    }
    let ne = sec.require("NumMFs")?;
    let n = count(ne)?;
    let mut terms: Vec<Option<(usize, Term)>> = (0..n).map(|_| None).collect();
    for e in &sec.entries {
        let k = e.key;
        let kb = k.as_bytes();
        // Byte-wise: a key may hold any UTF-8 (fuzz regression: "M\u{feff}" used to panic).
        if kb.len() > 2
            && kb[..2].eq_ignore_ascii_case(b"mf")
            && kb[2..].iter().all(u8::is_ascii_digit)
        {
            let idx: usize = k[2..].parse().unwrap_or(usize::MAX);
            if idx == 0 || idx > n {
                return Err(FisError::parse(
                    e.line,
                    format!("{k} in {label}, but NumMFs={n} (line {})", ne.line),
                ));
            }
            if let Some((first, _)) = &terms[idx - 1] {
                return Err(FisError::parse(
                    e.line,
                    format!("duplicate {k} in {label} (first at line {first})"),
                ));
            }
            let t = mf_entry(e, num_inputs)?;
            match output_of {
                Some(FisType::Sugeno) if !t.mf.is_sugeno_output() => {
                    return Err(FisError::parse(
                        e.line,
                        format!(
                            "term '{}': a sugeno output term must be 'constant' or 'linear', not '{}'",
                            t.name,
                            t.mf.type_name()
                        ),
                    ));
                }
                Some(FisType::Mamdani) | None if t.mf.is_sugeno_output() => {
                    return Err(FisError::parse(
                        e.line,
                        format!(
                            "term '{}': '{}' is only allowed for sugeno outputs",
                            t.name,
                            t.mf.type_name()
                        ),
                    ));
                }
                _ => {}
            }
            terms[idx - 1] = Some((e.line, t));
        }
    }
    let mut out = Vec::with_capacity(n);
    for (i, t) in terms.into_iter().enumerate() {
        match t {
            Some((_, t)) => out.push(t),
            None => {
                return Err(FisError::parse(
                    ne.line,
                    format!("NumMFs={n} in {label}, but there is no MF{} line", i + 1),
                ));
            }
        }
    }
    Ok(Variable {
        name,
        range: [r[0], r[1]],
        terms: out,
    })
}
