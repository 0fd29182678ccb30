//! `absbench fis …`: evaluate, check, plot and benchmark MATLAB `.fis` files with absbench-fuzzy.

#[path = "fis_surface.rs"]
mod surface;

use std::io::{BufRead, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use absbench_fuzzy::{Fis, FisType};
use anyhow::{Context, Result, bail};
use clap::Subcommand;

/// `absbench fis` subcommands.
#[derive(Debug, Subcommand)]
pub enum FisCommand {
    /// Evaluate a .fis file on input rows (from --values, --input-file or stdin); prints one
    /// line of tab-separated outputs per row. Warns on stderr about inputs outside their
    /// variable's range (evaluated as they are, as MATLAB's evalfis does), NaN inputs and rows
    /// where no rule fired.
    Eval {
        /// The MATLAB .fis file.
        file: PathBuf,
        /// One row of input values, one per input, separated by spaces or commas, e.g.
        /// `--values "0.05 0.01"`; `;` separates rows, and the option may be repeated.
        #[arg(
            long,
            value_name = "VALUES",
            allow_hyphen_values = true,
            conflicts_with = "input_file"
        )]
        values: Vec<String>,
        /// A file of input rows: one row per evaluation, one value per input, separated by
        /// tabs, spaces or commas; `#` starts a comment. (`--input` is the old spelling.)
        #[arg(long = "input-file", alias = "input", value_name = "PATH")]
        input_file: Option<PathBuf>,
        /// Number of output samples for Mamdani defuzzification (MATLAB's default: 101).
        #[arg(long, value_name = "N", default_value_t = absbench_fuzzy::DEFAULT_POINTS)]
        points: usize,
    },
    /// Validate a .fis file and print a summary (inputs, outputs, terms, rules).
    Check {
        /// The MATLAB .fis file.
        file: PathBuf,
    },
    /// Plot the control surface of one output over two inputs (other inputs at mid-range) as a
    /// PNG or SVG picture, and write the grid as CSV beside it (same name, .csv).
    Surface {
        /// The MATLAB .fis file.
        file: PathBuf,
        /// The picture to write: .png or .svg.
        #[arg(long, value_name = "PATH")]
        out: PathBuf,
        /// The output to plot (1-based).
        #[arg(long, value_name = "K", default_value_t = 1)]
        output: usize,
        /// The two inputs on the horizontal axes (1-based), e.g. `1,2`.
        #[arg(long, value_name = "I,J", default_value = "1,2")]
        inputs: String,
        /// Grid points per axis.
        #[arg(long, value_name = "N", default_value_t = 41)]
        grid: usize,
        /// Number of output samples for Mamdani defuzzification.
        #[arg(long, value_name = "N", default_value_t = absbench_fuzzy::DEFAULT_POINTS)]
        points: usize,
    },
    /// Evaluations per second on seeded random inputs inside the input ranges, one thread.
    Bench {
        /// The MATLAB .fis file.
        file: PathBuf,
        /// Number of evaluations.
        #[arg(long, value_name = "N", default_value_t = 2_000_000)]
        evals: u64,
        /// Number of output samples for Mamdani defuzzification.
        #[arg(long, value_name = "N", default_value_t = absbench_fuzzy::DEFAULT_POINTS)]
        points: usize,
        /// Seed of the input generator.
        #[arg(long, default_value_t = 42)]
        seed: u64,
    },
}

/// Runs one `fis` subcommand.
pub fn run(cmd: FisCommand) -> Result<ExitCode> {
    match cmd {
        FisCommand::Eval {
            file,
            values,
            input_file,
            points,
        } => {
            let rows = match (values.is_empty(), input_file) {
                (false, _) => Rows::Values(values),
                (true, Some(p)) => Rows::File(p),
                (true, None) => Rows::Stdin,
            };
            eval(&file, rows, points)
        }
        FisCommand::Check { file } => check(&file),
        FisCommand::Surface {
            file,
            out,
            output,
            inputs,
            grid,
            points,
        } => {
            let fis = load(&file, points)?;
            let (i, j) = parse_pair(&inputs)?;
            surface::run(&fis, &file, &out, output, i, j, grid)
        }
        FisCommand::Bench {
            file,
            evals,
            points,
            seed,
        } => bench(&file, evals, points, seed),
    }
}

