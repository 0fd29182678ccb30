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

/// The fingerprints of the paper's traces, computed on the code before the movement tables and
/// the new columns (rows, FNV-1a of the first 30 columns).
const BEFORE: [(&str, usize, u64); 4] = [
    ("fig13-measured", 3133, 0xaad4_fe8b_aabd_e3a4),
    ("fig14-dry-wet", 3571, 0xd3e5_14bc_9797_2adb),
    ("fig15-wet-snow", 11059, 0xb271_3009_d9b8_aa3f),
    ("fig16-wet-ice", 41125, 0x50e4_bc19_4912_e3bd),
];

#[test]
fn the_papers_traces_are_bit_identical_to_before_the_movements() {
    let mut wrong = Vec::new();
    for (stem, rows, hash) in BEFORE {
        let out = absbench_sim::run(&paper(stem)).unwrap();
        let got = (out.trace.len(), fingerprint(&out.trace));
        if got != (rows, hash) {
            wrong.push(format!(
                "{stem}: {} rows, {:#018x} (before: {rows} rows, {hash:#018x})",
                got.0, got.1
            ));
        }
        // No movement: the new columns hold the straight-running setpoints.
        for c in [
            Channel::SlipAngle,
            Channel::SlipAngleCmd,
            Channel::Camber,
            Channel::CamberCmd,
        ] {
            assert!(
                out.trace.get(c).iter().all(|&x| x == 0.0),
                "{stem}: {}",
                c.name()
            );
        }
    }
    assert!(wrong.is_empty(), "traces changed: {wrong:#?}");
}

#[test]
fn without_movement_tables_the_trace_is_that_of_constant_setpoints() {
    for (stem, _, _) in BEFORE {
        let s = paper(stem);
        let plan = RunPlan::new(&s).unwrap();
        let mut constant = plan.clone();
        constant.movements = MovementProgram::constant(Setpoints::straight(s.bench.normal_load_n));
        assert_eq!(plan.movements, constant.movements, "{stem}");
        let a = Runner::new(&plan).unwrap().run().unwrap().trace;
        let b = Runner::new(&constant).unwrap().run().unwrap().trace;
        for &c in Channel::ALL {
            let same = a
                .get(c)
                .iter()
                .zip(b.get(c))
                .all(|(x, y)| x.to_bits() == y.to_bits());
            assert!(same && a.len() == b.len(), "{stem}: {}", c.name());
        }
    }
}
