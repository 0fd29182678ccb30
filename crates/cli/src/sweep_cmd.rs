//! `absbench sweep run|merge|plot`: parameter sweeps over a scenario (engine: absbench-sweep).

mod plot;

use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use absbench_sweep::parts::{self, Manifest, PartWriter};
use absbench_sweep::{Spec, SweepOptions, SweepSummary, Value};
use anyhow::{Context, anyhow, bail};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::signals;

/// `absbench sweep`.
#[derive(Debug, Subcommand)]
pub enum SweepCommand {
    /// Runs a sweep spec: one row per run (axis values + every summary metric) to Parquet parts
    /// under DIR/runs/.
    Run(RunArgs),
    /// Joins the rows of shards (or any runs folders of one sweep) into one folder.
    Merge(MergeArgs),
    /// Heatmaps of a metric over two axes, a curve per controller, and a Markdown summary.
    Plot(plot::PlotArgs),
}

/// `absbench sweep run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The sweep spec (TOML).
    pub spec: PathBuf,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Also write each part as CSV beside the Parquet file.
    #[arg(long)]
    pub csv: bool,
    /// Write each run's trace (CSV) under DIR/traces/.
    #[arg(long)]
    pub traces: bool,
    /// Run only shard I of N (1-based): the runs whose index mod N is I − 1.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Skip the runs already written in DIR (after an interruption).
    #[arg(long)]
    pub resume: bool,
    /// Confirm a sweep of more than 10⁶ runs.
    #[arg(long)]
    pub yes: bool,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Runs per part file.
    #[arg(long, default_value_t = 1024)]
    pub chunk: usize,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// `absbench sweep merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Output folders of `sweep run` (shards of one sweep).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// The merged folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Also write CSV parts.
    #[arg(long)]
    pub csv: bool,
}

/// Runs a `sweep` subcommand.
///
/// # Errors
/// Bad input (exit 2).
pub fn run(cmd: SweepCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        SweepCommand::Run(a) => run_cmd(&a),
        SweepCommand::Merge(a) => merge_cmd(&a),
        SweepCommand::Plot(a) => plot::run(&a),
    }
}

fn parse_shard(s: &str) -> anyhow::Result<(u64, u64)> {
    let bad = || anyhow!("--shard {s}: expected I/N with 1 ≤ I ≤ N (e.g. 3/8)");
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let i: u64 = i.trim().parse().map_err(|_| bad())?;
    let n: u64 = n.trim().parse().map_err(|_| bad())?;
    if i == 0 || n == 0 || i > n {
        return Err(bad());
    }
    Ok((i, n))
}

fn write_json(path: &Path, value: &serde_json::Value) -> anyhow::Result<()> {
    let tmp = path.with_extension("json.tmp");
    let text = serde_json::to_string_pretty(value)? + "\n";
    std::fs::write(&tmp, text)
        .and_then(|()| std::fs::rename(&tmp, path))
        .with_context(|| format!("writing {}", path.display()))
}

fn summary_json(
    spec: &Spec,
    args: &RunArgs,
    status: &str,
    s: Option<&SweepSummary>,
    reason: Option<&str>,
) -> serde_json::Value {
    let mut v = serde_json::json!({
        "status": status,
        "name": spec.name,
        "spec": spec.path,
        "scenario": spec.scenario_path,
        "total_runs": spec.runs(),
        "shard": args.shard,
    });
    if let Some(s) = s {
        v["shard_runs"] = s.shard_runs.into();
        v["written"] = s.written.into();
        v["skipped"] = s.skipped.into();
        v["failed"] = s.failed.into();
        v["elapsed_s"] = s.elapsed_s.into();
        v["runs_per_s"] = s.runs_per_s().into();
        if s.interrupted {
            v["at_s"] = s.elapsed_s.into();
        }
    }
    if let Some(r) = reason {
        v["reason"] = r.into();
    }
    v
}

