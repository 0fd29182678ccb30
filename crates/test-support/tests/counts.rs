//! The allocator counts what it should, and only while counting.

use absbench_test_support::{CountingAlloc, allocations_during, largest_allocation_during};

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

#[test]
fn counts_allocations_on_this_thread_while_counting() {
    let n = allocations_during(|| {
        let v: Vec<u64> = Vec::with_capacity(16);
        std::hint::black_box(v);
    });
    assert_eq!(n, 1);
    let n = allocations_during(|| {
        let mut v: Vec<u8> = Vec::new();
        for i in 0..100 {
            v.push(i);
        }
        std::hint::black_box(v);
    });
    assert!(n >= 2, "growth reallocates: {n}");
    assert_eq!(allocations_during(|| std::hint::black_box(())), 0);
    let big = largest_allocation_during(|| {
        std::hint::black_box(vec![0u8; 1 << 20]);
    });
    assert_eq!(big, 1 << 20);
}
