//! `Model::do_step` (and setting inputs, reading outputs) never allocates, for every kind.

use absbench_control::{ControllerConfig, ControllerKind};
use absbench_fmu::config::UnitConfig;
use absbench_fmu::pack::stage_resources;
use absbench_fmu::{Causality, FmiVersion};
use absbench_test_support::allocations_during;

#[global_allocator]
static GLOBAL: absbench_test_support::CountingAlloc = absbench_test_support::CountingAlloc;

#[test]
fn controller_unit_steps_without_allocating() {
    for kind in ControllerKind::ALL_WITH_TUNED {
        let cfg = ControllerConfig::default_for(kind);
        let dir = tempfile::tempdir().unwrap();
        let (unit, files) = UnitConfig::controller(&cfg, FmiVersion::V3).unwrap();
        stage_resources(dir.path(), &unit, &files).unwrap();
        let mut m = unit.build(dir.path()).unwrap();
        m.exit_initialization().unwrap();
        let inputs: Vec<u32> = m
            .variables()
            .iter()
            .filter(|v| v.causality == Causality::Input)
            .map(|v| v.value_reference)
            .collect();
        let outputs: Vec<u32> = m
            .variables()
            .iter()
            .filter(|v| v.causality == Causality::Output)
            .map(|v| v.value_reference)
            .collect();
        let mut sink = 0.0;
        let n = allocations_during(|| {
            for k in 0..500u32 {
                let t = f64::from(k) * 0.01;
                for (j, vr) in inputs.iter().enumerate() {
                    let x = match j {
                        0 => (27.0 - 9.0 * t).max(0.0) / 0.28 * 0.9,
                        1 => 5e6,
                        2 => 8e6,
                        _ => 0.2,
                    };
                    // A NaN now and then: the fault path must not allocate either.
                    let x = if k % 97 == 0 { f64::NAN } else { x };
                    m.set_real(*vr, x).unwrap();
                }
                m.do_step(t, 0.01).unwrap();
                for vr in &outputs {
                    sink += m.get_real(*vr).unwrap_or(0.0);
                }
            }
        });
        assert_eq!(n, 0, "{kind}: {n} allocations in 500 steps");
        std::hint::black_box(sink);
    }
}
