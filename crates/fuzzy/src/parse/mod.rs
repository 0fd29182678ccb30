//! The MATLAB `.fis` reader.
//!
//! Liberal in what it accepts (any key order, any whitespace, quoted or bare strings, comma or
//! space separated numbers, `%` / `#` comment lines, LF / CRLF / CR line ends, optional
//! `Version=`, unknown keys ignored), strict in what it means: every count is checked, every
//! number must be a finite number, and every error names the line.

mod lex;
mod rule;
mod variable;

use std::borrow::Cow;

use crate::{AggMethod, AndMethod, DefuzzMethod, FisError, FisParts, FisType, ImpMethod, OrMethod};

use lex::{Entry, Kind, Section, count, string_value};
use rule::rule;
use variable::variable;

/// Largest count accepted for NumInputs / NumOutputs / NumMFs / NumRules.
const MAX_COUNT: usize = 100_000;

/// Bytes → text. UTF-8 as is; other text (old MATLAB files written in Latin-1 / Windows-1252,
/// e.g. accented term names) is read as Latin-1; anything with control bytes (a binary file) is
/// rejected, naming the line of the first offending byte.
pub(crate) fn decode(bytes: &[u8]) -> Result<Cow<'_, str>, FisError> {
    match std::str::from_utf8(bytes) {
        Ok(t) => Ok(Cow::Borrowed(t)),
        Err(e) => {
            let bad = bytes.iter().position(|&b| {
                (b < 0x20 && !matches!(b, b'\t' | b'\n' | b'\r' | 0x0c)) || b == 0x7f
            });
            match bad {
                None => Ok(Cow::Owned(bytes.iter().map(|&b| char::from(b)).collect())),
                Some(at) => {
                    let at = at.min(e.valid_up_to());
                    let line = bytes[..at].iter().filter(|&&b| b == b'\n').count() + 1;
                    Err(FisError::parse(
                        line,
                        format!("not a text file (binary or invalid utf-8 data at byte {at})"),
                    ))
                }
            }
        }
    }
}

fn method<T>(
    sys: &Section<'_>,
    key: &'static str,
    from: fn(&str) -> Option<T>,
    all: &[&str],
    empty: Option<T>,
) -> Result<(T, usize), FisError> {
    let e = sys.require(key)?;
    let name = string_value(e)?;
    if name.trim().is_empty()
        && let Some(d) = empty
    {
        // Written by tools (fuzzylite) for settings a system does not use.
        return Ok((d, e.line));
    }
    from(name.trim())
        .map(|m| (m, e.line))
        .ok_or_else(|| FisError::UnknownMethod {
            kind: key,
            name: name.clone(),
            expected: all.join(", "),
            line: e.line,
        })
}

