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
    /// Evaluate a .fis file on input rows (from --input or stdin); prints one line of
    /// tab-separated outputs per row.
    Eval {
        /// The MATLAB .fis file.
        file: PathBuf,
        /// Input rows: one row per evaluation, one value per input, separated by tabs, spaces or
        /// commas; `#` starts a comment. Reads stdin when omitted.
        #[arg(long, value_name = "ROWS")]
        input: Option<PathBuf>,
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
            input,
            points,
        } => eval(&file, input.as_deref(), points),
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

fn eval(file: &Path, input: Option<&Path>, points: usize) -> Result<ExitCode> {
    let fis = load(file, points)?;
    let (name, reader): (String, Box<dyn BufRead>) = match input {
        Some(p) => {
            let f = std::fs::File::open(p)
                .with_context(|| format!("{}: cannot open input rows", p.display()))?;
            (
                p.display().to_string(),
                Box::new(std::io::BufReader::new(f)),
            )
        }
        None => ("<stdin>".to_string(), Box::new(std::io::stdin().lock())),
    };
    let n_in = fis.inputs().len();
    let mut scratch = fis.scratch();
    let mut y = vec![0.0; fis.outputs().len()];
    let mut row = Vec::with_capacity(n_in);
    let stdout = std::io::stdout();
    let mut w = BufWriter::new(stdout.lock());
    let mut line = Vec::new();
    let mut reader = reader;
    let mut n = 0usize;
    loop {
        line.clear();
        let got = reader
            .read_until(b'\n', &mut line)
            .with_context(|| format!("{name}: cannot read"))?;
        if got == 0 {
            break;
        }
        n += 1;
        let text = std::str::from_utf8(&line)
            .map_err(|_| anyhow::anyhow!("{name}: line {n}: not text (invalid utf-8)"))?;
        match parse_row(text, &mut row) {
            Err(msg) => bail!("{name}: line {n}: {msg}"),
            Ok(false) => continue,
            Ok(true) => {}
        }
        if row.len() != n_in {
            bail!(
                "{name}: line {n}: expected {n_in} value{} (one per input of {}), found {}",
                if n_in == 1 { "" } else { "s" },
                file.display(),
                row.len()
            );
        }
        fis.eval_into(&row, &mut scratch, &mut y);
        let text: Vec<String> = y.iter().map(|&v| fmt_num(v)).collect();
        writeln!(w, "{}", text.join("\t")).context("writing to stdout")?;
    }
    w.flush().context("writing to stdout")?;
    Ok(ExitCode::SUCCESS)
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
