//! The MATLAB `.fis` writer.

use std::fmt::Write as _;

use crate::{FisParts, Variable};

/// Shortest round-trip decimal form of a number (`5`, `0.25`, `1e-7`).
pub(crate) fn fmt_num(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-5..1e16).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', "''"))
}

fn var(out: &mut String, header: &str, v: &Variable) {
    let _ = writeln!(out, "\n[{header}]");
    let _ = writeln!(out, "Name={}", quote(&v.name));
    let _ = writeln!(
        out,
        "Range=[{} {}]",
        fmt_num(v.range[0]),
        fmt_num(v.range[1])
    );
    let _ = writeln!(out, "NumMFs={}", v.terms.len());
    for (i, t) in v.terms.iter().enumerate() {
        let params: Vec<String> = t.mf.params().into_iter().map(fmt_num).collect();
        let _ = writeln!(
            out,
            "MF{}={}:{},[{}]",
            i + 1,
            quote(&t.name),
            quote(t.mf.type_name()),
            params.join(" ")
        );
    }
}

/// Writes a definition in MATLAB's `.fis` format (LF line ends, `Version=2.0`).
pub(crate) fn write(p: &FisParts) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "[System]");
    let _ = writeln!(out, "Name={}", quote(&p.name));
    let _ = writeln!(out, "Type={}", quote(p.kind.as_str()));
    let _ = writeln!(out, "Version=2.0");
    let _ = writeln!(out, "NumInputs={}", p.inputs.len());
    let _ = writeln!(out, "NumOutputs={}", p.outputs.len());
    let _ = writeln!(out, "NumRules={}", p.rules.len());
    let _ = writeln!(out, "AndMethod={}", quote(p.and_method.as_str()));
    let _ = writeln!(out, "OrMethod={}", quote(p.or_method.as_str()));
    let _ = writeln!(out, "ImpMethod={}", quote(p.imp_method.as_str()));
    let _ = writeln!(out, "AggMethod={}", quote(p.agg_method.as_str()));
    let _ = writeln!(out, "DefuzzMethod={}", quote(p.defuzz_method.as_str()));
    for (i, v) in p.inputs.iter().enumerate() {
        var(&mut out, &format!("Input{}", i + 1), v);
    }
    for (i, v) in p.outputs.iter().enumerate() {
        var(&mut out, &format!("Output{}", i + 1), v);
    }
    let _ = writeln!(out, "\n[Rules]");
    for r in &p.rules {
        let a: Vec<String> = r.antecedents.iter().map(|x| x.to_string()).collect();
        let c: Vec<String> = r.consequents.iter().map(|x| x.to_string()).collect();
        let _ = writeln!(
            out,
            "{}, {} ({}) : {}",
            a.join(" "),
            c.join(" "),
            fmt_num(r.weight),
            r.connection.code()
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_shortest_round_trip() {
        assert_eq!(fmt_num(5.0), "5");
        assert_eq!(fmt_num(0.1), "0.1");
        assert_eq!(fmt_num(-0.25), "-0.25");
        assert_eq!(fmt_num(1e-7), "1e-7");
        assert_eq!(fmt_num(1e20), "1e20");
        for v in [0.1 + 0.2, 1.0 / 3.0, 123456.789e-12, -7.5e300] {
            assert_eq!(fmt_num(v).parse::<f64>().unwrap(), v);
        }
    }
}
