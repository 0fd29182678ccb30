//! The runner loop (plant step, measurement, controller step, trace record) allocates nothing.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use absbench_sim::runner::CHUNK_ROWS;
use absbench_sim::{RunControl, RunPlan, Runner, Trace};

use crate::util::parse;

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<u64> = const { Cell::new(0) };
}

fn note() {
    // `try_with`: the thread-locals may be gone while a thread shuts down.
    let _ = COUNTING.try_with(|on| {
        if on.get() {
            let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        }
    });
}

// SAFETY: forwards every call to the system allocator unchanged; only counts on the side.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

pub(crate) fn allocations_during(f: impl FnOnce()) -> u64 {
    COUNT.with(|c| c.set(0));
    COUNTING.with(|on| on.set(true));
    f();
    COUNTING.with(|on| on.set(false));
    COUNT.with(|c| c.get())
}

#[test]
fn closed_loop_run_does_not_allocate() {
    for kind in ["paper-fuzzy", "none", "bang-bang", "pi", "bosch", "oracle"] {
        // 1 s at 1e-4 s: 10 000 ticks, 100 control steps, 1001 recorded samples; a µ jump and noisy
        // sensors so every branch of the loop runs.
        let text = format!(
            "name = \"a\"\ninitial_speed_mps = 27.2\nduration_s = 1.0\n[controller]\nkind = \"{kind}\"\n\
             [[surface]]\nfrom_s = 0.0\nroad = \"dry-asphalt\"\n[[surface]]\nfrom_s = 0.5\nroad = \"snow\"\n"
        );
        let s = parse(&text).unwrap();
        let mut runner = Runner::new(&RunPlan::new(&s).unwrap()).unwrap();
        let mut trace = Trace::with_capacity(runner.trace_capacity());
        let mut chunk = Trace::with_capacity(CHUNK_ROWS);
        let n = allocations_during(|| {
            runner
                .run_streaming(&mut chunk, &mut trace, &mut RunControl::default())
                .unwrap();
        });
        assert!(trace.len() > 1000, "{kind}: {}", trace.len());
        assert_eq!(n, 0, "{kind}: {n} allocations in the loop");
    }
}
