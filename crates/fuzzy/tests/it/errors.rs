//! Every malformed-input case of the issue gets an error naming the file, the line and the
//! problem (never a panic).

use std::io::Write;

use absbench_fuzzy::{Fis, FisError};

const GOOD: &str = "[System]
Name='t'
Type='mamdani'
Version=2.0
NumInputs=2
NumOutputs=1
NumRules=2
AndMethod='min'
OrMethod='max'
ImpMethod='min'
AggMethod='max'
DefuzzMethod='centroid'

[Input1]
Name='a'
Range=[0 1]
NumMFs=2
MF1='lo':'trimf',[0 0 1]
MF2='hi':'trimf',[0 1 1]

[Input2]
Name='b'
Range=[0 1]
NumMFs=1
MF1='any':'trapmf',[0 0 1 1]

[Output1]
Name='y'
Range=[0 10]
NumMFs=2
MF1='s':'trimf',[0 0 10]
MF2='l':'trimf',[0 10 10]

[Rules]
1 1, 1 (1) : 1
2 0, 2 (1) : 1
";

/// Writes `text` to a temp file, loads it, and checks the error names file, line and `needle`.
fn expect(bytes: &[u8], line: usize, needle: &str) {
    let mut f = tempfile::Builder::new().suffix(".fis").tempfile().unwrap();
    f.write_all(bytes).unwrap();
    let err = Fis::from_path(f.path()).expect_err("must fail");
    let msg = err.to_string();
    assert!(matches!(err, FisError::File { .. }), "{msg}");
    assert!(
        msg.starts_with(&f.path().display().to_string()),
        "names the file: {msg}"
    );
    assert_eq!(err.line(), Some(line), "{msg}");
    assert!(msg.contains(&format!("line {line}:")), "{msg}");
    assert!(msg.contains(needle), "{msg} does not contain {needle:?}");
    assert!(!msg.contains("panick"), "{msg}");
}

fn sub(from: &str, to: &str) -> Vec<u8> {
    assert!(GOOD.contains(from), "{from}");
    GOOD.replacen(from, to, 1).into_bytes()
}

#[test]
fn the_good_file_loads() {
    let fis = Fis::parse(GOOD).unwrap();
    assert_eq!(fis.rules().len(), 2);
}

#[test]
fn missing_section() {
    let no_input2 = GOOD.replace(
        "[Input2]\nName='b'\nRange=[0 1]\nNumMFs=1\nMF1='any':'trapmf',[0 0 1 1]\n",
        "",
    );
    expect(no_input2.as_bytes(), 5, "section [Input2] is missing");
    let no_rules = GOOD.split("[Rules]").next().unwrap();
    expect(no_rules.as_bytes(), 7, "section [Rules] is missing");
    expect(
        GOOD.split("[Input1]")
            .nth(1)
            .map(|s| format!("[Input1]{s}"))
            .unwrap()
            .as_bytes(),
        1,
        "missing section [System]",
    );
}

#[test]
fn counts_that_do_not_match() {
    expect(
        &sub("NumMFs=2\nMF1='lo'", "NumMFs=3\nMF1='lo'"),
        17,
        "NumMFs=3 in [Input1], but there is no MF3 line",
    );
    expect(
        &sub("NumRules=2", "NumRules=3"),
        34,
        "NumRules=3 (line 7) but [Rules] has 2 rules",
    );
    expect(
        &sub("NumRules=2", "NumRules=1"),
        36,
        "rule 2 but NumRules=1",
    );
    expect(
        &sub("NumOutputs=1", "NumOutputs=0"),
        27,
        "section [Output1] but NumOutputs=0",
    );
    expect(
        &sub("1 1, 1 (1) : 1", "1 1 1, 1 (1) : 1"),
        35,
        "rule has 3 input and 1 output indices",
    );
    expect(
        &sub("NumMFs=1\n", "NumMFs=0\n"),
        25,
        "MF1 in [Input2], but NumMFs=0",
    );
}

#[test]
fn unknown_mf_or_method() {
    expect(
        &sub("'trimf',[0 0 1]", "'trianglemf',[0 0 1]"),
        18,
        "unknown membership function 'trianglemf'",
    );
    expect(
        &sub("AndMethod='min'", "AndMethod='einstein'"),
        8,
        "unknown AndMethod 'einstein'",
    );
    expect(
        &sub("DefuzzMethod='centroid'", "DefuzzMethod='wtaver'"),
        12,
        "does not suit a mamdani system",
    );
    expect(
        &sub("Type='mamdani'", "Type='tsk'"),
        3,
        "unknown Type 'tsk'",
    );
    expect(
        &sub("AggMethod='max'", "AggMethod='bounded'"),
        11,
        "unknown AggMethod",
    );
}

#[test]
fn wrong_number_of_parameters() {
    expect(
        &sub("'trapmf',[0 0 1 1]", "'trapmf',[0 0 1]"),
        25,
        "trapmf takes 4 parameters, got 3",
    );
    expect(
        &sub("Range=[0 10]", "Range=[0 10 20]"),
        29,
        "Range must have 2 numbers",
    );
}

#[test]
fn rule_names_a_missing_term() {
    expect(
        &sub("2 0, 2 (1) : 1", "3 0, 2 (1) : 1"),
        36,
        "rule names term 3 of input 1 ('a'), which has 2 terms",
    );
    expect(
        &sub("2 0, 2 (1) : 1", "2 0, -5 (1) : 1"),
        36,
        "term -5 of output 1 ('y')",
    );
}

#[test]
fn range_with_min_above_max() {
    expect(
        &sub("Range=[0 10]", "Range=[10 0]"),
        29,
        "Range [10 0] has min > max",
    );
}

#[test]
fn non_numeric_field() {
    expect(
        &sub("[0 1 1]\n", "[0 one 1]\n"),
        19,
        "'one' is not a number",
    );
    expect(
        &sub("NumInputs=2", "NumInputs=two"),
        5,
        "'two' is not a number",
    );
    expect(
        &sub("2 0, 2 (1) : 1", "2 0, 2 (heavy) : 1"),
        36,
        "'heavy' is not a number",
    );
    expect(
        &sub("Range=[0 10]", "Range=[0 NaN]"),
        29,
        "not a finite number",
    );
}

#[test]
fn empty_or_binary_file() {
    expect(b"", 1, "empty file");
    expect(b"\n  \r\n", 1, "empty file");
    expect(
        b"[System]\nName='x'\n\xff\xfe\x00\x01",
        3,
        "not a text file",
    );
    expect(b"[System]\n\0\0\0", 2, "not a text file");
}

#[test]
fn missing_file() {
    let err = Fis::from_path(std::path::Path::new("/nonexistent/x.fis")).unwrap_err();
    assert!(
        err.to_string()
            .contains("/nonexistent/x.fis: cannot read file"),
        "{err}"
    );
    // The OS error is in the message and not also the source: a reporter that prints the chain
    // (anyhow's `{:#}`) names it once.
    assert!(err.to_string().contains("No such file"), "{err}");
    assert!(std::error::Error::source(&err).is_none());
}