fn run_cmd(args: &RunArgs) -> anyhow::Result<ExitCode> {
    let spec = Spec::from_path(&args.spec)?;
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    let mut opts = SweepOptions {
        shard,
        threads: args.threads,
        chunk_runs: args.chunk,
        confirm_large: args.yes,
        ..SweepOptions::default()
    };
    absbench_sweep::check_size(&spec, &opts)?;
    if args.threads == Some(0) {
        bail!("--threads 0: give at least 1");
    }
    let out = &args.out;
    let manifest = Manifest::of(&spec);
    let existing = out.join(parts::MANIFEST).exists();
    let skip = if existing {
        let old = Manifest::read(out)?;
        if old.fingerprint != manifest.fingerprint {
            bail!(
                "{}: holds the rows of another sweep (or of an edited spec or base scenario): use another --out",
                out.display()
            );
        }
        if !args.resume {
            bail!(
                "{}: already holds rows of this sweep: give --resume to skip them, or another --out",
                out.display()
            );
        }
        parts::written_indices(out)?
    } else {
        Default::default()
    };
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    manifest.write(out)?;
    opts.skip = Some(&skip);
    let summary_path = out.join("summary.json");
    write_json(
        &summary_path,
        &summary_json(&spec, args, "running", None, None),
    )?;
    signals::install()?;
    opts.stop = Some(signals::stop_flag());

    let (si, sn) = shard.unwrap_or((1, 1));
    let shard_runs = spec.runs().saturating_sub(si - 1).div_ceil(sn);
    let already = skip
        .iter()
        .filter(|&&r| r < spec.runs() && r % sn == si - 1)
        .count() as u64;
    let bar = ProgressBar::with_draw_target(
        Some(shard_runs - already.min(shard_runs)),
        if args.quiet {
            ProgressDrawTarget::hidden()
        } else {
            ProgressDrawTarget::stderr()
        },
    );
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:40} {pos}/{len} runs  {per_sec}  elapsed {elapsed}  left {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let progress = |n: u64| bar.set_position(n);
    opts.progress = Some(&progress);
    let traces_dir = out.join("traces");
    if args.traces {
        std::fs::create_dir_all(&traces_dir)
            .with_context(|| format!("creating {}", traces_dir.display()))?;
    }
    let hook = |i: u64, trace: &absbench_sim::Trace| -> std::io::Result<()> {
        let path = traces_dir.join(format!("run-{i:012}.csv"));
        let tmp = path.with_extension("partial");
        let f = std::fs::File::create(&tmp)?;
        trace.write_csv(BufWriter::new(f))?;
        std::fs::rename(&tmp, &path)
    };
    if args.traces {
        opts.traces = Some(&hook);
    }
    let mut sink = PartWriter::create(out, absbench_sweep::columns(&spec), args.csv)?;
    let result = absbench_sweep::run_sweep(&spec, &opts, &mut sink);
    bar.finish_and_clear();
    let s = match result {
        Ok(s) => s,
        Err(e) => {
            let msg = format!("{e:#}");
            write_json(
                &summary_path,
                &summary_json(&spec, args, "failed", None, Some(&msg)),
            )?;
            return Err(e.into());
        }
    };
    let (status, reason) = if s.interrupted {
        (
            "interrupted",
            Some("stopped by a signal; --resume runs the rest"),
        )
    } else {
        ("completed", None)
    };
    write_json(
        &summary_path,
        &summary_json(&spec, args, status, Some(&s), reason),
    )?;
    eprintln!(
        "{}: {} runs written ({} failed, {} skipped as already written) in {:.2} s: {:.1} runs/s{}",
        out.display(),
        s.written,
        s.failed,
        s.skipped,
        s.elapsed_s,
        s.runs_per_s(),
        if s.interrupted { "; interrupted" } else { "" }
    );
    if s.interrupted {
        return Ok(ExitCode::from(signals::exit_code().unwrap_or(130)));
    }
    Ok(ExitCode::SUCCESS)
}

fn merge_cmd(args: &MergeArgs) -> anyhow::Result<ExitCode> {
    let mut manifest: Option<Manifest> = None;
    let mut rows: BTreeMap<i64, Vec<Value>> = BTreeMap::new();
    for dir in &args.dirs {
        let m = Manifest::read(dir)?;
        if let Some(first) = &manifest {
            if first.fingerprint != m.fingerprint {
                bail!(
                    "{}: rows of another sweep than {} (the spec or base scenario differ)",
                    dir.display(),
                    args.dirs[0].display()
                );
            }
        } else {
            manifest = Some(m.clone());
        }
        let (names, r) = parts::read_rows(dir)?;
        let want: Vec<&str> = m.columns.iter().map(|c| c.name.as_str()).collect();
        if !r.is_empty() && names.iter().map(String::as_str).ne(want.iter().copied()) {
            bail!(
                "{}: the parts' columns differ from sweep.json",
                dir.display()
            );
        }
        for cells in r {
            let Some(Value::Int(i)) = cells.first() else {
                bail!("{}: a row without run_index", dir.display());
            };
            match rows.get(i) {
                Some(prev) if *prev != cells => bail!(
                    "{}: run {i} differs from the same run in an earlier folder",
                    dir.display()
                ),
                Some(_) => {}
                None => {
                    rows.insert(*i, cells);
                }
            }
        }
    }
    let Some(manifest) = manifest else {
        bail!("no folders to merge");
    };
    if args.out.join(parts::MANIFEST).exists() {
        bail!(
            "{}: already holds a sweep: merge into a new folder",
            args.out.display()
        );
    }
    std::fs::create_dir_all(args.out.join(parts::RUNS_DIR))
        .with_context(|| format!("creating {}", args.out.display()))?;
    manifest.write(&args.out)?;
    let all: Vec<Vec<Value>> = rows.into_values().collect();
    for chunk in all.chunks(4096) {
        let first = chunk[0][0].display();
        let last = chunk[chunk.len() - 1][0].display();
        let stem = format!("part-{first:0>12}-{last:0>12}");
        let dir = args.out.join(parts::RUNS_DIR);
        let f = |ext: &str| dir.join(format!("{stem}.{ext}"));
        let file = std::fs::File::create(f("parquet"))
            .with_context(|| format!("creating {}", f("parquet").display()))?;
        parts::write_parquet(file, &manifest.columns, chunk)
            .with_context(|| format!("writing {}", f("parquet").display()))?;
        if args.csv {
            let file = std::fs::File::create(f("csv"))
                .with_context(|| format!("creating {}", f("csv").display()))?;
            parts::write_csv(file, &manifest.columns, chunk)
                .with_context(|| format!("writing {}", f("csv").display()))?;
        }
    }
    let missing = manifest.total_runs.saturating_sub(all.len() as u64);
    let status = if missing == 0 { "completed" } else { "failed" };
    let mut v = serde_json::json!({
        "status": status,
        "name": manifest.name,
        "total_runs": manifest.total_runs,
        "written": all.len(),
        "merged_from": args.dirs,
    });
    if missing > 0 {
        v["reason"] = format!(
            "{missing} of {} runs are in none of the folders",
            manifest.total_runs
        )
        .into();
    }
    write_json(&args.out.join("summary.json"), &v)?;
    eprintln!(
        "{}: {} rows from {} folders{}",
        args.out.display(),
        all.len(),
        args.dirs.len(),
        if missing > 0 {
            format!("; {missing} runs missing")
        } else {
            String::new()
        }
    );
    Ok(ExitCode::SUCCESS)
}
