//! The runner loop (plant step, measurement, controller step, trace record) allocates nothing.

use absbench_test_support::allocations_during;

#[global_allocator]
static GLOBAL: absbench_test_support::CountingAlloc = absbench_test_support::CountingAlloc;

#[test]
fn the_counting_allocator_is_installed() {
    let n = allocations_during(|| {
        std::hint::black_box(Vec::<u8>::with_capacity(8));
    });
    assert_eq!(n, 1);
}

use absbench_sim::{RunControl, RunPlan, Runner, Trace};

use crate::util::parse;

#[test]
fn closed_loop_run_does_not_allocate() {
    for kind in ["paper-fuzzy", "none", "bang-bang", "pi", "bosch", "oracle"] {
        // 1 s at 1e-4 s: 10 000 ticks, 100 control steps, 1001 recorded samples; a µ jump, noisy
        // sensors and moving actuators (by time and by distance) so every branch of the loop runs.
        let text = format!(
            "name = \"a\"\ninitial_speed_mps = 27.2\nduration_s = 1.0\n[controller]\nkind = \"{kind}\"\n\
             [[surface]]\nfrom_s = 0.0\nroad = \"dry-asphalt\"\n[[surface]]\nfrom_s = 0.5\nroad = \"snow\"\n\
             [slip_angle]\ninterpolation = \"linear\"\npoints_deg = [[0.0, 0.0], [0.5, 4.0]]\n\
             [camber]\naxis = \"distance\"\npoints_deg = [[0.0, 0.0], [5.0, -2.0]]\n\
             [load]\ninterpolation = \"linear\"\npoints_n = [[0.0, 3200.0], [0.8, 3500.0]]\n"
        );
        let s = parse(&text).unwrap();
        let mut runner = Runner::new(&RunPlan::new(&s).unwrap()).unwrap();
        let mut trace = Trace::with_capacity(runner.trace_capacity());
        let n = allocations_during(|| {
            runner.run_into(&mut trace).unwrap();
        });
        assert!(trace.len() > 1000, "{kind}: {}", trace.len());
        // Recording straight into a reserved trace, as the CLI does, with a sink for the file.
        let mut runner = Runner::new(&RunPlan::new(&s).unwrap()).unwrap();
        let mut kept = Trace::reserved_for(runner.trace_capacity());
        let mut file = Trace::with_capacity(runner.trace_capacity());
        let m = allocations_during(|| {
            runner
                .run_recording(&mut kept, &mut file, &mut RunControl::default())
                .unwrap();
        });
        assert_eq!(m, 0, "{kind}: {m} allocations recording");
        assert_eq!(
            kept.len(),
            file.len(),
            "{kind}: the sink got every row once"
        );
        let same = absbench_sim::Channel::ALL.iter().all(|&c| {
            kept.get(c)
                .iter()
                .zip(file.get(c))
                .all(|(a, b)| a.to_bits() == b.to_bits())
        });
        assert!(same, "{kind}: the sink's rows differ from the kept ones");
        assert_eq!(n, 0, "{kind}: {n} allocations in the loop");
    }
}
