//! `[Rules]` lines: `1 2, 1 (1) : 1` (and the bare numeric form `1 2 1 1 1`).

use crate::{Connection, FisError, FisParts, FisType, Rule};

use super::MAX_COUNT;
use super::lex::number;

fn rule_index(line: usize, s: &str) -> Result<i32, FisError> {
    let v = number(line, "rule", s)?;
    if v.fract() != 0.0 || v.abs() > MAX_COUNT as f64 {
        return Err(FisError::parse(
            line,
            format!("rule: term index '{s}' is not a whole number"),
        ));
    }
    Ok(v as i32)
}

pub(super) fn rule(line: usize, t: &str, parts: &FisParts) -> Result<Rule, FisError> {
    let n_in = parts.inputs.len();
    let n_out = parts.outputs.len();
    let want = || format!("expected {n_in} input and {n_out} output indices like '1 2, 1 (1) : 1'");
    if !t.contains(':') && !t.contains('(') {
        // The bare numeric form: indices, weight, connection ("1 1 1 1 1").
        let v: Vec<&str> = t
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|x| !x.is_empty())
            .collect();
        if v.len() == n_in + n_out + 2 {
            let canonical = format!(
                "{}, {} ({}) : {}",
                v[..n_in].join(" "),
                v[n_in..n_in + n_out].join(" "),
                v[n_in + n_out],
                v[n_in + n_out + 1]
            );
            return rule(line, &canonical, parts);
        }
    }
    let (body, conn) = t.rsplit_once(':').ok_or_else(|| {
        FisError::parse(line, format!("rule: missing ': connection'; {}", want()))
    })?;
    let conn = match conn.trim().parse::<f64>() {
        Ok(1.0) => Connection::And,
        Ok(2.0) => Connection::Or,
        _ => {
            let c = conn.trim();
            return Err(FisError::parse(
                line,
                format!("rule: connection '{c}' must be 1 (and) or 2 (or)"),
            ));
        }
    };
    let (idx, weight) = match body.find('(') {
        Some(i) => {
            let rest = &body[i + 1..];
            let j = rest
                .find(')')
                .ok_or_else(|| FisError::parse(line, "rule: missing ')' after the weight"))?;
            if !rest[j + 1..].trim().is_empty() {
                return Err(FisError::parse(
                    line,
                    format!(
                        "rule: unexpected '{}' after the weight",
                        rest[j + 1..].trim()
                    ),
                ));
            }
            (&body[..i], number(line, "rule weight", &rest[..j])?)
        }
        None => return Err(FisError::parse(line, "rule: missing '(weight)'")),
    };
    if !(0.0..=1.0).contains(&weight) {
        return Err(FisError::parse(
            line,
            format!("rule weight {weight} is not in [0, 1]"),
        ));
    }
    let toks = |s: &str| -> Result<Vec<i32>, FisError> {
        s.split(|c: char| c.is_whitespace() || c == ',')
            .filter(|x| !x.is_empty())
            .map(|x| rule_index(line, x))
            .collect()
    };
    let (ants, cons) = match idx.split_once(',') {
        Some((a, c)) => (toks(a)?, toks(c)?),
        None => {
            let all = toks(idx)?;
            if all.len() != n_in + n_out {
                return Err(FisError::parse(
                    line,
                    format!("rule has {} indices; {}", all.len(), want()),
                ));
            }
            let (a, c) = all.split_at(n_in);
            (a.to_vec(), c.to_vec())
        }
    };
    if ants.len() != n_in || cons.len() != n_out {
        return Err(FisError::parse(
            line,
            format!(
                "rule has {} input and {} output indices; {}",
                ants.len(),
                cons.len(),
                want()
            ),
        ));
    }
    for (what, refs, vars) in [
        ("input", &ants, &parts.inputs),
        ("output", &cons, &parts.outputs),
    ] {
        for (k, (&r, v)) in refs.iter().zip(vars.iter()).enumerate() {
            let i = r.unsigned_abs() as usize;
            if i > v.terms.len() {
                return Err(FisError::parse(
                    line,
                    format!(
                        "rule names term {r} of {what} {} ('{}'), which has {} term{}",
                        k + 1,
                        v.name,
                        v.terms.len(),
                        if v.terms.len() == 1 { "" } else { "s" }
                    ),
                ));
            }
            if what == "output" && r < 0 && parts.kind == FisType::Sugeno {
                return Err(FisError::parse(
                    line,
                    "rule: a sugeno consequent cannot be negated",
                ));
            }
        }
    }
    Ok(Rule {
        antecedents: ants,
        consequents: cons,
        weight,
        connection: conn,
    })
}
