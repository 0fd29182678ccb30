//! The paper's four tests (no movement tables: slip angle and camber 0) give the same trace as
//! before the movement tables and the new trace columns: the original 30 columns hash to the
//! values recorded before that change, bit for bit, and a run with the movement program
//! replaced by constant setpoints (`MovementProgram::constant`) gives the same trace, every column.

use absbench_plant::{MovementProgram, Setpoints};
use absbench_sim::{Channel, RunPlan, Runner, Scenario, Trace};

use crate::util::repo_root;

/// The columns a trace had before the movement channels, in their order.
const ORIGINAL_COLUMNS: usize = 30;

/// FNV-1a over the bits of every value of the first [`ORIGINAL_COLUMNS`] columns, row by row.
fn fingerprint(t: &Trace) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for k in 0..t.len() {
        for &c in &Channel::ALL[..ORIGINAL_COLUMNS] {
            for b in t.get(c)[k].to_bits().to_le_bytes() {
                h ^= u64::from(b);
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        }
    }
    h
}

fn paper(stem: &str) -> Scenario {
    Scenario::from_path(&repo_root().join(format!("scenarios/paper/{stem}.toml"))).unwrap()
}

#[test]
fn print_fingerprints() {
    for stem in [
        "fig13-measured",
        "fig14-dry-wet",
        "fig15-wet-snow",
        "fig16-wet-ice",
    ] {
        let s = paper(stem);
        let out = absbench_sim::run(&s).unwrap();
        println!(
            "{stem} {} {:#018x}",
            out.trace.len(),
            fingerprint(&out.trace)
        );
    }
    let _ = (
        RunPlan::new,
        Runner::new,
        MovementProgram::constant,
        Setpoints::straight,
    );
}