/// Loads a `.fis` file; the error names the file and the line.
fn load(path: &Path, points: usize) -> Result<Fis> {
    let fis = Fis::from_path(path)?;
    fis.try_with_points(points)
        .with_context(|| format!("--points {points}"))
}

/// A number in its shortest round-trip form: Rust's `Display` (`5`, `0.25`, `-3.5`), switching
/// to exponent form (`1e-7`, `2.5e20`) below 1e-5 and from 1e16 in magnitude; `NaN`, `inf`.
pub(crate) fn fmt_num(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && a.is_finite() && !(1e-5..1e16).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Parses one input row: values separated by tabs, spaces or commas, `#` comment. `None` for a
/// blank or comment-only line.
fn parse_row(line: &str, out: &mut Vec<f64>) -> std::result::Result<bool, String> {
    out.clear();
    let line = line.split('#').next().unwrap_or("");
    for tok in line
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|t| !t.is_empty())
    {
        match tok.parse::<f64>() {
            Ok(v) => out.push(v),
            Err(_) => return Err(format!("'{tok}' is not a number")),
        }
    }
    Ok(!out.is_empty())
}

/// Where `fis eval` takes its input rows from.
enum Rows {
    /// `--values` (each may hold several `;`-separated rows).
    Values(Vec<String>),
    /// `--input-file`.
    File(PathBuf),
    /// Standard input.
    Stdin,
}

/// Warnings of `fis eval` on stderr, MATLAB `evalfis` style; after [`Warnings::MAX`] only
/// counted, with a summary at the end.
#[derive(Default)]
struct Warnings {
    count: usize,
}

impl Warnings {
    const MAX: usize = 20;

    fn warn(&mut self, msg: std::fmt::Arguments<'_>) {
        self.count += 1;
        if self.count <= Self::MAX {
            eprintln!("warning: {msg}");
        }
    }

    /// Checks one row before evaluation: NaN inputs, inputs outside their variable's range.
    fn check_row(&mut self, at: &str, fis: &Fis, row: &[f64]) {
        for (k, (&x, v)) in row.iter().zip(fis.inputs()).enumerate() {
            let [lo, hi] = v.range;
            if x.is_nan() {
                self.warn(format_args!(
                    "{at}: input {} '{}' is NaN: every output is NaN",
                    k + 1,
                    v.name
                ));
            } else if x < lo || x > hi {
                self.warn(format_args!(
                    "{at}: input {} '{}' = {} is outside its range [{} {}]; evaluated as it is, as MATLAB's evalfis does",
                    k + 1,
                    v.name,
                    fmt_num(x),
                    fmt_num(lo),
                    fmt_num(hi)
                ));
            }
        }
    }

    fn finish(&self) {
        if self.count > Self::MAX {
            eprintln!(
                "warning: {} more warnings not shown ({} in all)",
                self.count - Self::MAX,
                self.count
            );
        }
    }
}

/// The evaluation loop of `fis eval`, one row at a time.
struct Evaluator<'a, W: Write> {
    fis: &'a Fis,
    file: &'a Path,
    scratch: absbench_fuzzy::Scratch,
    y: Vec<f64>,
    out: W,
    warnings: Warnings,
}

impl<W: Write> Evaluator<'_, W> {
    /// Evaluates one parsed row; `at` names it in messages (`FILE: line N`, `--values row K`).
    fn row(&mut self, at: &str, row: &[f64]) -> Result<()> {
        let n_in = self.fis.inputs().len();
        if row.len() != n_in {
            bail!(
                "{at}: expected {n_in} value{} (one per input of {}), found {}",
                if n_in == 1 { "" } else { "s" },
                self.file.display(),
                row.len()
            );
        }
        self.warnings.check_row(at, self.fis, row);
        self.fis.eval_into(row, &mut self.scratch, &mut self.y);
        if !row.iter().any(|x| x.is_nan()) && !self.scratch.fired() {
            self.warnings.warn(format_args!(
                "{at}: no rule fired; every output is the midpoint of its range"
            ));
        }
        let text: Vec<String> = self.y.iter().map(|&v| fmt_num(v)).collect();
        writeln!(self.out, "{}", text.join("\t")).context("writing to stdout")?;
        Ok(())
    }
}

