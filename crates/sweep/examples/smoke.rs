//! Runs a spec and prints the rows (a quick look; the CLI is `absbench sweep run`).
use absbench_sweep::{Spec, SweepOptions, VecSink, run_sweep};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).ok_or("usage: smoke SPEC.toml")?;
    let spec = Spec::from_path(std::path::Path::new(&path))?;
    println!("{} runs", spec.runs());
    let mut sink = VecSink::default();
    let s = run_sweep(&spec, &SweepOptions::default(), &mut sink)?;
    for r in sink.rows.iter().take(5) {
        println!("{r:?}");
    }
    println!("{s:?} {:.1} runs/s", s.runs_per_s());
    Ok(())
}
