//! Test helpers shared by the absbench crates: a counting global allocator.
//!
//! Install [`CountingAlloc`] as the global allocator of a test binary, then measure a closure with
//! [`allocations_during`] (or [`largest_allocation_during`]). Only allocations made on the calling
//! thread while it counts are noted, so tests running in parallel on other threads do not disturb
//! the count.

mod alloc;

pub use alloc::{
    CountingAlloc, allocations_during, allocations_on_this_thread, largest_allocation_during,
};