fn eval(file: &Path, rows: Rows, points: usize) -> Result<ExitCode> {
    let fis = load(file, points)?;
    let stdout = std::io::stdout();
    let mut ev = Evaluator {
        fis: &fis,
        file,
        scratch: fis.scratch(),
        y: vec![0.0; fis.outputs().len()],
        out: BufWriter::new(stdout.lock()),
        warnings: Warnings::default(),
    };
    let mut row = Vec::with_capacity(fis.inputs().len());
    let result = match rows {
        Rows::Values(values) => eval_values(&mut ev, &values, &mut row),
        Rows::File(p) => match std::fs::File::open(&p) {
            Ok(f) => eval_lines(
                &mut ev,
                &p.display().to_string(),
                std::io::BufReader::new(f),
                &mut row,
            ),
            // The OS error once: anyhow prints the source after the context.
            Err(e) => Err(anyhow::Error::new(e)
                .context(format!("{}: cannot open the input rows", p.display()))),
        },
        Rows::Stdin => eval_lines(&mut ev, "<stdin>", std::io::stdin().lock(), &mut row),
    };
    ev.warnings.finish();
    result?;
    ev.out.flush().context("writing to stdout")?;
    Ok(ExitCode::SUCCESS)
}

/// Rows from `--values`: each value may hold several rows separated by `;`.
fn eval_values<W: Write>(
    ev: &mut Evaluator<'_, W>,
    values: &[String],
    row: &mut Vec<f64>,
) -> Result<()> {
    let mut k = 0usize;
    for v in values {
        for part in v.split(';') {
            if part.trim().is_empty() {
                continue;
            }
            k += 1;
            let at = format!("--values row {k}");
            if let Err(msg) = parse_row(part, row) {
                bail!("{at} ('{}'): {msg}", part.trim());
            }
            ev.row(&at, row)?;
        }
    }
    if k == 0 {
        bail!("--values: no values given (expected e.g. --values \"0.05 0.01\")");
    }
    Ok(())
}

/// Rows from a file or stdin, one per line.
fn eval_lines<W: Write>(
    ev: &mut Evaluator<'_, W>,
    name: &str,
    mut reader: impl BufRead,
    row: &mut Vec<f64>,
) -> Result<()> {
    let mut line = Vec::new();
    let mut n = 0usize;
    loop {
        line.clear();
        let got = reader
            .read_until(b'\n', &mut line)
            .with_context(|| format!("{name}: cannot read"))?;
        if got == 0 {
            return Ok(());
        }
        n += 1;
        let text = std::str::from_utf8(&line)
            .map_err(|_| anyhow::anyhow!("{name}: line {n}: not text (invalid utf-8)"))?;
        // A byte-order mark (spreadsheets write one) is not part of the first row.
        let text = if n == 1 {
            text.strip_prefix('\u{feff}').unwrap_or(text)
        } else {
            text
        };
        match parse_row(text, row) {
            Err(msg) => bail!("{name}: line {n}: {msg}"),
            Ok(false) => continue,
            Ok(true) => {}
        }
        ev.row(&format!("{name}: line {n}"), row)?;
    }
}