fn names<T: Copy>(all: &[T], f: fn(T) -> &'static str) -> Vec<&'static str> {
    all.iter().map(|&m| f(m)).collect()
}

/// Parses `.fis` text into a validated definition.
pub(crate) fn parse(text: &str) -> Result<FisParts, FisError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    if let Some(pos) = text.find('\0') {
        let line = text[..pos].matches('\n').count() + 1;
        return Err(FisError::parse(
            line,
            "not a text file (contains a nul byte)",
        ));
    }
    if text.trim().is_empty() {
        return Err(FisError::parse(
            1,
            "empty file (expected a [System] section)",
        ));
    }
    let sections = lex::sections(text)?;
    let sys = sections
        .iter()
        .find(|s| s.kind == Kind::System)
        .ok_or_else(|| FisError::parse(1, "missing section [System]"))?;
    let name = string_value(sys.require("Name")?)?;
    let (kind, _) = method(
        sys,
        "Type",
        FisType::from_name,
        &names(FisType::ALL, FisType::as_str),
        None,
    )?;
    let ni = sys.require("NumInputs")?;
    let no = sys.require("NumOutputs")?;
    let nr = sys.require("NumRules")?;
    let (n_in, n_out, n_rules) = (count(ni)?, count(no)?, count(nr)?);
    let (and_method, _) = method(
        sys,
        "AndMethod",
        AndMethod::from_name,
        &names(AndMethod::ALL, AndMethod::as_str),
        Some(AndMethod::Min),
    )?;
    let (or_method, _) = method(
        sys,
        "OrMethod",
        OrMethod::from_name,
        &names(OrMethod::ALL, OrMethod::as_str),
        Some(OrMethod::Max),
    )?;
    let (imp_method, _) = method(
        sys,
        "ImpMethod",
        ImpMethod::from_name,
        &names(ImpMethod::ALL, ImpMethod::as_str),
        Some(ImpMethod::Min),
    )?;
    let (agg_method, _) = method(
        sys,
        "AggMethod",
        AggMethod::from_name,
        &names(AggMethod::ALL, AggMethod::as_str),
        Some(AggMethod::Max),
    )?;
    let (defuzz_method, dline) = method(
        sys,
        "DefuzzMethod",
        DefuzzMethod::from_name,
        &names(DefuzzMethod::ALL, DefuzzMethod::as_str),
        None,
    )?;
    if (kind == FisType::Mamdani) == defuzz_method.is_sugeno() {
        return Err(FisError::parse(
            dline,
            format!(
                "DefuzzMethod '{defuzz_method}' does not suit a {kind} system (expected {})",
                if kind == FisType::Mamdani {
                    "centroid, bisector, mom, som or lom"
                } else {
                    "wtaver or wtsum"
                }
            ),
        ));
    }
    // Sections beyond the declared counts.
    for s in &sections {
        match s.kind {
            Kind::Input(n) if n > n_in => {
                return Err(FisError::parse(
                    s.line,
                    format!(
                        "section {} but NumInputs={n_in} (line {})",
                        s.kind.label(),
                        ni.line
                    ),
                ));
            }
            Kind::Output(n) if n > n_out => {
                return Err(FisError::parse(
                    s.line,
                    format!(
                        "section {} but NumOutputs={n_out} (line {})",
                        s.kind.label(),
                        no.line
                    ),
                ));
            }
            _ => {}
        }
    }
    let find = |k: Kind, decl: &Entry<'_>| {
        sections.iter().find(|s| s.kind == k).ok_or_else(|| {
            FisError::parse(
                decl.line,
                format!(
                    "{}={} but section {} is missing",
                    decl.key,
                    decl.value,
                    k.label()
                ),
            )
        })
    };
    let mut inputs = Vec::with_capacity(n_in);
    for n in 1..=n_in {
        inputs.push(variable(find(Kind::Input(n), ni)?, n_in, None)?);
    }
    let mut outputs = Vec::with_capacity(n_out);
    for n in 1..=n_out {
        outputs.push(variable(find(Kind::Output(n), no)?, n_in, Some(kind))?);
    }
    let mut parts = FisParts {
        name,
        kind,
        and_method,
        or_method,
        imp_method,
        agg_method,
        defuzz_method,
        inputs,
        outputs,
        rules: Vec::with_capacity(n_rules),
    };
    match sections.iter().find(|s| s.kind == Kind::Rules) {
        None if n_rules > 0 => {
            return Err(FisError::parse(
                nr.line,
                format!("NumRules={n_rules} but section [Rules] is missing"),
            ));
        }
        None => {}
        Some(rs) => {
            if rs.rules.len() > n_rules {
                let (l, _) = rs.rules[n_rules];
                return Err(FisError::parse(
                    l,
                    format!(
                        "rule {} but NumRules={n_rules} (line {})",
                        n_rules + 1,
                        nr.line
                    ),
                ));
            }
            if rs.rules.len() < n_rules {
                return Err(FisError::parse(
                    rs.line,
                    format!(
                        "NumRules={n_rules} (line {}) but [Rules] has {} rules",
                        nr.line,
                        rs.rules.len()
                    ),
                ));
            }
            for &(l, t) in &rs.rules {
                let r = rule(l, t, &parts)?;
                parts.rules.push(r);
            }
        }
    }
    Ok(parts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Connection, MembershipFn};

    const DEMO: &str = "[System]\r\nName='pad_demo'\r\nType='mamdani'\r\nVersion=2.0\r\nNumInputs=2\r\n\
NumOutputs=1\r\nNumRules=3\r\nAndMethod='min'\r\nOrMethod='max'\r\nImpMethod='min'\r\nAggMethod='max'\r\n\
DefuzzMethod='centroid'\r\n\r\n[Input1]\r\nName='temperature'\r\nRange=[0 10]\r\nNumMFs=3\r\n\
MF1='cold':'gaussmf',[1.5 0]\r\nMF2='warm':'gaussmf',[1.5 5]\r\nMF3='hot':'gaussmf',[1.5 10]\r\n\r\n\
[Input2]\r\nName='load'\r\nRange=[0 10]\r\nNumMFs=2\r\nMF1='light':'trapmf',[0 0 1 3]\r\n\
MF2='heavy':'trapmf',[7 9 10 10]\r\n\r\n[Output1]\r\nName='wear'\r\nRange=[0 40]\r\nNumMFs=3\r\n\
MF1='low':'trimf',[0 5 10]\r\nMF2='mid':'trimf',[10 20 30]\r\nMF3='high':'trimf',[30 35 40]\r\n\r\n\
[Rules]\r\n1 1, 1 (1) : 2\r\n2 0, 2 (1) : 1\r\n3 2, 3 (1) : 2\r\n";

    /// Fuzz regression (crash-0f2db237): a multi-byte character inside the first two bytes of a
    /// variable-section key panicked on a non-char-boundary slice.
    #[test]
    fn fuzz_regression_multibyte_key() {
        let t = DEMO.replace("MF2='warm'", "M\u{feff}2='warm'");
        assert!(parse(&t).is_err());
        // Unknown keys are ignored, whatever they hold.
        let t = DEMO.replace("Range=[0 10]", "\u{feff}é=1\r\nRange=[0 10]");
        assert!(parse(&t).is_ok());
    }

    /// Files written by other tools: empty method names (fuzzylite), zero-padded parameter
    /// vectors and spaced `key = value` lines (old MATLAB), indices written as `1.000`.
    #[test]
    fn accepts_files_from_other_writers() {
        let t = DEMO
            .replace("AndMethod='min'", "AndMethod=''")
            .replace("OrMethod='max'", "OrMethod = ''")
            .replace("[1.5 5]", "[1.5 5 0 0]")
            .replace("Name='load'", "Name = 'load'")
            .replace("2 0, 2 (1) : 1", "2.000 0.000 , 2.000 (1.000) : 1 ");
        let p = parse(&t).unwrap();
        assert_eq!(p.and_method, AndMethod::Min);
        assert_eq!(p.or_method, OrMethod::Max);
        assert_eq!(
            p.inputs[0].terms[1].mf,
            MembershipFn::Gaussmf { sigma: 1.5, c: 5.0 }
        );
        assert_eq!(p.inputs[1].name, "load");
        assert_eq!(p.rules[1].antecedents, vec![2, 0]);
        // Padding must be zeros: anything else is a wrong parameter count.
        assert!(parse(&DEMO.replace("[1.5 5]", "[1.5 5 1]")).is_err());
        // An empty Type or DefuzzMethod is still an error.
        assert!(parse(&DEMO.replace("DefuzzMethod='centroid'", "DefuzzMethod=''")).is_err());
        assert_eq!(
            parse(&DEMO.replace("OrMethod='max'", "OrMethod='sum'"))
                .unwrap()
                .or_method,
            OrMethod::Sum
        );
    }

    #[test]
    fn latin1_text_is_read_binary_is_not() {
        let latin1: Vec<u8> = DEMO
            .replace("'cold'", "'m\u{e4}\u{df}ig'")
            .chars()
            .map(|c| c as u8)
            .collect();
        assert!(std::str::from_utf8(&latin1).is_err());
        let p = parse(&decode(&latin1).unwrap()).unwrap();
        assert_eq!(p.inputs[0].terms[0].name, "m\u{e4}\u{df}ig");
        let e = decode(b"[System]\nName='x'\n\xff\x01\x02").unwrap_err();
        assert_eq!(e.line(), Some(3));
    }

    #[test]
    fn parses_crlf_demo() {
        let p = parse(DEMO).unwrap();
        assert_eq!(p.name, "pad_demo");
        assert_eq!(p.inputs.len(), 2);
        assert_eq!(p.inputs[1].terms[1].name, "heavy");
        assert_eq!(p.rules[1].antecedents, vec![2, 0]);
        assert_eq!(p.rules[0].connection, Connection::Or);
    }

    #[test]
    fn version_is_optional_and_rules_may_omit_the_comma() {
        let t = DEMO
            .replace("Version=2.0\r\n", "")
            .replace("1 1, 1 (1) : 2", "1 1 1 (1) : 2");
        let p = parse(&t).unwrap();
        assert_eq!(p.rules[0].antecedents, vec![1, 1]);
        assert_eq!(p.rules[0].consequents, vec![1]);
    }

    fn err_line(t: &str) -> (usize, String) {
        let e = parse(t).unwrap_err();
        (e.line().unwrap(), e.to_string())
    }

    #[test]
    fn errors_name_the_line() {
        let (l, m) = err_line(&DEMO.replace("'gaussmf',[1.5 5]", "'foomf',[1.5 5]"));
        assert_eq!(l, 19, "{m}");
        assert!(m.contains("unknown membership function 'foomf'"), "{m}");
        let (l, m) = err_line(&DEMO.replace("NumMFs=2", "NumMFs=3"));
        assert_eq!(l, 25, "{m}");
        assert!(m.contains("no MF3"), "{m}");
        let (l, m) = err_line(&DEMO.replace("3 2, 3 (1) : 2", "3 4, 3 (1) : 2"));
        assert_eq!(l, 40, "{m}");
        assert!(m.contains("term 4 of input 2"), "{m}");
        let (l, m) = err_line(&DEMO.replace("Range=[0 40]", "Range=[40 0]"));
        assert_eq!(l, 31, "{m}");
        assert!(m.contains("min > max"), "{m}");
        let (l, m) = err_line(&DEMO.replace("[1.5 10]", "[1.5 ten]"));
        assert_eq!(l, 20, "{m}");
        assert!(m.contains("'ten' is not a number"), "{m}");
        let (l, m) = err_line(&DEMO.replace("AndMethod='min'", "AndMethod='einstein'"));
        assert_eq!(l, 8, "{m}");
        assert!(m.contains("unknown AndMethod 'einstein'"), "{m}");
        let (l, m) = err_line(&DEMO.replace("[0 5 10]", "[0 5]"));
        assert_eq!(l, 33, "{m}");
        assert!(m.contains("trimf takes 3 parameters, got 2"), "{m}");
        let (l, m) = err_line(&DEMO.replace("NumRules=3", "NumRules=4"));
        assert_eq!(l, 37, "{m}");
        assert!(m.contains("NumRules=4"), "{m}");
        let (l, m) = err_line(&DEMO.replace("NumInputs=2", "NumInputs=3"));
        assert_eq!(l, 5, "{m}");
        assert!(m.contains("[Input3] is missing"), "{m}");
        let (l, m) = err_line("");
        assert_eq!(l, 1, "{m}");
        assert!(m.contains("empty"), "{m}");
        let (l, m) = err_line("[System]\nName='x'\0\n");
        assert_eq!(l, 2, "{m}");
        assert!(m.contains("nul"), "{m}");
    }
}
