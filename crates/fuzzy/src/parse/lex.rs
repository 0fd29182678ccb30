//! Lines and sections of `.fis` text, and the scalar values of `key=value` entries.

use crate::FisError;

use super::MAX_COUNT;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Kind {
    System,
    Input(usize),
    Output(usize),
    Rules,
}

impl Kind {
    pub(super) fn label(self) -> String {
        match self {
            Kind::System => "[System]".into(),
            Kind::Input(n) => format!("[Input{n}]"),
            Kind::Output(n) => format!("[Output{n}]"),
            Kind::Rules => "[Rules]".into(),
        }
    }
}

/// A `key=value` line.
pub(super) struct Entry<'a> {
    pub(super) line: usize,
    pub(super) key: &'a str,
    pub(super) value: &'a str,
}

pub(super) struct Section<'a> {
    pub(super) kind: Kind,
    pub(super) line: usize,
    pub(super) entries: Vec<Entry<'a>>,
    /// Non-blank lines of a `[Rules]` section.
    pub(super) rules: Vec<(usize, &'a str)>,
}

impl<'a> Section<'a> {
    pub(super) fn get(&self, key: &str) -> Option<&Entry<'a>> {
        self.entries
            .iter()
            .find(|e| e.key.eq_ignore_ascii_case(key))
    }

    pub(super) fn require(&self, key: &str) -> Result<&Entry<'a>, FisError> {
        self.get(key).ok_or_else(|| {
            FisError::parse(
                self.line,
                format!("section {} has no {key}= line", self.kind.label()),
            )
        })
    }
}

pub(super) fn parse_header(line: usize, t: &str) -> Result<Kind, FisError> {
    let Some(inner) = t.strip_prefix('[').and_then(|r| r.strip_suffix(']')) else {
        return Err(FisError::parse(
            line,
            format!("malformed section header '{t}'"),
        ));
    };
    let inner = inner.trim();
    let lower = inner.to_ascii_lowercase();
    if lower == "system" {
        return Ok(Kind::System);
    }
    if lower == "rules" {
        return Ok(Kind::Rules);
    }
    for (prefix, is_input) in [("input", true), ("output", false)] {
        if let Some(num) = lower.strip_prefix(prefix) {
            let num = num.trim();
            if let Ok(n) = num.parse::<usize>()
                && (1..=MAX_COUNT).contains(&n)
            {
                return Ok(if is_input {
                    Kind::Input(n)
                } else {
                    Kind::Output(n)
                });
            }
        }
    }
    Err(FisError::parse(
        line,
        format!("unknown section [{inner}] (expected [System], [InputN], [OutputN] or [Rules])"),
    ))
}

pub(super) fn is_comment(t: &str) -> bool {
    t.starts_with('%') || t.starts_with('#')
}

pub(super) fn split_lines(text: &str) -> Vec<&str> {
    if !text.contains('\n') && text.contains('\r') {
        text.split('\r').collect()
    } else {
        text.split('\n')
            .map(|l| l.strip_suffix('\r').unwrap_or(l))
            .collect()
    }
}

/// A string value: `'quoted'` (with `''` for a quote) or bare.
pub(super) fn string_value(e: &Entry<'_>) -> Result<String, FisError> {
    let v = e.value;
    if let Some(rest) = v.strip_prefix('\'') {
        let Some(inner) = rest.strip_suffix('\'') else {
            return Err(FisError::parse(
                e.line,
                format!("{}: unterminated quoted string {v}", e.key),
            ));
        };
        Ok(inner.replace("''", "'"))
    } else {
        Ok(v.to_string())
    }
}

pub(super) fn number(line: usize, what: &str, s: &str) -> Result<f64, FisError> {
    let s = s.trim();
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(FisError::parse(
            line,
            format!("{what}: '{s}' is not a finite number"),
        )),
        Err(_) => Err(FisError::parse(
            line,
            format!("{what}: '{s}' is not a number"),
        )),
    }
}

pub(super) fn count(e: &Entry<'_>) -> Result<usize, FisError> {
    let v = e.value.trim();
    let n = number(e.line, e.key, v)?;
    if n < 0.0 || n.fract() != 0.0 || n > MAX_COUNT as f64 {
        return Err(FisError::parse(
            e.line,
            format!("{}: '{v}' is not a whole number in 0..={MAX_COUNT}", e.key),
        ));
    }
    Ok(n as usize)
}

/// Numbers inside `[ … ]`, separated by spaces and/or commas.
pub(super) fn number_list(line: usize, what: &str, s: &str) -> Result<Vec<f64>, FisError> {
    let s = s.trim();
    let Some(inner) = s.strip_prefix('[').and_then(|r| r.strip_suffix(']')) else {
        return Err(FisError::parse(
            line,
            format!("{what}: expected a list like [1 2], found '{s}'"),
        ));
    };
    inner
        .split(|c: char| c.is_whitespace() || c == ',' || c == ';')
        .filter(|t| !t.is_empty())
        .map(|t| number(line, what, t))
        .collect()
}

/// Splits the text into sections of `key=value` entries (or, for `[Rules]`, rule lines);
/// blank and comment lines are skipped. Checks headers, duplicate sections and keys.
pub(super) fn sections(text: &str) -> Result<Vec<Section<'_>>, FisError> {
    let mut sections: Vec<Section<'_>> = Vec::new();
    for (i, raw) in split_lines(text).into_iter().enumerate() {
        let line = i + 1;
        let t = raw.trim();
        if t.is_empty() || is_comment(t) {
            continue;
        }
        if t.starts_with('[') {
            let kind = parse_header(line, t)?;
            if let Some(prev) = sections.iter().find(|s| s.kind == kind) {
                return Err(FisError::parse(
                    line,
                    format!(
                        "duplicate section {} (first at line {})",
                        kind.label(),
                        prev.line
                    ),
                ));
            }
            sections.push(Section {
                kind,
                line,
                entries: Vec::new(),
                rules: Vec::new(),
            });
            continue;
        }
        let Some(sec) = sections.last_mut() else {
            return Err(FisError::parse(
                line,
                format!("expected the [System] section header, found '{t}'"),
            ));
        };
        if sec.kind == Kind::Rules {
            sec.rules.push((line, t));
            continue;
        }
        let Some((k, v)) = t.split_once('=') else {
            return Err(FisError::parse(
                line,
                format!("expected key=value, found '{t}'"),
            ));
        };
        let key = k.trim();
        if key.is_empty() {
            return Err(FisError::parse(
                line,
                format!("missing key before '=' in '{t}'"),
            ));
        }
        if let Some(prev) = sec.entries.iter().find(|e| e.key.eq_ignore_ascii_case(key)) {
            return Err(FisError::parse(
                line,
                format!("duplicate key {key} (first at line {})", prev.line),
            ));
        }
        sec.entries.push(Entry {
            line,
            key,
            value: v.trim(),
        });
    }
    Ok(sections)
}