fn check(file: &Path) -> Result<ExitCode> {
    let fis = load(file, absbench_fuzzy::DEFAULT_POINTS)?;
    let p = fis.parts();
    let mut w = BufWriter::new(std::io::stdout().lock());
    writeln!(w, "{}: ok", file.display())?;
    writeln!(w, "name: {}", fis.name())?;
    match p.kind {
        FisType::Mamdani => writeln!(
            w,
            "type: mamdani (and {}, or {}, implication {}, aggregation {}, defuzzification {}, {} points)",
            p.and_method,
            p.or_method,
            p.imp_method,
            p.agg_method,
            p.defuzz_method,
            fis.points()
        )?,
        FisType::Sugeno => {
            writeln!(
                w,
                "type: sugeno (and {}, or {}, output {})",
                p.and_method, p.or_method, p.defuzz_method
            )?;
        }
    }
    for (label, vars) in [("inputs", fis.inputs()), ("outputs", fis.outputs())] {
        writeln!(w, "{label}: {}", vars.len())?;
        for (i, v) in vars.iter().enumerate() {
            writeln!(
                w,
                "  {} '{}' range [{} {}], {} term{}",
                i + 1,
                v.name,
                fmt_num(v.range[0]),
                fmt_num(v.range[1]),
                v.terms.len(),
                if v.terms.len() == 1 { "" } else { "s" }
            )?;
            for (k, t) in v.terms.iter().enumerate() {
                writeln!(w, "    {} '{}' {}", k + 1, t.name, t.mf)?;
            }
        }
    }
    let terms: usize = fis
        .inputs()
        .iter()
        .chain(fis.outputs())
        .map(|v| v.terms.len())
        .sum();
    writeln!(w, "terms: {terms}")?;
    writeln!(w, "rules: {}", fis.rules().len())?;
    w.flush()?;
    Ok(ExitCode::SUCCESS)
}

fn parse_pair(s: &str) -> Result<(usize, usize)> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let bad = || anyhow::anyhow!("--inputs '{s}': expected two 1-based input numbers like 1,2");
    if parts.len() != 2 {
        return Err(bad());
    }
    let i: usize = parts[0].parse().map_err(|_| bad())?;
    let j: usize = parts[1].parse().map_err(|_| bad())?;
    Ok((i, j))
}

/// xorshift64* (deterministic, seeded; quality is ample for benchmark inputs).
struct XorShift(u64);

impl XorShift {
    fn next_unit(&mut self) -> f64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        (x.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn bench(file: &Path, evals: u64, points: usize, seed: u64) -> Result<ExitCode> {
    if evals == 0 {
        bail!("--evals must be at least 1");
    }
    let fis = load(file, points)?;
    let n_in = fis.inputs().len();
    let mut rng = XorShift(seed ^ 0x9E37_79B9_7F4A_7C15);
    const ROWS: usize = 4096;
    let mut xs = Vec::with_capacity(ROWS * n_in);
    for _ in 0..ROWS {
        for v in fis.inputs() {
            xs.push(v.range[0] + rng.next_unit() * (v.range[1] - v.range[0]));
        }
    }
    let mut scratch = fis.scratch();
    let mut y = vec![0.0; fis.outputs().len()];
    let mut checksum = 0.0;
    let t0 = Instant::now();
    for k in 0..evals {
        let r = (k as usize) % ROWS;
        fis.eval_into(&xs[r * n_in..(r + 1) * n_in], &mut scratch, &mut y);
        checksum += y.first().copied().unwrap_or(0.0);
    }
    let s = t0.elapsed().as_secs_f64();
    println!(
        "{}: {evals} evals in {s:.3} s = {:.0} evals/s ({:.1} ns/eval, one thread, {} points, checksum {})",
        file.display(),
        evals as f64 / s,
        s * 1e9 / evals as f64,
        fis.points(),
        fmt_num(checksum)
    );
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_and_numbers() {
        let mut r = Vec::new();
        assert_eq!(parse_row("1, 2\t3  # comment", &mut r), Ok(true));
        assert_eq!(r, vec![1.0, 2.0, 3.0]);
        assert_eq!(parse_row("   # only a comment", &mut r), Ok(false));
        assert!(parse_row("1 x", &mut r).is_err());
        assert_eq!(fmt_num(5.0), "5");
        assert_eq!(fmt_num(0.1 + 0.2), "0.30000000000000004");
        assert_eq!(fmt_num(1e-7), "1e-7");
        assert_eq!(fmt_num(f64::NAN), "NaN");
        assert_eq!(parse_pair("1, 3").unwrap(), (1, 3));
        assert!(parse_pair("1").is_err());
    }
}
